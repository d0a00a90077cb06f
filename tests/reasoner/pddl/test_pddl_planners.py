"""Both planners on the paper's scenarios, plan validation and the registry."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml
from pddl_world import FIXTURES, A, paper_domain, pick_place_domain, pick_place_problem

from kb.errors import DomainError, PlanningError
from reasoner.pddl import (
    PLANNERS,
    Action,
    And,
    Domain,
    FastDownwardPlanner,
    Not,
    Planner,
    PlanStatus,
    Predicate,
    Problem,
    Type,
    get_planner,
    parse_goal,
    validate_plan,
)

NAMES = sorted(PLANNERS)


def test_registry() -> None:
    assert NAMES == ["fd", "pyperplan"]
    for name in NAMES:
        planner = get_planner(name)
        assert isinstance(planner, Planner) and planner.name == name


def test_unknown_planner_lists_valid_ones() -> None:
    with pytest.raises(PlanningError, match="unknown planner 'ff'; valid planners: fd, pyperplan"):
        get_planner("ff")


@pytest.mark.parametrize("name", NAMES)
def test_fig4_two_steps(name: str) -> None:
    domain, problem = pick_place_domain(), pick_place_problem()
    result = get_planner(name).solve(domain, problem)
    assert result.status is PlanStatus.SOLVED and result.solved
    assert len(result.steps) == 2
    (pick, pick_args), (place, place_args) = result.steps
    arm = pick_args[1]
    assert arm in {"right_arm", "left_arm"}
    assert (pick, pick_args) == ("_object.pick", ("small_bottle", arm, "table"))
    assert (place, place_args) == ("_object.place", ("small_bottle", "tray", arm))
    assert validate_plan(domain, problem, result.steps) == (True, "plan of 2 step(s) reaches the goal")
    assert result.time_s > 0 and result.planner == name


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize(("blocked", "arm"), [("right_arm", "left_arm"), ("left_arm", "right_arm")])
def test_negative_precondition(name: str, blocked: str, arm: str) -> None:
    problem = pick_place_problem(A("unreachable", "small_bottle", blocked))
    result = get_planner(name).solve(pick_place_domain(), problem)
    assert result.steps == (
        ("_object.pick", ("small_bottle", arm, "table")),
        ("_object.place", ("small_bottle", "tray", arm)),
    )


@pytest.mark.parametrize("name", NAMES)
def test_unsolvable(name: str) -> None:
    problem = pick_place_problem(
        A("unreachable", "small_bottle", "right_arm"), A("unreachable", "small_bottle", "left_arm")
    )
    result = get_planner(name).solve(pick_place_domain(), problem)
    assert result.status is PlanStatus.UNSOLVABLE and not result.steps and result.reason


@pytest.mark.parametrize("name", NAMES)
def test_negative_goal(name: str) -> None:
    domain = pick_place_domain()
    problem = pick_place_problem(goal=And(A("on", "small_bottle", "tray"), Not(A("free", "left_arm"))))
    result = get_planner(name).solve(domain, problem)
    assert result.solved
    assert validate_plan(domain, problem, result.steps)[0]


def test_pyperplan_repairs_add_and_delete_of_the_same_fact() -> None:
    # (move ?a ?b) with ?a = ?b keeps (at s) true; compiled naively, (not-at s)
    # would become true as well and make (mark s) applicable.
    spot = (("?a", "_spot"), ("?b", "_spot"))
    domain = Domain(
        "moves",
        (Type("_spot"),),
        (Predicate("at", (("?s", "_spot"),)), Predicate("marked", (("?s", "_spot"),))),
        (
            Action("_spot.move", spot, And(A("at", "?a")), And(A("at", "?b"), Not(A("at", "?a")))),
            Action("_spot.mark", (("?s", "_spot"),), And(Not(A("at", "?s"))), And(A("marked", "?s"))),
        ),
    )
    problem = Problem("one_spot", "moves", (("s", "_spot"),), frozenset({A("at", "s")}), And(A("marked", "s")))
    for name in NAMES:
        assert get_planner(name).solve(domain, problem).status is PlanStatus.UNSOLVABLE, name


SCENARIOS = sorted((FIXTURES / "scenarios").glob("*.yaml"))


def _scenario(path: Path) -> tuple[Problem, dict[str, Any]]:
    data = yaml.safe_load(path.read_text())
    domain = paper_domain()
    objects = tuple(data["objects"].items())
    init = parse_goal(data["init"], objects=objects, predicates=domain.predicates, types=domain.types)
    goal = parse_goal(data["goal"], objects=objects, predicates=domain.predicates, types=domain.types)
    return Problem(path.stem, domain.name, objects, frozenset(init.positive), goal), data["expect"]


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_paper_scenarios(name: str, path: Path) -> None:
    problem, expect = _scenario(path)
    domain = paper_domain()
    result = get_planner(name).solve(domain, problem)
    assert result.status.value == expect["status"], result.reason
    if result.solved:
        assert validate_plan(domain, problem, result.steps)[0]
        if "actions" in expect:
            assert [s[0] for s in result.steps] == expect["actions"]
        if "length" in expect:
            assert len(result.steps) == expect["length"]


@pytest.mark.parametrize(
    ("steps", "reason"),
    [
        ([("_object.place", ("small_bottle", "tray", "left_arm"))],
         "step 1 (_object.place small_bottle tray left_arm): precondition (bound small_bottle left_arm) is false"),
        ([("_object.grab", ("small_bottle",))], "step 1 (_object.grab small_bottle): unknown action '_object.grab'"),
        ([("_object.pick", ("small_bottle", "left_arm"))], "takes 3 argument(s), got 2"),
        ([("_object.pick", ("small_bottle", "table", "table"))], "'table' is a '_tray', but ?m of _object.pick must be a '_manipulator'"),
        ([("_object.pick", ("small_bottle", "left_arm", "shelf"))], "undeclared object 'shelf'"),
        ([("_object.pick", ("small_bottle", "left_arm", "table"))], "after 1 step(s) the goal atom (on small_bottle tray) is false"),
        ([("_object.pick", ("small_bottle", "right_arm", "table"))], "precondition (unreachable small_bottle right_arm) is true"),
    ],
)
def test_validate_plan_reasons(steps: list[Any], reason: str) -> None:
    problem = pick_place_problem(A("unreachable", "small_bottle", "right_arm"))
    ok, why = validate_plan(pick_place_domain(), problem, steps)
    assert not ok and reason in why


def test_problem_that_does_not_fit_raises() -> None:
    bad = Problem("bad", "pick_place", (("x", "_object"),), frozenset({A("on", "x", "nowhere")}), And())
    for name in NAMES:
        with pytest.raises(DomainError, match="undeclared object 'nowhere'"):
            get_planner(name).solve(pick_place_domain(), bad)


def test_fd_failure_is_a_result() -> None:
    result = FastDownwardPlanner(alias="no-such-alias").solve(pick_place_domain(), pick_place_problem())
    assert result.status is PlanStatus.ERROR
    assert "exit code" in result.reason and "no-such-alias" in result.reason
