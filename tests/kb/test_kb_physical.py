"""A world that must be physically true (kb.physical): no false alarm on any scene or saved world of the
repository, and each world that cannot be refused with its kind, objects, distance, file and line."""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any, Callable

import pytest
import yaml

from kb import KnowledgeBase, load_kb, load_scene
from kb.errors import SceneError
from kb.physical import CONTACT_TOLERANCE, PhysicalError, check_physical, contact_tolerance

ROOT = Path(__file__).resolve().parent.parent.parent
FIXTURES = ROOT / "tests" / "fixtures"
PHYSICAL = FIXTURES / "kb" / "physical"
CASES = yaml.safe_load((PHYSICAL / "cases.yaml").read_text(encoding="utf-8"))["worlds"]

#: every valid scene, saved world and scene fixture of the repository, with the extra ontology it needs
#: (the fixtures under kb/inputs are bad input with their own errors: tests/kb/test_kb_inputs.py)
WORLDS: list[tuple[Path, tuple[str, ...]]] = [(p, ()) for p in sorted((ROOT / "scenes").glob("*.yaml"))] + [
    (FIXTURES / s, tuple(extra)) for s, extra in [
        ("grounding/ghost.yaml", ["grounding/ghost"]),
        ("grounding/out_of_reach.yaml", []),
        ("kb/scenes/gadgets.yaml", ["kb/ontology/gadgets"]),
        ("kb/scenes/glass.yaml", ["kb/owl/inconsistent"]),
        ("objects/scenes/cereal.yaml", ["objects/ontology"]),
        ("objects/scenes/mustard.yaml", ["objects/ontology"]),
        ("plugins/vial.yaml", ["plugins/ontology"]),
        ("reasoner/override/crate.yaml", ["reasoner/override"]),
        ("reasoner/override/glass_and_bottle.yaml", ["reasoner/override"]),
        ("reasoner/override/glass_unsteady.yaml", ["reasoner/override"]),
        ("reasoner/portable/unreachable_right.yaml", []),
        ("reasoner/requirements/board.yaml", ["reasoner/requirements/good"]),
        ("reasoner/requirements/mayo.yaml", ["reasoner/requirements/good"]),
        ("reasoner/scenes/serve_ketchup_both.yaml", []),
        ("reasoner/substitution/sponge_only.yaml", []),
        ("kb/physical/scenes/small_gap.yaml", []),
        ("kb/physical/worlds/valid.trig", []),
    ]]


@functools.lru_cache(maxsize=None)
def _kb(extra: tuple[str, ...]) -> KnowledgeBase:
    """One knowledge base per set of extra folders, shared: each test leaves its world empty again."""
    return load_kb([FIXTURES / e for e in extra], use_env=False)


def test_every_scene_fixture_is_listed() -> None:
    """A new scene fixture must join WORLDS (or be bad input): no file escapes the no-false-alarm test."""
    listed = {p.resolve() for p, _ in WORLDS}
    bad = {p.resolve() for p in (FIXTURES / "kb" / "inputs").rglob("*")} | \
        {(PHYSICAL / c["file"]).resolve() for c in CASES} | \
        {(FIXTURES / "kb" / "scenes" / n).resolve() for n in ("abstract.yaml", "unknown_class.yaml")}
    for path in sorted(FIXTURES.rglob("*.yaml")) + sorted((ROOT / "scenes").glob("*.yaml")):
        if path.resolve() in bad:
            continue
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
        if isinstance(data, dict) and "objects" in data:
            assert path.resolve() in listed, f"{path} is a scene but not in WORLDS"


@pytest.mark.parametrize(("path", "extra"), WORLDS, ids=[str(p.relative_to(ROOT)) for p, _ in WORLDS])
def test_no_false_alarm(path: Path, extra: tuple[str, ...], tmp_path: Path) -> None:
    """Every scene loads, and so does the world it makes once saved (TriG and N-Quads)."""
    k = _kb(extra)
    empty = k.world.snapshot()
    try:
        load_scene(k, path)
        objects = set(k.world.instances())
        for suffix in (".trig", ".nq"):
            saved = tmp_path / f"world{suffix}"
            k.world.save(saved)
            k.world.restore(empty)
            load_scene(k, saved)
            assert set(k.world.instances()) == objects
    finally:
        k.world.restore(empty)


def _state(k: KnowledgeBase) -> list[str]:
    return sorted(map(str, k.store.ox))


def _check(err: PhysicalError, case: dict[str, Any]) -> None:
    assert (err.kind, list(err.objects), err.line) == (case["kind"], case["objects"], case["line"])
    assert err.distance == pytest.approx(case["distance"], abs=1e-4)
    assert err.path is not None and Path(err.path).resolve() == (PHYSICAL / case["file"]).resolve()
    assert err.message == case["error"]


@pytest.mark.parametrize("case", [pytest.param(c, id=c["id"]) for c in CASES if not c.get("start")])
def test_world_that_cannot_be_is_refused_on_load(case: dict[str, Any],
                                                 fresh_kb: Callable[..., KnowledgeBase]) -> None:
    k = fresh_kb()
    before = _state(k)
    with pytest.raises(PhysicalError) as err:
        load_scene(k, PHYSICAL / case["file"])
    _check(err.value, case)
    assert isinstance(err.value, SceneError)
    assert _state(k) == before  # nothing half-loaded


@pytest.mark.parametrize("case", [pytest.param(c, id=c["id"]) for c in CASES if c.get("start")])
def test_robot_inside_an_object_is_refused_when_grounding_starts(case: dict[str, Any],
                                                                 fresh_kb: Callable[..., KnowledgeBase]) -> None:
    from grounding.session import Grounding

    k = fresh_kb()
    load_scene(k, PHYSICAL / case["file"])  # the objects alone are fine
    with pytest.raises(PhysicalError) as err:
        Grounding(k)
    _check(err.value, case)


def test_the_tolerance_decides(fresh_kb: Callable[..., KnowledgeBase]) -> None:
    """A 2 cm hover is refused at the default tolerance, accepted at 3 cm; bad tolerances are refused."""
    hovering = PHYSICAL / "scenes" / "hovering.yaml"
    k = fresh_kb()
    load_scene(k, hovering, contact_tolerance=0.03)
    assert k.world.holds("on", "small_bottle", "table")
    with pytest.raises(PhysicalError, match="tolerance 0.005 m"):
        check_physical(k)
    for bad in (0, -0.01, float("nan"), float("inf"), 0.06, "0.01", True):
        with pytest.raises(ValueError, match="contact_tolerance must be a positive number of metres up to 0.05"):
            contact_tolerance(bad)
    assert contact_tolerance(CONTACT_TOLERANCE) == CONTACT_TOLERANCE


def test_the_setting_is_range_checked_with_the_others() -> None:
    from grounding.simstate import Settings
    from kb.errors import GroundingError

    assert Settings.from_dict({"contact_tolerance": 0.01}).contact_tolerance == 0.01
    with pytest.raises(GroundingError, match="setting contact_tolerance must be a positive number of metres"):
        Settings.from_dict({"contact_tolerance": 1.0})
