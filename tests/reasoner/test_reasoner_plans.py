"""The planning cases of ``tests/fixtures/reasoner/plans.yaml``, each with every planner.

Covers the paper's plans, polymorphism (both ``serve`` actions), the
manipulator count, overrides with ``-applies`` guards and failure guards.
The tests only read the case's world (build tasks, plan): each is built once for the module.
"""

from __future__ import annotations

import re
from typing import Callable

import pytest
from reasoner_cases import PLANNER_NAMES, PlanCase, case_world, plan_cases

from kb import KnowledgeBase, PlanningError
from reasoner.domain import build_task
from reasoner.pddl import Domain, DomainTextError, validate_plan
from reasoner.pddl.text import format_formula
from reasoner.solve import plan_goal

CASES = plan_cases()
Worlds = Callable[[PlanCase], tuple[KnowledgeBase, str]]


@pytest.fixture(scope="module")
def worlds() -> Worlds:
    """``worlds(case)``: the case's world (with its failure facts) and goal, built once for the module."""
    cache: dict[str, tuple[KnowledgeBase, str]] = {}

    def get(case: PlanCase) -> tuple[KnowledgeBase, str]:
        if case.id not in cache:
            cache[case.id] = case_world(case)
        return cache[case.id]

    return get


def _check_domain(case: PlanCase, domain: Domain) -> None:
    names = {a.name for a in domain.actions}
    for name in case.domain_has:
        assert name in names, f"{name} missing from {sorted(names)}"
    for name in case.domain_lacks:
        assert name not in names, f"{name} should not be in {sorted(names)}"
    for action, literals in case.preconditions.items():
        pre = {str(p) for p in domain.action_map[action].precondition.parts}
        for lit in literals:
            assert lit in pre, f"{action}: {lit} not in {format_formula(domain.action_map[action].precondition)}"


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
@pytest.mark.parametrize("prune", [True, False], ids=["pruned", "full"])
def test_domain(case: PlanCase, prune: bool, worlds: Worlds) -> None:
    kb, goal = worlds(case)
    _check_domain(case, build_task(kb, goal, prune=prune).domain)


@pytest.mark.parametrize("planner", PLANNER_NAMES)
@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_plan(case: PlanCase, planner: str, worlds: Worlds) -> None:
    kb, goal = worlds(case)
    outcome = plan_goal(kb, goal, planner=planner)
    if case.no_plan is not None:
        assert not outcome.solved and outcome.steps == ()
        pos = 0
        for pattern in case.no_plan:
            m = re.compile(pattern, re.MULTILINE).search(outcome.message, pos)
            assert m, f"{pattern!r} not found (in order) in:\n{outcome.message}"
            pos = m.end()
        return
    assert outcome.solved, outcome.message
    steps = [str(s) for s in outcome.steps]
    if case.plan is not None:
        assert steps == list(case.plan)
    for prefix in case.uses:
        assert any(s == prefix or s.startswith(prefix + " ") for s in steps), (prefix, steps)
    for prefix in case.avoids:
        assert not any(s == prefix or s.startswith(prefix + " ") for s in steps), (prefix, steps)
    plan = [(s.template, s.args) for s in outcome.steps]
    assert validate_plan(outcome.task.domain, outcome.task.problem, plan)[0]
    full = build_task(kb, goal, prune=False)  # a plan of the pruned task works in the whole world
    assert validate_plan(full.domain, full.problem, plan) == (True, f"plan of {len(plan)} step(s) reaches the goal")


@pytest.mark.parametrize(("goal", "line", "column", "message"), [
    ("(on small_botle tray)", 1, 1, r"undeclared object 'small_botle' \(did you mean 'small_bottle'\?\)"),
    ("(and (on small_bottle tray)\n     (onn big_bottle tray))", 2, 6,
     r"undeclared predicate 'onn' \(did you mean 'on'\?\)"),
    ("(on small_bottle tray", 1, 1, r"'\(' is never closed"),
])
def test_bad_goal_is_located(goal: str, line: int, column: int, message: str, worlds: Worlds) -> None:
    case = next(c for c in CASES if c.id == "paper-pick-and-place")
    kb, _ = worlds(case)
    with pytest.raises(DomainTextError, match=f"line {line}, column {column}: .*{message}") as info:
        build_task(kb, goal)
    assert (info.value.text_line, info.value.text_column) == (line, column)


def test_unknown_planner(worlds: Worlds) -> None:
    kb, goal = worlds(CASES[0])
    with pytest.raises(PlanningError, match="unknown planner 'ff'; valid planners: fd, pyperplan"):
        plan_goal(kb, goal, planner="ff")
