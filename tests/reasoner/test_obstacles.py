"""Obstacles become facts: ``(obstructs ?x ?o ?t)`` is written when a movable object is in the way,
and the replanned solution moves it first (the crowded tray and the blocked scene, real SAPIEN, seed 0)."""

from __future__ import annotations

from pathlib import Path

import json

import pytest
from pddl.parser.domain import DomainParser
from pddl.parser.problem import ProblemParser
from threadpoolctl import threadpool_info

from grounding.trace import validate

from kb import FailureReason, FailureRecord, KnowledgeBase, WorldError, load_kb, load_scene
from reasoner.obstacles import blame, movable
from reasoner.pddl import check_plan, format_domain, portable_task
from reasoner.pddl.portable import format_portable_domain, format_portable_problem
from reasoner.run import RunResult, run_task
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


def test_crowded_tray_solved_by_moving_the_medium_bottle_first(
        tmp_path: Path, crowded_run: tuple[KnowledgeBase, RunResult]) -> None:
    kb, res = crowded_run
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
    threads: list[int] = []  # BLAS threads while the run says what it does (grounding/threads.py)
    res = run_task(kb, "(on target tray)", seed=0, scene="blocked", progress=lambda line: threads.extend(
        i["num_threads"] for i in ([] if threads else threadpool_info()) if i["user_api"] == "blas"))
    assert res.success, res.message
    assert threads and set(threads) == {1}
    # the second entry into the target's pick (the blocker placed elsewhere on the tray) takes over the
    # grasps that failed on the walls at the first (grounding/repeats.py): same grasp, same reason
    attempts = {a.id: a for p in res.trace.plans for a in p.attempts}
    repeated = [a for a in attempts.values() if "repeats" in a.params]
    assert len(repeated) >= 5
    for a in repeated:
        was = attempts[a.params["repeats"]]
        assert not a.ok and not was.ok and a.alternative == was.alternative and a.why == was.why
        assert "blocker" not in a.reason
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


# -- non-monotonic: the obstacle goes back once the obstructed object is down (scenes/nonmonotonic.yaml) --
NONMONO_GOAL = "(and (on target plate) (on blocker spot))"


def nonmonotonic(*facts: tuple[str, str, str]) -> KnowledgeBase:
    """The non-monotonic scene with the given obstacle facts written."""
    kb = world("nonmonotonic.yaml")
    for x, o, t in facts:
        kb.world.add_failure(FailureRecord("obstructs", (x, o, t), FailureReason("collision", "in the way", (), x),
                                           depends_on=(x, o, t), step=1, template="_object.pick"))
    return kb


@pytest.mark.parametrize("planner", ["pyperplan", "fd"])
def test_the_obstacle_is_put_back_on_its_goal_after_the_target_is_down(planner: str) -> None:
    kb = nonmonotonic(("blocker", "target", "table"))
    out = plan_goal(kb, NONMONO_GOAL, planner=planner)
    assert out.solved, out.message
    steps = [str(s) for s in out.steps]
    away = next(i for i, s in enumerate(steps) if s.startswith("_object.place blocker"))
    assert steps[away].split()[2] not in ("spot", "table")  # away: neither its spot nor the target's table
    down = next(i for i, s in enumerate(steps) if s.startswith("_object.place target"))
    back = max(i for i, s in enumerate(steps) if s.startswith("_object.place blocker spot"))
    assert away < steps.index(next(s for s in steps if s.startswith("_object.pick target"))) < down < back
    assert all(s.template in ("_object.pick", "_object.place") for s in out.steps)  # variants handed on as templates


