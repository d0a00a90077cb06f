"""The world graph: instances, poses, facts, failures, snapshots, saving and loading."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Callable

import pytest

from kb import FailureReason, FailureRecord, KnowledgeBase, OntologyError, Pose, WorldError
from kb.namespaces import WORLD, XSD


def unreachable(obj: str, arm: str, kind: str = "no_ik", *depends: str) -> FailureRecord:
    return FailureRecord("unreachable", (obj, arm), FailureReason(kind, f"{kind} for {arm}"), (), depends)


@pytest.fixture
def pnp(fresh_kb: Callable[..., KnowledgeBase]) -> KnowledgeBase:
    return fresh_kb("pick_and_place")


def test_scene_creates_the_world(pnp: KnowledgeBase) -> None:
    w = pnp.world
    assert w.instances() == ["big_bottle", "left_arm", "right_arm", "small_bottle", "table", "tray"]
    assert w.robot() == "justin"
    assert ("on", "big_bottle", "tray") in w.facts() and ("free", "right_arm") in w.facts()
    assert w.instances("_bottle") == ["big_bottle", "small_bottle"]  # subclasses included
    assert w.instances("_object") == ["big_bottle", "small_bottle", "table", "tray"]
    top = pnp.get_prop("table", "supportArea").offset.p[2]
    assert w.pose("small_bottle").p[2] == pytest.approx(top)  # 'at' places it on the support's top


def test_add_set_pose_remove(pnp: KnowledgeBase) -> None:
    w = pnp.world
    w.add_instance("cup", "bowl", pose=Pose.parse("0.5 0 0.75 0 0 90"), probability=0.8)
    assert w.class_of("cup") == "bowl" and w.probability("cup") == pytest.approx(0.8)
    assert w.pose("cup").rpy_deg()[2] == pytest.approx(90)
    w.set_pose("cup", Pose.parse("0.6 0.1 0.75"))
    assert w.pose("cup").p == pytest.approx((0.6, 0.1, 0.75))
    w.assert_fact("on", "cup", "table")
    assert w.holds("on", "cup", "table")
    w.remove_instance("cup")
    assert not w.has("cup") and not any("cup" in f for f in w.facts())


def test_world_errors(pnp: KnowledgeBase) -> None:
    w = pnp.world
    with pytest.raises(WorldError, match=r"instance 'tray' already exists \(a tray\)"):
        w.add_instance("tray", "tray")
    with pytest.raises(OntologyError, match=r"unknown class 'bowel' \(did you mean 'bowl'\?\)"):
        w.add_instance("cup", "bowel")
    with pytest.raises(WorldError, match=r"no instance 'trey' in the world \(did you mean 'tray'\?\)"):
        w.pose("trey")
    with pytest.raises(WorldError, match=r"\(on table small_bottle\): small_bottle is a small_bottle, not a _surface"):
        w.assert_fact("on", "table", "small_bottle")
    with pytest.raises(WorldError, match=r"unknown predicate 'onn' \(did you mean 'on'\?\)"):
        w.assert_fact("onn", "small_bottle", "tray")
    with pytest.raises(WorldError, match="free takes 1 argument"):
        w.assert_fact("free", "right_arm", "left_arm")


def test_a_pose_out_of_range_or_not_finite_is_refused_whoever_computed_it(pnp: KnowledgeBase) -> None:
    w = pnp.world
    before = w.pose("small_bottle")
    bad = [Pose((float("nan"), 0.0, 0.75), (1.0, 0.0, 0.0, 0.0)), Pose((0.5, 1e9, 0.75), (1.0, 0.0, 0.0, 0.0)),
           Pose((0.5, 0.0, 0.75), (float("inf"), 0.0, 0.0, 0.0))]
    for pose in bad:
        with pytest.raises(WorldError, match=r"pose of 'small_bottle': (coordinate|rotation)"):
            w.set_pose("small_bottle", pose)
        assert w.pose("small_bottle") == before


def test_snapshot_and_restore(pnp: KnowledgeBase) -> None:
    w = pnp.world
    snap = w.snapshot()
    facts, pose = w.facts(), w.pose("small_bottle")
    w.retract_fact("on", "small_bottle", "table")
    w.assert_fact("on", "small_bottle", "tray")
    w.set_pose("small_bottle", Pose.parse("0.6 -0.16 0.76"))
    w.add_instance("cup", "bowl")
    w.add_failure(unreachable("small_bottle", "right_arm"))
    w.restore(snap)
    assert w.facts() == facts and w.pose("small_bottle") == pose and not w.has("cup") and not w.failures()


def test_failures_live_in_their_own_graph(pnp: KnowledgeBase) -> None:
    w = pnp.world
    w.add_failure(unreachable("small_bottle", "right_arm"))
    assert w.holds("unreachable", "small_bottle", "right_arm")
    (f,) = w.failures()
    assert f.fact == ("unreachable", "small_bottle", "right_arm") and f.reason.kind == "no_ik"
    res = pnp.query("""SELECT ?kind WHERE { GRAPH <https://w3id.org/pragmata/world#failures> {
        ?f a pc:Failure ; pc:arg1 w:small_bottle ; pc:reason/pc:kind ?kind } }""")
    assert res.column("kind") == ["no_ik"]
    in_world = pnp.query("ASK { GRAPH ?g { w:small_bottle p:unreachable w:right_arm } }")
    assert in_world.boolean is False  # the fact is the node, not a bare triple beside it
    w.clear_failures()
    assert not w.holds("unreachable", "small_bottle", "right_arm")


def test_save_and_reload_round_trip(pnp: KnowledgeBase, fresh_kb: Callable[..., KnowledgeBase],
                                    tmp_path: Path) -> None:
    w = pnp.world
    w.set_joint_values("table", {})  # nothing set: no triple
    w.add_failure(unreachable("small_bottle", "left_arm", "collision"))
    path = w.save(tmp_path / "world.trig")
    other = fresh_kb()
    other.world.load(path)
    assert other.world.instances() == w.instances()
    assert other.world.facts() == w.facts()
    for name in w.instances():
        if w.has_pose(name):
            assert other.world.pose(name).distance(w.pose(name))[0] == pytest.approx(0, abs=1e-6)
    assert [f.fact for f in other.world.failures()] == [("unreachable", "small_bottle", "left_arm")]
    other.world.clear_failures()  # failure facts went back to the failure graph
    assert not other.world.holds("unreachable", "small_bottle", "left_arm")
    assert other.world.robot() == "justin"


def test_save_is_atomic_when_writing_fails(pnp: KnowledgeBase, tmp_path: Path,
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    target = tmp_path / "world.ttl"
    target.write_text("old contents\n")
    os.chmod(target, 0o640)

    def broken_replace(src: str, dst: str) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(WorldError, match=r"cannot write the world to .*world.ttl \(nothing was changed\): "
                                         "No space left on device"):
        pnp.world.save(target)
    assert target.read_text() == "old contents\n"
    assert [p.name for p in tmp_path.iterdir()] == ["world.ttl"]  # no temp file left behind
    monkeypatch.undo()
    pnp.world.save(target)
    assert target.read_text().startswith("# pragmata world graph")
    assert target.stat().st_mode & 0o777 == 0o640  # the old file's mode is kept


def test_save_fails_mid_write(pnp: KnowledgeBase, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    target = tmp_path / "world.ttl"
    target.write_text("old contents\n")
    real_fdopen = os.fdopen

    class HalfWriter:
        def __init__(self, f: object) -> None:
            self.f = f

        def __enter__(self) -> "HalfWriter":
            return self

        def __exit__(self, *exc: object) -> None:
            self.f.close()  # type: ignore[attr-defined]

        def write(self, data: bytes) -> None:
            self.f.write(data[: len(data) // 2])  # type: ignore[attr-defined]
            raise OSError(5, "Input/output error")

    monkeypatch.setattr(os, "fdopen", lambda fd, mode: HalfWriter(real_fdopen(fd, mode)))
    with pytest.raises(WorldError, match="Input/output error"):
        pnp.world.save(target)
    assert target.read_text() == "old contents\n"
    assert len(list(tmp_path.iterdir())) == 1


def test_save_into_a_missing_folder(pnp: KnowledgeBase, tmp_path: Path) -> None:
    with pytest.raises(WorldError, match=r"cannot write the world to .*gone/world.ttl: No such file or directory"):
        pnp.world.save(tmp_path / "gone" / "world.ttl")


def test_load_a_broken_world_file(fresh_kb: Callable[..., KnowledgeBase], tmp_path: Path) -> None:
    bad = tmp_path / "world.ttl"
    bad.write_text("@prefix w: <https://w3id.org/pragmata/world#> .\n\nw:a w:b \n")
    k = fresh_kb()
    with pytest.raises(WorldError, match=r"world.ttl:\d+: world file does not parse"):
        k.world.load(bad)
    bad.write_text("@prefix w: <https://w3id.org/pragmata/world#> .\n"
                   "@prefix pc: <https://w3id.org/pragmata/core#> .\nw:savedWorld pc:formatVersion 2 .\n"
                   "@prefix p: <https://w3id.org/pragmata/object#> .\nw:a a p:bowel .\n")
    with pytest.raises(WorldError, match=r"world.ttl: instance 'a' is of unknown class 'bowel'"):
        k.world.load(bad)
    assert k.world.instances() == []  # nothing of it stayed


def test_scene_robot_override(fresh_kb: Callable[..., KnowledgeBase]) -> None:
    from kb import SceneError, load_scene

    k = fresh_kb()
    scene = load_scene(k, "scenes/pick_and_place.yaml", robot="single_arm")
    assert scene.robot == "single_arm" and k.world.instances("_manipulator") == ["arm"]
    with pytest.raises(SceneError, match=r"unknown robot 'single_armm' \(did you mean 'single_arm'\?\)"):
        load_scene(fresh_kb(), "scenes/pick_and_place.yaml", robot="single_armm")


def test_a_pose_and_joint_values_are_typed_nodes_the_instance_owns(fresh_kb: Callable[..., KnowledgeBase]) -> None:
    k = fresh_kb("serve_ketchup_dispenser")
    before = set(k.world.quads())
    k.world.set_pose("bowl", Pose.from_xyz_rpy((0.6, -0.2, 0.75), (0, 0, 30)))
    assert {q.subject.value for q in set(k.world.quads()) ^ before} == {WORLD + "bowl.pose"}  # one subject
    ((x, yaw),) = k.query("SELECT ?x ?yaw WHERE { w:bowl pc:position [ a pc:Pose ; pc:x ?x ; pc:yaw ?yaw ] }").rows
    assert (x.value, yaw.value, x.datatype.value) == ("0.6", "30", XSD + "decimal")
    k.world.set_joint_values("ketchup_dispenser", {"pump_joint": 0.02})
    ((joint, value),) = k.query("SELECT ?j ?v WHERE { w:ketchup_dispenser pc:jointValues [ a pc:JointValue ; "
                                "pc:joint ?j ; pc:value ?v ] }").rows
    assert (joint.value, value.value) == ("pump_joint", "0.02")
    assert k.world.joint_values("ketchup_dispenser") == {"pump_joint": 0.02}
    k.world.set_robot_base(Pose.from_xyz_rpy((0.1, 0, 0)))
    assert k.world.robot_base() == Pose.from_xyz_rpy((0.1, 0, 0)) and k.world.base_pose().p == (0.1, 0.0, 0.0)
    k.world.remove_instance("ketchup_dispenser")  # its joint value nodes go with it
    k.world.clear_pose("bowl")  # and a cleared pose leaves no node behind
    left = {q.subject.value for q in k.world.quads()}
    assert not {s for s in left if s.startswith((WORLD + "ketchup_dispenser", WORLD + "bowl."))}


def test_experience_parameters_are_typed_nodes_and_read_back_the_same(fresh_kb: Callable[..., KnowledgeBase]) -> None:
    import json

    from kb import ExperienceRecord

    k = fresh_kb("pick_and_place")
    params = {"placement": [0.6123, -0.2], "sample": 3, "flipped": False, "grasp": "ring_90", "yaw": 1e-07,
              "extra": {"nested": [1, "a"]}}
    k.world.record_experience([ExperienceRecord("_object.place", "small_bottle", "sample 3", json.dumps(params),
                                                ("small_bottle", "tray", "right_arm"), 7, "r1")])
    (rec,) = k.world.experience()
    assert json.loads(rec.params) == params and rec.seed == 7
    rows = k.query("""SELECT ?i ?v WHERE { GRAPH w:experience { ?e pc:param ?p .
        ?p pc:name "placement" ; pc:index ?i ; pc:value ?v } } ORDER BY ?i""").rows
    assert [(i.value, v.value, v.datatype.value) for i, v in rows] == [("0", "0.6123", XSD + "decimal"),
                                                                      ("1", "-0.2", XSD + "decimal")]
    ((seed, small),) = k.query("""SELECT ?s ?v WHERE { GRAPH w:experience { ?e pc:seed ?s ; pc:param ?p .
        ?p pc:name "yaw" ; pc:value ?v } }""").rows
    assert (seed.datatype.value, small.value) == (XSD + "integer", "0.0000001")  # a decimal has no exponent
