"""The test world for :mod:`reasoner.pddl`: fixture loading and the pick-and-place
scene of the paper's Fig. 4, built from the model. (A uniquely named module, so
tests can import it; ``conftest.py`` turns it into pytest fixtures.)
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from reasoner.pddl import Action, And, Atom, Domain, Not, Predicate, Problem, Type

FIXTURES = Path(__file__).parent / "fixtures"


def load(name: str) -> Any:
    """A YAML fixture file."""
    return yaml.safe_load((FIXTURES / name).read_text())


def paper_types() -> tuple[Type, ...]:
    return tuple(Type(n, p) for n, p in load("paper_headers.yaml")["types"].items())


def paper_predicates() -> tuple[Predicate, ...]:
    preds = load("paper_headers.yaml")["predicates"]
    return tuple(Predicate(n, tuple((v, t) for v, t in params)) for n, params in preds.items())


def A(pred: str, *args: str) -> Atom:
    """Shorthand for an atom."""
    return Atom(pred, args)


PICK = Action(
    "_object.pick",
    (("?o", "_object"), ("?m", "_manipulator"), ("?t", "_tray")),
    And(A("free", "?m"), A("on", "?o", "?t"), Not(A("unreachable", "?o", "?m"))),
    And(A("bound", "?o", "?m"), Not(A("free", "?m")), Not(A("on", "?o", "?t"))),
)
PLACE = Action(
    "_object.place",
    (("?o", "_object"), ("?t", "_tray"), ("?m", "_manipulator")),
    And(A("bound", "?o", "?m")),
    And(A("on", "?o", "?t"), A("free", "?m"), Not(A("bound", "?o", "?m"))),
)


def pick_place_domain() -> Domain:
    """Pick and place as in the paper, with pick refused for ``(unreachable ?o ?m)``."""
    return Domain(
        "pick_place",
        (Type("_object"), Type("_tray", "_object"), Type("_manipulator")),
        (
            Predicate("free", (("?m", "_manipulator"),)),
            Predicate("on", (("?o", "_object"), ("?t", "_tray"))),
            Predicate("bound", (("?o", "_object"), ("?m", "_manipulator"))),
            Predicate("unreachable", (("?o", "_object"), ("?m", "_manipulator"))),
        ),
        (PICK, PLACE),
    )


OBJECTS = (
    ("small_bottle", "_object"),
    ("big_bottle", "_object"),
    ("tray", "_tray"),
    ("table", "_tray"),
    ("right_arm", "_manipulator"),
    ("left_arm", "_manipulator"),
)
INIT = frozenset(
    {A("on", "small_bottle", "table"), A("on", "big_bottle", "tray"), A("free", "right_arm"), A("free", "left_arm")}
)


def pick_place_problem(*extra_init: Atom, goal: And | None = None) -> Problem:
    """Fig. 4: the small bottle on the table, the big one on the tray; goal (on small_bottle tray)."""
    return Problem(
        "fig4",
        "pick_place",
        OBJECTS,
        INIT | frozenset(extra_init),
        goal if goal is not None else And(A("on", "small_bottle", "tray")),
    )


PAPER_DOMAIN_ACTIONS = tuple(h["name"] for h in load("paper_headers.yaml")["headers"])


def paper_domain() -> Domain:
    """Every header printed in the paper, parsed, in one domain."""
    from reasoner.pddl import parse_action_header

    types, preds = paper_types(), paper_predicates()
    actions = tuple(
        parse_action_header(h["name"], h["header"], types=types, predicates=preds)
        for h in load("paper_headers.yaml")["headers"]
    )
    return Domain("paper", types, preds, actions)
