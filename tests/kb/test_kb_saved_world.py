"""Saved worlds keep every named graph (TriG, N-Quads), Turtle exports the world graph alone, and a
file another run changed since it was read is never overwritten."""

from __future__ import annotations

import json
from pathlib import Path

import pyoxigraph as ox
import pytest

from kb import (ExperienceRecord, FailureReason, FailureRecord, KnowledgeBase, SceneError, TriedAlternative,
                WorldError, load_kb, load_scene)
from kb.errors import WorldFormatError
from kb.namespaces import EXPERIENCE_GRAPH, FAILURES_GRAPH
from kb.worldfile import format_quad

ROOT = Path(__file__).resolve().parents[2]


def _world() -> KnowledgeBase:
    kb = load_kb(use_env=False)
    load_scene(kb, ROOT / "scenes" / "pick_and_place_unreachable.yaml")
    reason = FailureReason("collision", "collision between right_arm_link4 and cubby/roof",
                           ("right_arm_link4", "cubby/roof"), "cubby", (("alternatives", 8.0),))
    tried = (TriedAlternative("pick_1", "grasp ring_180", "failed", reason, "plan_to"),
             TriedAlternative("pick_2", "grasp ring_225", "failed", FailureReason("no_ik", "no IK"), "plan_to"))
    kb.world.add_failure(FailureRecord("unreachable", ("small_bottle", "right_arm"), reason, tried,
                                       ("table", "cubby"), 1, "_object.pick", "run1", 0))
    kb.world.record_experience([ExperienceRecord("_object.pick", "small_bottle", "grasp ring_90",
                                                 json.dumps({"grasp": "ring_90"}), ("small_bottle", "left_arm",
                                                                                    "table"), 0, "run1")])
    return kb


def _graph_sizes(kb: KnowledgeBase) -> dict[str, int]:
    out = {}
    for name, g in (("world", ox.DefaultGraph()), ("failures", ox.NamedNode(FAILURES_GRAPH)),
                    ("experience", ox.NamedNode(EXPERIENCE_GRAPH))):
        out[name] = sum(1 for _ in kb.store.quads(None, None, None, g))
    return out


@pytest.mark.parametrize("suffix", [".trig", ".nq"])
def test_saved_world_round_trips_every_named_graph(tmp_path: Path, suffix: str) -> None:
    kb = _world()
    saved = kb.world.save(tmp_path / f"world{suffix}")
    kb2 = load_kb(use_env=False)
    scene = load_scene(kb2, saved)  # a scene loader accepts a saved world
    assert scene.goal is None and scene.robot == "justin"
    assert set(kb2.world.quads()) == set(kb.world.quads())  # quad for quad, graph for graph
    sizes = _graph_sizes(kb2)
    assert sizes == _graph_sizes(kb) and all(sizes.values())
    (f,) = kb2.world.failures()
    assert f.fact == ("unreachable", "small_bottle", "right_arm") and not f.expired
    assert f.reason.pair == ("right_arm_link4", "cubby/roof") and [t.attempt for t in f.tried] == ["pick_1", "pick_2"]
    assert kb2.world.experience("_object.pick", "small_bottle")[0].alternative == "grasp ring_90"


def test_turtle_export_has_the_world_graph_only(tmp_path: Path) -> None:
    kb = _world()
    saved = kb.world.save(tmp_path / "world.ttl")
    text = saved.read_text()
    assert text.startswith("# pragmata world graph only: failure facts and experience are not exported")
    assert "pc:Failure" not in text and "pc:Experience" not in text
    parsed = set(ox.parse(saved.read_bytes(), format=ox.RdfFormat.TURTLE))
    world_only = {ox.Triple(q.subject, q.predicate, q.object)
                  for q in kb.store.quads(None, None, None, ox.DefaultGraph())}
    stated = format_quad()  # the file says its format version; loading drops it
    assert {ox.Triple(q.subject, q.predicate, q.object) for q in parsed} == \
        world_only | {ox.Triple(stated.subject, stated.predicate, stated.object)}
    kb2 = load_kb(use_env=False)
    load_scene(kb2, saved)
    assert kb2.world.failures() == [] and kb2.world.experience() == []
    assert _graph_sizes(kb2) == {"world": len(world_only), "failures": 0, "experience": 0}


