"""Goal-relevance pruning: a cluttered world keeps only what the goal needs, and still plans;
what pruning loses is found by :func:`plan_goal`'s fallback to the full task."""

from __future__ import annotations

from typing import Any

import pytest
from reasoner_cases import PLANNER_NAMES

import reasoner.solve
from kb import FailureReason, FailureRecord, KnowledgeBase, load_kb
from reasoner.domain import build_task
from reasoner.pddl import PlanStatus, get_planner, validate_plan
from reasoner.solve import plan_goal

ARMS = {"left_arm", "right_arm"}
N_TRAYS = 12
KINDS = ("small_bottle", "big_bottle", "bowl", "ketchup_bottle", "ketchup_dispenser")


def clutter(*, robot: str = "justin", per_kind: int = 12) -> KnowledgeBase:
    """A table with trays; bottles, bowls, ketchup bottles and dispensers spread over trays and table.

    ``<kind>_<i>`` stands on ``tray_<i % N_TRAYS>`` when i is odd, on the table when even; every
    ketchup bottle and dispenser is filled with ketchup; a shear, a ribbon and two posts are there too.
    """
    kb = load_kb(use_env=False)
    w = kb.world
    w.set_robot(robot)
    w.add_instance("table", "table")
    w.add_instance("ketchup", "ketchup")
    for j in range(N_TRAYS):
        w.add_instance(f"tray_{j}", "tray")
        w.assert_fact("on", f"tray_{j}", "table")
    for kind in KINDS:
        for i in range(per_kind):
            name = f"{kind}_{i}"
            w.add_instance(name, kind)
            w.assert_fact("on", name, f"tray_{i % N_TRAYS}" if i % 2 else "table")
            if kind in ("ketchup_bottle", "ketchup_dispenser"):
                w.assert_fact("filled", name, "ketchup")
    for name, cls in (("hedge_shear", "hedge_shear"), ("ribbon", "ribbon"), ("post_a", "post"), ("post_b", "post")):
        w.add_instance(name, cls)
    w.assert_fact("on", "hedge_shear", "table")
    return kb


def kept(kb: KnowledgeBase, goal: str) -> set[str]:
    return {o for o, _ in build_task(kb, goal).problem.objects}


def test_one_object_goal_keeps_the_object_its_support_and_the_target() -> None:
    kb = clutter()
    assert len(kb.world.instances()) == 2 + 2 + N_TRAYS + 5 * 12 + 4
    assert kept(kb, "(on small_bottle_3 tray_7)") == {"small_bottle_3", "tray_3", "tray_7"} | ARMS
    assert kept(kb, "(on small_bottle_4 tray_7)") == {"small_bottle_4", "table", "tray_7"} | ARMS


def test_five_object_goal() -> None:
    kb = clutter()
    goal = "(and " + " ".join(f"(on small_bottle_{i} tray_{i + 5})" for i in range(5)) + ")"
    assert kept(kb, goal) == ({f"small_bottle_{i}" for i in range(5)} | {"table", "tray_1", "tray_3"}
                              | {f"tray_{i + 5}" for i in range(5)} | ARMS)
    task = build_task(kb, goal)
    assert task.stats["objects_total"] == 80 and task.stats["objects_kept"] == 15
    assert {a.name for a in task.domain.actions} == {"_object.pick", "_object.place"}
    assert all(set(a.args) <= {o for o, _ in task.problem.objects} for a in task.problem.init)


def test_serve_goal_keeps_every_filled_server_and_the_bowl() -> None:
    kb = clutter()
    got = kept(kb, "(filled bowl_0 ketchup)")
    servers = {f"{k}_{i}" for k in ("ketchup_bottle", "ketchup_dispenser") for i in range(12)}
    assert servers | {"bowl_0", "ketchup", "table"} | ARMS <= got
    assert not any(o.startswith(("small_bottle", "big_bottle", "hedge", "post", "ribbon")) for o in got)
    assert not any(o.startswith("bowl_") and o != "bowl_0" for o in got)


@pytest.mark.parametrize("planner", PLANNER_NAMES)
@pytest.mark.parametrize("goal", ["(on small_bottle_3 tray_7)",
                                  "(and (on small_bottle_0 tray_5) (on bowl_1 tray_6) (on big_bottle_2 tray_3)"
                                  " (on ketchup_bottle_3 table) (on small_bottle_5 tray_0))",
                                  "(filled bowl_0 ketchup)", "(cut ribbon)"])
def test_pruned_task_plans_and_the_plan_works_in_the_whole_world(goal: str, planner: str) -> None:
    kb = clutter()
    outcome = plan_goal(kb, goal, planner=planner)
    assert outcome.solved and outcome.pruned and "fallback" not in outcome.times, outcome.message
    assert outcome.task.stats["objects_kept"] < outcome.task.stats["objects_total"] / 2
    full = build_task(kb, goal, prune=False)
    assert validate_plan(full.domain, full.problem, [(s.template, s.args) for s in outcome.steps])[0]


