"""get_prop: inheritance, override, keyed lookups, grasp patterns, sources."""

from __future__ import annotations

from typing import Any, Callable

import pytest
from kbcases import KB_FIX, cases

from kb import KnowledgeBase, OntologyError
from kb.values import Footprint, Geometry, Grasp, TaskFrame

GADGETS = KB_FIX / "ontology" / "gadgets" / "gadgets.ttl"


@pytest.mark.parametrize("case", cases("props.yaml"))
def test_prop_cases(gadgets_kb: KnowledgeBase, case: dict[str, Any]) -> None:
    value, src = gadgets_kb.get_prop_with_source(case["subject"], case["prop"])
    expected = case["value"]
    assert value == (pytest.approx(expected) if isinstance(expected, float) else expected)
    assert src is not None and src.cls == case["source"]


def test_source_names_file_and_line(gadgets_kb: KnowledgeBase) -> None:
    _, src = gadgets_kb.get_prop_with_source("mini_gizmo", "mass")
    assert src is not None and src.file == GADGETS.resolve()
    assert "pc:mass 2.0" in GADGETS.read_text().splitlines()[src.line - 1]
    assert str(src).endswith(f"gadgets.ttl:{src.line} (gizmo)")


def test_missing_value_raises_or_defaults(gadgets_kb: KnowledgeBase) -> None:
    with pytest.raises(OntologyError, match=r"mini_gizmo has no pumpStroke \(looked in mini_gizmo, gizmo, _gadget, "
                                            r"_object\)"):
        gadgets_kb.get_prop("mini_gizmo", "pumpStroke")
    assert gadgets_kb.get_prop("mini_gizmo", "pumpStroke", default=0.5) == 0.5


def test_unknown_property_and_key_on_unkeyed_property(kb: KnowledgeBase) -> None:
    with pytest.raises(OntologyError, match=r"unknown property 'mas' \(did you mean 'mass'\?\)"):
        kb.get_prop("bowl", "mas")
    with pytest.raises(OntologyError, match="property 'mass' takes no key"):
        kb.get_prop("bowl", "mass", key="two_finger")


# --- grasp sets ------------------------------------------------------------------
def test_grasp_set_by_hand_most_specific_class_wins(gadgets_kb: KnowledgeBase) -> None:
    assert [g.name for g in gadgets_kb.get_prop("_gadget", "graspSet", "two_finger")] == ["top", "side"]  # rank order
    assert [g.name for g in gadgets_kb.get_prop("gizmo", "graspSet", "two_finger")] == ["top", "side"]  # inherited
    assert [g.name for g in gadgets_kb.get_prop("mini_gizmo", "graspSet", "two_finger")] == ["pinch"]  # overridden
    # another hand's set is inherited independently
    grasps, src = gadgets_kb.get_prop_with_source("mini_gizmo", "graspSet", "suction")
    assert [g.name for g in grasps] == ["cup"] and src is not None and src.cls == "_gadget"
    with pytest.raises(OntologyError, match="mini_gizmo has no graspSet for 'three_finger'"):
        gadgets_kb.get_prop("mini_gizmo", "graspSet", "three_finger")


def test_grasp_set_by_manipulator_instance_and_class(fresh_kb: Callable[..., KnowledgeBase]) -> None:
    k = fresh_kb("pick_and_place")
    by_hand = k.get_prop("small_bottle", "graspSet", "two_finger")
    assert k.get_prop("small_bottle", "graspSet", "right_arm") == by_hand  # an instance of lwr_arm
    assert k.get_prop("small_bottle", "graspSet", "lwr_arm") == by_hand  # the manipulator class
    assert k.get_prop("small_bottle", "graspSet", key="left_arm") == by_hand
    assert all(isinstance(g, Grasp) for g in by_hand) and len(by_hand) == 8


def test_tagged_grasp(kb: KnowledgeBase) -> None:
    (pump,) = kb.get_prop("ketchup_dispenser", "graspSet", "two_finger")
    assert pump.name == "pump_top" and pump.tags == frozenset({"serve"}) and pump.link == "pump"
    assert pump.usable_for("serve") and not pump.usable_for("pick")
    untagged = kb.get_prop("small_bottle", "graspSet", "two_finger")[0]
    assert not untagged.tags and untagged.usable_for("pick")


def test_returned_lists_are_copies(kb: KnowledgeBase) -> None:
    grasps = kb.get_prop("small_bottle", "graspSet", "two_finger")
    grasps.clear()
    assert len(kb.get_prop("small_bottle", "graspSet", "two_finger")) == 8