def test_an_old_flattened_turtle_world_is_a_clear_error(tmp_path: Path) -> None:
    old = tmp_path / "old.ttl"
    old.write_text("@prefix pc: <https://w3id.org/pragmata/core#> .\n@prefix w: <https://w3id.org/pragmata/world#> .\n"
                   "w:failure_1 a pc:Failure ; pc:fact \"(unreachable small_bottle right_arm)\" .\n")
    kb = load_kb(use_env=False)
    with pytest.raises(SceneError, match=r"old\.ttl: a world saved by an older pragmata .* save with "
                                         r"--save-world NAME\.trig"):
        load_scene(kb, old)
    assert kb.world.instances() == []


def test_a_graph_that_is_not_the_worlds_is_refused(tmp_path: Path) -> None:
    bad = tmp_path / "bad.trig"
    bad.write_text("@prefix w: <https://w3id.org/pragmata/world#> .\nw:other { w:a w:b w:c . }\n")
    kb = load_kb(use_env=False)
    with pytest.raises(WorldError, match=r"bad\.trig: graph <https://w3id.org/pragmata/world#other> is not one of "
                                         r"a saved world's"):
        kb.world.load(bad)
    assert kb.world.quads() == []


def test_an_unknown_suffix_is_refused_before_anything_is_written(tmp_path: Path) -> None:
    kb = _world()
    with pytest.raises(WorldError, match=r"world\.json: a saved world is \.trig or \.nq \(every graph\) or \.ttl"):
        kb.world.save(tmp_path / "world.json")
    assert list(tmp_path.iterdir()) == []


def test_saved_world_cannot_change_robot(tmp_path: Path) -> None:
    saved = _world().world.save(tmp_path / "world.trig")
    with pytest.raises(SceneError, match="keeps its robot"):
        load_scene(load_kb(use_env=False), saved, robot="single_arm")


def test_malformed_saved_world_names_file_and_line(tmp_path: Path) -> None:
    bad = tmp_path / "broken.trig"
    bad.write_text("@prefix w: <https://w3id.org/pragmata/world#> .\nw:a w:b .\n")
    kb = load_kb(use_env=False)
    with pytest.raises(SceneError, match=r"broken\.trig:2: world file does not parse"):
        load_scene(kb, bad)
    assert kb.world.instances() == []  # nothing half-loaded


def test_the_second_of_two_saves_of_one_file_is_refused(tmp_path: Path) -> None:
    path = _world().world.save(tmp_path / "world.trig")
    first, second = load_kb(use_env=False), load_kb(use_env=False)
    load_scene(first, path)
    load_scene(second, path)
    first.world.clear_failures()  # each run changes the world it loaded ...
    second.world.set_pose("tray", second.world.pose("tray"))
    first.world.save(path)  # ... the first to save wins
    written = path.read_bytes()
    with pytest.raises(WorldError, match=r"world\.trig changed since this run read it \(another run saved it\?\); "
                                         r"not overwritten"):
        second.world.save(path)
    assert path.read_bytes() == written  # the first run's world is kept, untouched
    assert [p.name for p in tmp_path.iterdir()] == ["world.trig"]  # no temp file left
    first.world.save(path)  # saving again what one wrote itself is fine


def test_a_file_created_while_a_run_worked_is_not_overwritten(tmp_path: Path) -> None:
    kb = _world()
    target = tmp_path / "out.nq"
    kb.world.expect_file(target)  # what `pragmata run --save-world` does before the run starts
    target.write_text("# another run's world\n")
    with pytest.raises(WorldError, match=r"out\.nq was created since this run read it"):
        kb.world.save(target)
    assert target.read_text() == "# another run's world\n"