def test_a_full_hand_is_relevant() -> None:
    """Both hands hold something: what they hold is kept, so the pruned task can free a hand."""
    kb = clutter()
    for obj, arm in (("bowl_3", "left_arm"), ("big_bottle_5", "right_arm")):
        kb.world.retract_fact("on", obj, f"tray_{int(obj[-1]) % N_TRAYS}")
        kb.world.retract_fact("free", arm)
        kb.world.assert_fact("bound", obj, arm)
    goal = "(on small_bottle_3 tray_7)"
    assert {"bowl_3", "big_bottle_5"} <= kept(kb, goal)
    outcome = plan_goal(kb, goal, planner="pyperplan")
    assert outcome.solved and outcome.pruned and "fallback" not in outcome.times
    put_down, pick, place = outcome.steps
    assert put_down.template == "_object.place" and put_down.args[0] in {"bowl_3", "big_bottle_5"}
    assert (pick.template, pick.args[0], pick.args[1]) == ("_object.pick", "small_bottle_3", put_down.args[2])
    assert str(place) == f"_object.place small_bottle_3 tray_7 {put_down.args[2]}"


def two_shears() -> tuple[KnowledgeBase, str]:
    """A world where pruning loses the plan.

    The goal names ``shear_a`` (it must stay on the table) and asks for the
    ribbon to be cut. Neither arm can reach ``shear_a``; ``shear_b`` would cut.
    For ``cut``'s shear nothing in init narrows the choice, so the analysis
    takes the shears already relevant (rule 2 of :mod:`reasoner.relevance`):
    ``shear_a`` only. The pruned task has no plan; the full one has.
    """
    kb = load_kb(use_env=False)
    w = kb.world
    w.set_robot("justin")
    for name, cls in (("table", "table"), ("ribbon", "ribbon"), ("shear_a", "hedge_shear"),
                      ("shear_b", "hedge_shear")):
        w.add_instance(name, cls)
    w.assert_fact("on", "shear_a", "table")
    w.assert_fact("on", "shear_b", "table")
    for arm in sorted(ARMS):
        w.add_failure(FailureRecord("unreachable", ("shear_a", arm), FailureReason("no_ik", "no IK for any grasp")))
    return kb, "(and (cut ribbon) (on shear_a table))"


@pytest.mark.parametrize("planner", PLANNER_NAMES)
def test_fallback_finds_what_pruning_lost(planner: str) -> None:
    kb, goal = two_shears()
    pruned = build_task(kb, goal)
    assert {o for o, _ in pruned.problem.objects} == {"ribbon", "shear_a", "table"} | ARMS
    assert get_planner(planner).solve(pruned.domain, pruned.problem).status is PlanStatus.UNSOLVABLE
    outcome = plan_goal(kb, goal, planner=planner)
    assert outcome.solved and not outcome.pruned and "fallback" in outcome.times
    assert [s.template for s in outcome.steps] == ["_object.pick", "_shear.cut"]
    assert outcome.steps[0].args[0] == "shear_b" and outcome.steps[1].args[:2] == ("shear_b", "ribbon")
    assert not outcome.task.pruned and outcome.task.stats["objects_kept"] == 6


@pytest.mark.parametrize("planner", PLANNER_NAMES)
def test_fallback_confirms_no_plan(planner: str) -> None:
    """Without shear_b there is no plan at all: pruned and full both say so."""
    kb, goal = two_shears()
    kb.world.remove_instance("shear_b")
    outcome = plan_goal(kb, goal, planner=planner)
    assert not outcome.solved and "fallback" in outcome.times
    assert outcome.message.splitlines()[0] == ("no plan: no sequence of actions reaches the goal "
                                               "(and (cut ribbon) (on shear_a table)) from the current world")
    assert "known failures: (unreachable shear_a left_arm), (unreachable shear_a right_arm)" in outcome.message


class _NoPlanner:
    name = "none"

    def solve(self, *args: Any) -> Any:
        raise AssertionError("no planner should run for a goal no action can reach")


def test_hopeless_goal_asks_no_planner(monkeypatch: pytest.MonkeyPatch) -> None:
    kb = clutter(robot="single_arm")
    for i in range(12):
        kb.world.retract_fact("filled", f"ketchup_bottle_{i}", "ketchup")
    monkeypatch.setattr(reasoner.solve, "get_planner", lambda name: _NoPlanner())
    outcome = plan_goal(kb, "(and (filled bowl_0 ketchup) (cut ribbon))")
    assert not outcome.solved
    assert [str(a) for a in outcome.task.hopeless] == ["(cut ribbon)"]
    lines = outcome.message.splitlines()
    assert lines[1] == "  no action in the domain can change (cut ribbon)"
    assert "  _shear.cut could reach it but is not available: _shear.cut needs 2 manipulators; single_arm has 1 (arm)" \
        in lines
