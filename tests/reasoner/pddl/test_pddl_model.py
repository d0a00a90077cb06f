"""Construction-time validation and canonical form of the model."""

from __future__ import annotations

import pytest
from pddl_world import PICK, PLACE, A, paper_predicates, paper_types, pick_place_domain, pick_place_problem

from kb.errors import DomainError
from reasoner.pddl import Action, And, Domain, Not, Predicate, Problem, Type, check_action, check_problem


def test_names_of_the_paper_are_allowed() -> None:
    assert PICK.name == "_object.pick"
    assert Type("_squeeze_bottle", "_container").parent == "_container"
    assert Type("_object", "object").parent is None


@pytest.mark.parametrize(
    ("build", "match"),
    [
        (lambda: Type("Bottle"), "uppercase"),
        (lambda: Type("object"), "keyword"),
        (lambda: Type("_a", "_a"), "its own parent"),
        (lambda: Predicate("on", (("o", "_object"),)), "must start with '\\?'"),
        (lambda: Predicate("on", (("?o", "_object"), ("?o", "_tray"))), "appears twice"),
        (lambda: A("on", "?O"), "uppercase"),
        (lambda: Not(And(A("p"))), "only atoms can be negated"),  # type: ignore[arg-type]
        (lambda: And(And(A("p"))), "only atoms and negated atoms"),  # type: ignore[arg-type]
        (lambda: Action("_a.b", (), And(), And(A("p", "?x"), Not(A("p", "?x")))), "both adds and deletes"),
        (lambda: Action("a--b"), "reserved"),
        (lambda: Problem("p", "d", (("a", "t"),), frozenset({A("on", "?x")})), "only ground atoms"),
        (lambda: Problem("p", "d", (("a", "t"), ("a", "u"))), "declared as 't' and 'u'"),
    ],
)
def test_rejected_at_construction(build, match: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(DomainError, match=match):
        build()


def test_conditions_are_conjunctions() -> None:
    single = Action("a", (("?x", "object"),), A("p", "?x"), Not(A("p", "?x")))  # type: ignore[arg-type]
    assert single.precondition == And(A("p", "?x"))
    assert single.effect == And(Not(A("p", "?x")))
    assert And(A("p"), A("q"), A("p")).parts == (A("p"), A("q"))
    assert PICK.add_effects == (A("bound", "?o", "?m"),)
    assert PICK.del_effects == (A("free", "?m"), A("on", "?o", "?t"))


def test_domain_is_canonical_and_order_independent() -> None:
    d = pick_place_domain()
    shuffled = Domain(d.name, tuple(reversed(d.types)), tuple(reversed(d.predicates)), (PLACE, PICK))
    assert shuffled == d
    assert [t.name for t in d.types] == ["_manipulator", "_object", "_tray"]
    assert [a.name for a in d.actions] == ["_object.pick", "_object.place"]
    assert d.requirements == frozenset({":strips", ":typing", ":negative-preconditions"})


def test_type_order_is_parents_first() -> None:
    d = Domain("d", (Type("_squeeze_bottle", "_container"), Type("_container", "_object"), Type("_object")))
    assert [t.name for t in d.types] == ["_object", "_container", "_squeeze_bottle"]
    assert d.hierarchy.fits("_squeeze_bottle", "_object")
    assert not d.hierarchy.fits("_object", "_container")


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"types": (Type("_a", "_b"),)}, "undeclared type '_b'"),
        ({"types": (Type("_a", "_b"), Type("_b", "_a"))}, "cycle"),
        ({"types": (Type("_a"), Type("_a", "_b"), Type("_b"))}, "declared twice"),
        ({"actions": (PICK,)}, "undeclared predicate 'free'"),
        ({"requirements": frozenset({":strips", ":adl"})}, "unsupported requirements"),
    ],
)
def test_domain_rejects(kwargs: dict, match: str) -> None:  # type: ignore[type-arg]
    with pytest.raises(DomainError, match=match):
        Domain("d", **kwargs)


def test_domain_requirements_must_cover_negation() -> None:
    d = pick_place_domain()
    with pytest.raises(DomainError, match="lack \\[':negative-preconditions'\\]"):
        Domain(d.name, d.types, d.predicates, d.actions, frozenset({":strips", ":typing"}))


def test_check_action_lists_everything() -> None:
    action = Action(
        "_object.poke",
        (("?o", "_thing"), ("?m", "_manipulator")),
        And(A("free", "?m", "?m"), A("on", "?m", "?t"), A("nope")),
        And(A("bound", "?o", "?m")),
    )
    problems = check_action(action, paper_types(), paper_predicates())
    assert problems == [
        "action _object.poke: parameter ?o has unknown type '_thing'",
        "action _object.poke: precondition (free ?m ?m): predicate 'free' takes 1 argument(s), got 2",
        "action _object.poke: precondition (on ?m ?t): ?m has type '_manipulator', but 'on' expects '_object' there",
        "action _object.poke: precondition (on ?m ?t): variable ?t is not a parameter of the action",
        "action _object.poke: precondition (nope): undeclared predicate 'nope'",
    ]


def test_check_problem() -> None:
    d = pick_place_domain()
    bad = Problem(
        "p", "other", (("a", "_thing"), ("b", "_object")),
        frozenset({A("on", "b", "b"), A("free", "zz")}), And(A("held", "b")),
    )
    assert check_problem(d, bad) == [
        "problem 'p' is for domain 'other', not 'pick_place'",
        "object 'a' has unknown type '_thing'",
        "init (free zz): undeclared object 'zz'",
        "init (on b b): 'b' is a '_object', but 'on' expects '_tray' there",
        "goal (held b): undeclared predicate 'held'",
    ]
    assert check_problem(d, pick_place_problem()) == []