def test_grasp_pattern_sizes_itself_from_the_object(kb: KnowledgeBase) -> None:
    from kb.graspsets import explain

    small = kb.get_prop("small_bottle", "graspSet", "two_finger")
    # the big bottle's grasps as the pattern makes them, before the fit to the hand: its 5 cm radius
    # reaches the palm, 4.5 cm behind the tool frame, so the hand is given none of them
    found = explain(kb, "big_bottle", "two_finger")
    assert found is not None and {c.misfit.kind for c in found.items if c.misfit} == {"too_deep"}
    assert kb.get_prop("big_bottle", "graspSet", "two_finger") == []
    big = [c.grasp for c in found.items]
    assert [g.name for g in small] == [g.name for g in big]  # the same _bottle pattern
    assert {g.source for g in small} == {"_bottle"}
    r_small = kb.get_prop("small_bottle", "shape")[0].radius
    r_big = kb.get_prop("big_bottle", "shape")[0].radius
    assert r_big > r_small
    for s, b in zip(small, big):
        assert b.grasp > s.grasp and b.pre_grasp > s.pre_grasp  # a bigger bottle gets wider openings
        assert s.grasp == pytest.approx(2 * r_small - 0.01) and b.grasp == pytest.approx(2 * r_big - 0.01)
        assert b.grasp_frame.p[2] > s.grasp_frame.p[2]  # at the same fraction of a taller body
    first = small[0]
    assert first.approach_frame.distance(first.grasp_frame)[0] == pytest.approx(0.10)


# --- task frames -----------------------------------------------------------------------
def test_task_frame_by_name_inherited_and_overridden(kb: KnowledgeBase, gadgets_kb: KnowledgeBase) -> None:
    fill = kb.get_prop("ketchup_bottle", "taskFrame", "fill")  # from _container
    assert isinstance(fill, TaskFrame) and fill.name == "fill"
    _, src = kb.get_prop_with_source("ketchup_bottle", "taskFrame", "fill")
    assert src is not None and src.cls == "_container"
    _, own = kb.get_prop_with_source("bowl", "taskFrame", "fill")  # the bowl overrides _container's fill
    assert own is not None and own.cls == "bowl"
    tip, src = gadgets_kb.get_prop_with_source("mini_gizmo", "taskFrame", "tip")
    assert tip.pose.p[2] == pytest.approx(0.3) and src is not None and src.cls == "gizmo"
    with pytest.raises(OntologyError, match="bowl has no taskFrame for 'outlet'"):
        kb.get_prop("bowl", "taskFrame", "outlet")


def test_task_frames_merge_by_name(gadgets_kb: KnowledgeBase) -> None:
    frames = {f.name: f for f in gadgets_kb.get_prop("mini_gizmo", "taskFrame")}
    assert set(frames) == {"tip", "base"}
    assert frames["tip"].pose.p[2] == pytest.approx(0.3)  # gizmo's, not _gadget's 0.1
    sources = {f.name: s.cls for f, s in gadgets_kb.task_frames("mini_gizmo")}
    assert sources == {"tip": "gizmo", "base": "_gadget"}


# --- geometry and derived values -----------------------------------------------------------
def test_geometry_and_footprint(kb: KnowledgeBase) -> None:
    geo = kb.get_prop("ketchup_dispenser", "geometry")
    assert isinstance(geo, Geometry) and geo.articulated and set(geo.links) == {"base", "pump"}
    assert kb.get_prop("small_bottle", "footprint") == Footprint("circle", radius=0.03)
    derived, src = kb.get_prop_with_source("ketchup_dispenser", "footprint")  # none written: from the shapes
    assert derived.kind == "rectangle" and src is not None and src.note == "derived from pc:shape"
    assert [s.kind for s in kb.get_prop("tray", "shape")] == ["box"] * 5  # several values, in written order


def test_instance_lookup_goes_through_its_class(fresh_kb: Callable[..., KnowledgeBase]) -> None:
    k = fresh_kb("serve_ketchup_dispenser")
    assert k.get_prop("ketchup_dispenser", "pumpStroke") == pytest.approx(0.025)
    assert k.get_prop("bowl", "taskFrame", "fill") == k.get_prop("bowl", "taskFrame", "fill")
    with pytest.raises(OntologyError, match=r"no class or instance 'bowll' \(did you mean 'bowl'\?\)"):
        k.get_prop("bowll", "mass")


def test_effective_props_lists_values_with_sources(gadgets_kb: KnowledgeBase) -> None:
    props = gadgets_kb.effective_props("mini_gizmo")
    assert props["mass"][1].cls == "gizmo" and props["servingHeight"][1].cls == "_gadget"
    assert props["graspSet[two_finger]"][1].cls == "mini_gizmo"
    assert props["graspSet[suction]"][1].cls == "_gadget"


def test_templates_own_inherited_overridden(gadgets_kb: KnowledgeBase) -> None:
    uses = {(u.template.name, u.status) for u in gadgets_kb.templates_for("mini_gizmo")}
    assert uses == {("_object.pick", "inherited"), ("_object.place", "inherited"),
                    ("gizmo.poke", "inherited"), ("_gadget.poke", "overridden")}
    own = {u.template.name: u for u in gadgets_kb.templates_for("gizmo")}
    assert own["gizmo.poke"].status == "own" and own["gizmo.poke"].overrides == ("_gadget.poke",)
    assert own["_gadget.poke"].overridden_by == "gizmo.poke"


def test_robot_description(kb: KnowledgeBase) -> None:
    justin = kb.robot("justin")
    assert [m.name for m in justin.manipulators] == ["right_arm", "left_arm"]
    assert {m.hand for m in justin.manipulators} == {"two_finger"}
    assert len(kb.robot("single_arm").manipulators) == 1
    with pytest.raises(OntologyError, match=r"unknown robot 'justine' \(did you mean 'justin'\?\)"):
        kb.robot("justine")
