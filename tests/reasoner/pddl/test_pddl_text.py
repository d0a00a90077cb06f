"""The formatter: deterministic text that parses back to the same model."""

from __future__ import annotations

import random

import pytest
from pddl_world import PAPER_DOMAIN_ACTIONS, A, paper_domain, pick_place_domain, pick_place_problem

from reasoner.pddl import And, Domain, Not, Problem, Type, format_domain, format_problem, parse_domain, parse_problem

EXPECTED_PICK_PLACE = """\
(define (domain pick_place)
  (:requirements :strips :typing :negative-preconditions)
  (:types
    _manipulator - object
    _object - object
    _tray - _object
  )
  (:predicates
    (bound ?o - _object ?m - _manipulator)
    (free ?m - _manipulator)
    (on ?o - _object ?t - _tray)
    (unreachable ?o - _object ?m - _manipulator)
  )
  (:action _object.pick
    :parameters (?o - _object ?m - _manipulator ?t - _tray)
    :precondition (and (free ?m) (on ?o ?t) (not (unreachable ?o ?m)))
    :effect (and (bound ?o ?m) (not (free ?m)) (not (on ?o ?t)))
  )
  (:action _object.place
    :parameters (?o - _object ?t - _tray ?m - _manipulator)
    :precondition (and (bound ?o ?m))
    :effect (and (on ?o ?t) (free ?m) (not (bound ?o ?m)))
  )
)
"""


def test_domain_text_is_as_expected() -> None:
    assert format_domain(pick_place_domain()) == EXPECTED_PICK_PLACE


def test_problem_text_is_deterministic() -> None:
    p = pick_place_problem()
    shuffled = list(p.objects)
    random.Random(3).shuffle(shuffled)
    q = Problem(p.name, p.domain_name, tuple(shuffled), frozenset(sorted(p.init, key=str, reverse=True)), p.goal)
    assert format_problem(q) == format_problem(p)
    text = format_problem(p)
    assert "(:objects\n    big_bottle - _object\n    left_arm - _manipulator\n" in text
    assert "(:goal (and (on small_bottle tray)))" in text


DOMAINS = {
    "pick_place": pick_place_domain(),
    "paper": paper_domain(),
    "empty": Domain("empty_domain"),
    "dotted": Domain(
        "a.b_c",
        (Type("_a.b"), Type("_a.b.c", "_a.b"), Type("x-y", "_a.b.c")),
        (),
        (),
    ),
}


@pytest.mark.parametrize("name", DOMAINS)
def test_domain_round_trip(name: str) -> None:
    d = DOMAINS[name]
    text = format_domain(d)
    assert parse_domain(text) == d
    assert format_domain(parse_domain(text)) == text


PROBLEMS = {
    "fig4": pick_place_problem(),
    "negative-goal": pick_place_problem(goal=And(A("on", "small_bottle", "tray"), Not(A("free", "right_arm")))),
    "empty": Problem("nothing", "empty_domain"),
    "dotted": Problem(
        "_p.q", "a.b_c", (("_o.1", "_a.b"), ("o_2", "x-y")), frozenset({A("_r.s", "_o.1", "o_2")}),
        And(Not(A("_r.s", "o_2", "_o.1"))),
    ),
}


@pytest.mark.parametrize("name", PROBLEMS)
def test_problem_round_trip(name: str) -> None:
    p = PROBLEMS[name]
    text = format_problem(p)
    assert parse_problem(text) == p
    assert format_problem(parse_problem(text)) == text


def test_paper_domain_holds_every_paper_action() -> None:
    assert {a.name for a in paper_domain().actions} == set(PAPER_DOMAIN_ACTIONS)