def test_a_killed_saves_temp_file_is_removed_by_the_next_save_and_a_live_one_is_kept(tmp_path: Path) -> None:
    import fcntl
    import os

    kb = _world()
    target = tmp_path / "world.trig"
    orphans = [tmp_path / f".world.trig.dead{i}.tmp" for i in range(18)]  # what 18 killed saves left
    for o in orphans:
        o.write_bytes(b"half a world")
    live = tmp_path / ".world.trig.alive.tmp"  # a save of another process, writing right now
    live.write_bytes(b"being written")
    other = tmp_path / ".other.trig.dead.tmp"  # another file's temp: not this save's business
    other.write_bytes(b"x")
    fd = os.open(live, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        kb.world.save(target)
    finally:
        os.close(fd)
    assert sorted(p.name for p in tmp_path.iterdir()) == [".other.trig.dead.tmp", ".world.trig.alive.tmp",
                                                          "world.trig"]
    kb.world.save(target)  # the other save has died meanwhile (its lock is gone): its file goes too
    assert sorted(p.name for p in tmp_path.iterdir()) == [".other.trig.dead.tmp", "world.trig"]


def test_a_saved_world_is_typed_and_says_its_format_version(tmp_path: Path) -> None:
    kb = _world()
    kb.world.set_joint_values("table", {"leaf": 0.25})  # any instance may carry joint values
    saved = kb.world.save(tmp_path / "world.trig")
    quads = list(ox.parse(saved.read_bytes(), format=ox.RdfFormat.TRIG))
    pc = "https://w3id.org/pragmata/core#"
    assert not [q for q in quads if q.predicate.value in (pc + "position", pc + "basePose", pc + "jointValues")
                and isinstance(q.object, ox.Literal)]  # poses and joint values are nodes, never text
    assert not [q for q in quads if q.predicate.value == pc + "params"]  # parameters are nodes, never JSON text
    (version,) = [q.object for q in quads if q.predicate.value == pc + "formatVersion"]
    assert (version.value, version.datatype.value) == ("2", "http://www.w3.org/2001/XMLSchema#integer")
    kb2 = load_kb(use_env=False)
    kb2.world.load(saved)
    assert set(kb2.world.quads()) == set(kb.world.quads())  # the format statement is not part of the world
    assert kb2.world.joint_values("table") == {"leaf": 0.25}
    (exp,) = kb2.world.experience()
    assert (json.loads(exp.params), exp.seed) == ({"grasp": "ring_90"}, 0)
    rows = kb2.query("""SELECT ?x ?seed ?grasp WHERE { w:cubby pc:position [ pc:x ?x ] .
        GRAPH w:experience { ?e pc:seed ?seed ; pc:param [ pc:name "grasp" ; pc:value ?grasp ] } }""").rows
    ((x, seed, grasp),) = rows
    assert (x.datatype.value, seed.datatype.value) == ("http://www.w3.org/2001/XMLSchema#decimal",
                                                       "http://www.w3.org/2001/XMLSchema#integer")
    assert (float(x.value), int(seed.value), grasp.value) == (kb.world.pose("cubby").p[0], 0, "ring_90")


@pytest.mark.parametrize("statement, found", [("", 1), ("w:savedWorld pc:formatVersion 3 .", 3)])
def test_a_world_of_another_format_version_is_refused_saying_both_versions(tmp_path: Path, statement: str,
                                                                            found: int) -> None:
    old = tmp_path / "old.trig"
    old.write_text("@prefix pc: <https://w3id.org/pragmata/core#> .\n@prefix w: <https://w3id.org/pragmata/world#> .\n"
                   "@prefix p: <https://w3id.org/pragmata/object#> .\n"
                   f"w:table a p:table ; pc:position [ a pc:Pose ; pc:x 0.85 ; pc:y 0 ; pc:z 0 ] .\n{statement}\n")
    kb = load_kb(use_env=False)
    with pytest.raises(WorldFormatError) as err:
        kb.world.load(old)
    e = err.value
    assert (e.found, e.needed, e.kind) == (found, 2, "old_format" if found == 1 else "new_format")
    assert f"old.trig: a saved world of format version {found}" in str(e)
    if found == 1:
        assert "reads version 2" in str(e) and "run the scene again and save the world anew" in str(e)
    assert kb.world.instances() == []  # nothing of it was added
