"""Compiling negative preconditions and goals away keeps the set of plans."""

from __future__ import annotations

import itertools
from collections.abc import Iterator

import pytest
from pddl_world import A, pick_place_domain, pick_place_problem

from reasoner.pddl import Action, And, Domain, Not, Predicate, Problem, Step, compile_negations, validate_plan
from reasoner.pddl.negation import complements_to_delete, conflicted_actions
from reasoner.pddl.validate import apply_step, bind_step, holds


def ground_steps(domain: Domain, problem: Problem) -> list[Step]:
    """Every well-typed grounding of every action."""
    steps: list[Step] = []
    for action in domain.actions:
        choices = [[o for o, t in problem.objects if domain.hierarchy.fits(t, want)] for _, want in action.params]
        steps.extend((action.name, args) for args in itertools.product(*choices))
    return steps


def plans(domain: Domain, problem: Problem, depth: int) -> set[tuple[Step, ...]]:
    """All plans of at most ``depth`` steps (each prefix executable) that reach the goal."""
    steps = ground_steps(domain, problem)
    found: set[tuple[Step, ...]] = set()

    def walk(state: frozenset, prefix: tuple[Step, ...]) -> Iterator[None]:  # type: ignore[type-arg]
        if holds(problem.goal, state) is None:
            found.add(prefix)
        if len(prefix) == depth:
            return
        for step in steps:
            action, binding = bind_step(domain, step)
            if holds(action.precondition, state, binding) is None:
                yield from walk(apply_step(domain, state, step), prefix + (step,))

    for _ in walk(problem.init, ()):
        pass
    return found


CASES = {
    "unreachable-right": pick_place_problem(A("unreachable", "small_bottle", "right_arm")),
    "unreachable-both": pick_place_problem(
        A("unreachable", "small_bottle", "right_arm"), A("unreachable", "small_bottle", "left_arm")
    ),
    "negative-goal": pick_place_problem(
        A("unreachable", "small_bottle", "left_arm"),
        goal=And(A("on", "small_bottle", "tray"), Not(A("free", "left_arm"))),
    ),
}


@pytest.mark.parametrize("name", CASES)
def test_same_plans(name: str) -> None:
    domain, problem = pick_place_domain(), CASES[name]
    compiled = compile_negations(domain, problem)
    assert not any(a.precondition.negative for a in compiled.domain.actions)
    assert not compiled.problem.goal.negative
    assert ":negative-preconditions" not in (compiled.domain.requirements or ())
    original = plans(domain, problem, depth=4)
    assert plans(compiled.domain, compiled.problem, depth=4) == original
    for plan in original:
        assert validate_plan(domain, problem, plan)[0]
    if name == "unreachable-both":
        assert original == set()
    else:
        assert original


def test_complement_facts_are_well_typed_and_absent_from_init() -> None:
    problem = CASES["unreachable-right"]
    compiled = compile_negations(pick_place_domain(), problem)
    assert dict(compiled.complements) == {"unreachable": "not-unreachable"}
    facts = {a for a in compiled.problem.init if a.pred == "not-unreachable"}
    movable = ["big_bottle", "small_bottle", "table", "tray"]  # _tray derives from _object
    expected = {A("not-unreachable", o, m) for o in movable for m in ("left_arm", "right_arm")}
    expected.discard(A("not-unreachable", "small_bottle", "right_arm"))
    assert facts == expected
    pick = compiled.domain.action_map["_object.pick"]
    assert A("not-unreachable", "?o", "?m") in pick.precondition.positive


def test_complements_follow_effects() -> None:
    domain = Domain(
        "d", (), (Predicate("p", (("?x", "object"),)),),
        (
            Action("flip", (("?x", "object"),), And(Not(A("p", "?x"))), And(A("p", "?x"))),
        ),
    )
    compiled = compile_negations(domain, Problem("q", "d", (("a", "object"),), frozenset(), And(A("p", "a"))))
    flip = compiled.domain.action_map["flip"]
    assert flip.precondition == And(A("not-p", "?x"))
    assert flip.effect == And(A("p", "?x"), Not(A("not-p", "?x")))


def test_nothing_negated_is_unchanged() -> None:
    domain = Domain("plain", (), (Predicate("p"),), ())
    plain_problem = Problem("x", "plain", (), frozenset(), And(A("p")))
    compiled = compile_negations(domain, plain_problem)
    assert compiled.domain is domain and compiled.problem is plain_problem and not compiled.complements


def test_complements_to_delete_when_add_wins() -> None:
    # (move s s) adds and deletes (at s): (at s) stays true, so (not-at s) must go.
    spot = (("?a", "object"), ("?b", "object"))
    domain = Domain(
        "moves", (), (Predicate("at", (("?s", "object"),)),),
        (Action("move", spot, And(A("at", "?a")), And(A("at", "?b"), Not(A("at", "?a")))),),
    )
    complements = {"at": "not-at"}
    assert conflicted_actions(domain, complements) == frozenset({"move"})
    assert complements_to_delete(domain, ("move", ("s", "s")), complements) == frozenset({A("not-at", "s")})
    assert complements_to_delete(domain, ("move", ("s", "t")), complements) == frozenset()