def test_the_put_back_is_forbidden_while_the_target_is_on_the_table_or_in_the_hand() -> None:
    kb = nonmonotonic(("blocker", "target", "table"))
    task = plan_goal(kb, NONMONO_GOAL).task
    init = task.problem.init
    assert {str(a) for a in init} >= {"(obstructs-pending target table)", "(obstructs-by blocker table)",
                                      "(obstructs-by blocker spot)", "(obstructs-returns blocker spot)"}
    away = [("_object.pick", ("blocker", "right_arm", "spot")),
            ("_object.place-clearing-obstructs", ("blocker", "plate", "right_arm", "target", "table"))]
    back = [("_object.pick", ("blocker", "right_arm", "plate")), ("_object.place", ("blocker", "spot", "right_arm"))]
    take = [("_object.pick", ("target", "left_arm", "table"))]
    down = [("_object.place-freeing-obstructs", ("target", "plate", "left_arm", "blocker", "spot", "table"))]
    # the old restriction still holds: not back on its spot while the target stands there, nor while it is held
    for plan, bad in ((away + back, 4), (away + take + back, 5)):
        verdict = check_plan(task.domain, task.problem, plan)
        assert not verdict.ok and verdict.failed_step == bad and verdict.kind == "precondition"
        assert verdict.negated and str(verdict.atom) == "(obstructs-by blocker spot)"
    # nor on the table the target stands on; elsewhere (the plate) is the clearing variant
    verdict = check_plan(task.domain, task.problem, [away[0], ("_object.place", ("blocker", "table", "right_arm"))])
    assert not verdict.ok and str(verdict.atom) == "(obstructs-by blocker table)"
    # once the target is down, the blocker goes back to its goal
    verdict = check_plan(task.domain, task.problem, away + take + down + back)
    assert verdict.ok, verdict.reason
    # the portable export (no negative preconditions, strict names) is still accepted by the pddl package
    port = portable_task(task.domain, task.problem)
    DomainParser()(format_portable_domain(port))
    ProblemParser()(format_portable_problem(port))


def test_an_obstacle_of_two_facts_stays_away_for_the_whole_plan() -> None:
    # it was in the way of two objects: "back once the last of them is down" needs a count, so it never returns
    kb = nonmonotonic(("blocker", "target", "table"), ("blocker", "walls", "table"))
    task = plan_goal(kb, "(on target plate)").task
    assert not any(a.pred == "obstructs-returns" for a in task.problem.init)
    out = plan_goal(kb, NONMONO_GOAL)
    assert not out.solved and "_object.place-freeing-obstructs" in out.message


def test_an_object_the_plan_moved_before_the_failed_step_is_never_blamed() -> None:
    kb = world("nonmonotonic.yaml")
    hits = (("pick_1", "blocker"), ("pick_2", "blocker"))
    args = ("target", "right_arm", "table")
    found = blame(kb, obj="target", support="table", args=args, alternatives=hits, in_the_way=())
    assert found is not None and found.name == "blocker" and found.hits == 2
    # held in the other hand (or put elsewhere) in the simulation, it is not where the world has it
    assert blame(kb, obj="target", support="table", args=args, alternatives=hits, in_the_way=(),
                 moved=("blocker",)) is None


def _most_held(steps: list[tuple[str, tuple[str, ...]]]) -> int:
    held: set[str] = set()
    most = 0
    for name, args in steps:
        if name.startswith("_object.pick"):
            held.add(args[0])
        elif name.startswith("_object.place"):
            held.discard(args[0])
        most = max(most, len(held))
    return most


def test_hands_hold_only_as_long_as_the_plan_needs() -> None:
    # pyperplan takes the parked blocker back long before it is needed, so two objects are held at once;
    # the plan handed on takes each just before it is put down, all by the arm nearest them
    from reasoner.pddl import get_planner

    kb = nonmonotonic(("blocker", "target", "table"))
    out = plan_goal(kb, NONMONO_GOAL)
    raw = get_planner("pyperplan").solve(out.task.domain, out.task.problem)
    assert raw.solved and _most_held([(a, tuple(args)) for a, args in raw.steps]) == 2
    steps = [(s.template, s.args) for s in out.steps]
    assert _most_held(steps) == 1
    assert {s.args[1] if s.template == "_object.pick" else s.args[2] for s in out.steps} == {"right_arm"}
