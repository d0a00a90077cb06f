"""Obstacles become facts: ``(obstructs ?x ?o ?t)`` is written when a movable object is in the way,
and the replanned solution moves it first (the crowded tray and the blocked scene, real SAPIEN, seed 0)."""

from __future__ import annotations

from pathlib import Path

import json

import pytest

from grounding.trace import validate

from kb import FailureReason, FailureRecord, KnowledgeBase, WorldError, load_kb, load_scene
from reasoner.obstacles import blame, movable
from reasoner.pddl import format_domain
from reasoner.run import run_task
from reasoner.solve import plan_goal

SCENES = Path(__file__).resolve().parents[2] / "scenes"
CROWDED_GOAL = "(on small_bottle narrow_tray)"

OBSTACLES = """SELECT ?x ?o ?t ?status ?kind ?obstacle ?step ?template WHERE { GRAPH w:failures {
    ?f a pc:Failure ; pc:factPredicate p:obstructs ; pc:arg1 ?x ; pc:arg2 ?o ; pc:arg3 ?t ; pc:status ?status ;
       pc:step ?step ; pc:template ?template ; pc:reason [ pc:kind ?kind ; pc:obstacle ?obstacle ] } }"""


def world(scene: str) -> KnowledgeBase:
    kb = load_kb(use_env=False)
    load_scene(kb, SCENES / scene)
    return kb


def test_an_obstacle_fact_makes_the_planner_move_the_obstacle_elsewhere_first() -> None:
    kb = world("pick_and_place_crowded.yaml")
    assert [str(s) for s in plan_goal(kb, CROWDED_GOAL).steps] == [
        "_object.pick small_bottle right_arm table", "_object.place small_bottle narrow_tray right_arm"]
    kb.world.add_failure(FailureRecord("obstructs", ("medium_bottle", "small_bottle", "narrow_tray"),
                                       FailureReason("no_alternative", "no free spot", (), "medium_bottle"),
                                       depends_on=("medium_bottle", "narrow_tray"), step=2,
                                       template="_object.place"))
    assert kb.world.holds("obstructs", "medium_bottle", "small_bottle", "narrow_tray")
    out = plan_goal(kb, CROWDED_GOAL)
    steps = [str(s) for s in out.steps]
    assert "obstructs-pending" in format_domain(out.task.domain)
    moved = next(i for i, s in enumerate(steps) if s.startswith("_object.place medium_bottle"))
    assert steps[moved].split()[2] != "narrow_tray"  # not put back where it was in the way
    assert moved < steps.index(next(s for s in steps if s.startswith("_object.place small_bottle narrow_tray")))
    assert all(len(s.args) == 3 for s in out.steps)  # the clearing variant is handed on as the template itself


def test_a_static_obstacle_is_not_blamed_and_three_argument_facts_are_failure_facts_only() -> None:
    kb = world("pick_and_place_unreachable.yaml")
    assert not movable(kb, "cubby") and not movable(kb, "table") and movable(kb, "small_bottle")
    assert blame(kb, obj="small_bottle", support="table", args=("small_bottle", "right_arm", "table"),
                 alternatives=(("pick_1", "cubby"), ("pick_2", "cubby")), in_the_way=()) is None
    assert len(kb.world.signature("obstructs").types) == 3
    with pytest.raises(WorldError, match="failure fact"):
        kb.world.assert_fact("obstructs", "cubby", "small_bottle", "table")


def check_saved(kb: KnowledgeBase, path: Path, fact: dict[str, str]) -> None:
    saved = kb.world.save(path)
    assert "obstructs" in saved.read_text()
    loaded = load_kb(use_env=False)
    load_scene(loaded, saved)
    rows = loaded.query(OBSTACLES).values()
    assert len(rows) == 1 and {k: rows[0][k] for k in fact} == fact
    # the obstacle moved, so the fact no longer constrains planning (it expired by its fingerprint)
    assert rows[0]["status"] == "expired"


def test_crowded_tray_solved_by_moving_the_medium_bottle_first(tmp_path: Path) -> None:
    kb = world("pick_and_place_crowded.yaml")
    res = run_task(kb, CROWDED_GOAL, seed=0, scene="pick_and_place_crowded")
    assert res.success, res.message
    assert res.failures == (("obstructs", "medium_bottle", "small_bottle", "narrow_tray"),)
    first, second = res.trace.plans
    assert first.result == "failed" and first.failure is not None
    assert first.failure["fact"] == "(obstructs medium_bottle small_bottle narrow_tray)"
    assert first.failure["obstacle"] == "medium_bottle" and first.failure["in_the_way"] == ["medium_bottle"]
    assert second.result == "success" and res.trace.replans == 1
    validate(json.loads(json.dumps(res.trace.to_json())))  # the schema knows the obstacle fields
    steps = [str(s) for s in res.steps]
    assert steps.index(next(s for s in steps if s.startswith("_object.place medium_bottle"))) < \
        steps.index("_object.place small_bottle narrow_tray " + steps[-1].split()[-1])
    assert kb.world.holds("on", "small_bottle", "narrow_tray") and not kb.world.holds("on", "medium_bottle",
                                                                                     "narrow_tray")
    assert res.execution is not None and res.execution.ok
    check_saved(kb, tmp_path / "crowded.trig", {"x": "w:medium_bottle", "o": "w:small_bottle",
                                                "t": "w:narrow_tray", "obstacle": "w:medium_bottle",
                                                "template": "p:_object.place"})


def test_blocked_solved_by_moving_the_blocker_first(tmp_path: Path) -> None:
    kb = world("blocked.yaml")
    res = run_task(kb, "(on target tray)", seed=0, scene="blocked")
    assert res.success, res.message
    assert res.failures == (("obstructs", "blocker", "target", "table"),)
    first, second = res.trace.plans
    assert first.failure is not None and first.failure["fact"] == "(obstructs blocker target table)"
    assert any("blocker" in a.reason for a in first.attempts if not a.ok)  # the collision it was blamed for
    steps = [str(s) for s in second.steps]
    assert steps[0].startswith("_object.pick blocker") and steps[1].startswith("_object.place blocker tray")
    assert kb.world.holds("on", "target", "tray") and kb.world.holds("on", "blocker", "tray")
    assert res.execution is not None and res.execution.ok
    check_saved(kb, tmp_path / "blocked.trig", {"x": "w:blocker", "o": "w:target", "t": "w:table",
                                                "kind": "collision", "obstacle": "w:blocker",
                                                "template": "p:_object.pick"})
