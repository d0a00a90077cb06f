"""Parsing headers, goals, domains and problems with the ``pddl`` package."""

from __future__ import annotations

from typing import Any

import pytest
from pddl_world import A, load, paper_predicates, paper_types

from kb.errors import DomainError, TemplateError
from reasoner.pddl import (
    And,
    DomainTextError,
    HeaderError,
    Not,
    check_action,
    format_action_header,
    parse_action_header,
    parse_domain,
    parse_goal,
    parse_problem,
)

PAPER = load("paper_headers.yaml")
BAD_HEADERS = load("bad_headers.yaml")
CHECKS = load("check_action.yaml")


@pytest.mark.parametrize("case", PAPER["headers"], ids=lambda c: c["name"])
def test_paper_headers_parse(case: dict[str, Any]) -> None:
    action = parse_action_header(case["name"], case["header"], types=paper_types(), predicates=paper_predicates())
    assert action.name == case["name"]
    assert action.params == tuple(tuple(p) for p in case["params"])
    assert str(action.precondition) == case["precondition"]
    assert str(action.effect) == case["effect"]
    assert check_action(action, paper_types(), paper_predicates()) == []
    # the formatter's header text parses back to the same action
    again = parse_action_header(case["name"], format_action_header(action), types=paper_types(), predicates=paper_predicates())
    assert again == action


@pytest.mark.parametrize("case", BAD_HEADERS, ids=lambda c: c["id"])
def test_bad_headers_are_located(case: dict[str, Any]) -> None:
    with pytest.raises(HeaderError, match=case["match"]) as info:
        parse_action_header("_object.pick", case["header"], types=paper_types(), predicates=paper_predicates())
    err = info.value
    assert isinstance(err, TemplateError)
    assert (err.text_line, err.text_column) == (case["line"], case["column"])
    assert err.detail in str(err)
    assert str(err).startswith("action template _object.pick: ")


@pytest.mark.parametrize("case", CHECKS, ids=lambda c: c["id"])
def test_check_action_cases(case: dict[str, Any]) -> None:
    action = parse_action_header("_x.act", case["header"], types=paper_types(), predicates=paper_predicates(), check=False)
    problems = check_action(action, paper_types(), paper_predicates())
    assert problems == [f"action _x.act: {p}" for p in case["problems"]]


def test_header_error_gives_caller_an_offset() -> None:
    header = ":parameters (?o - _object)\n:precondition (and (nope ?o))\n:effect (and)"
    with pytest.raises(HeaderError) as info:
        parse_action_header("_object.x", header, types=paper_types(), predicates=paper_predicates())
    err = info.value
    # a caller that found the header at line 40 of ontology/objects.ttl re-raises like this:
    located = TemplateError(err.message, path="ontology/objects.ttl", line=40 + (err.text_line or 1) - 1)
    assert str(located).startswith("ontology/objects.ttl:41: action template _object.x: line 2, column 20")


OBJECTS = (("small_bottle", "_object"), ("tray", "_tray"), ("left_arm", "_manipulator"))


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("(on small_bottle tray)", And(A("on", "small_bottle", "tray"))),
        (
            "(and (on small_bottle tray)\n     (not (bound small_bottle left_arm)))",
            And(A("on", "small_bottle", "tray"), Not(A("bound", "small_bottle", "left_arm"))),
        ),
        ("(and)", And()),
    ],
)
def test_goals(text: str, expected: And) -> None:
    assert parse_goal(text, objects=OBJECTS, predicates=paper_predicates(), types=paper_types()) == expected


@pytest.mark.parametrize(
    ("text", "line", "column", "match"),
    [
        ("(on small_bottle)", 1, 1, "takes 2 argument"),
        ("(and (on small_bottle tray)\n  (on small_bottle shelf))", 2, 3, "undeclared object 'shelf'"),
        ("(on tray small_bottle)", 1, 1, "'small_bottle' is a '_object', but 'on' expects '_tray'"),
        ("(on small_bottle tray", 1, 1, "never closed"),
        ("(or (on small_bottle tray))", 1, 2, "'or' is not supported"),
        ("(on ?x tray)", 1, 1, "has a variable"),
        ("   ", None, None, "empty goal"),
    ],
)
def test_bad_goals(text: str, line: int | None, column: int | None, match: str) -> None:
    with pytest.raises(DomainTextError, match=match) as info:
        parse_goal(text, objects=OBJECTS, predicates=paper_predicates(), types=paper_types())
    assert (info.value.text_line, info.value.text_column) == (line, column)
    assert isinstance(info.value, DomainError)


DOMAIN_OK = """(define (domain d)
  (:requirements :strips :typing)
  (:types _object - object _tray - _object)
  (:predicates (on ?o - _object ?t - _tray))
  (:action _object.drop
    :parameters (?o - _object ?t - _tray)
    :precondition (and)
    :effect (on ?o ?t)))
"""


@pytest.mark.parametrize(
    ("text", "line", "column", "match"),
    [
        (DOMAIN_OK.replace(":effect (on ?o ?t)", ":effect (on ?o ?t"), 8, 24, "unexpected end of text"),
        (DOMAIN_OK.replace(":typing)", ":typing :adl)"), 2, 34, "requirement :adl is not supported"),
        (DOMAIN_OK.replace("(and)", "(and (not (on ?o ?t)))"), 2, 4, "lack \\[':negative-preconditions'\\]"),
        (DOMAIN_OK.replace("_tray - _object", "_tray - _thing"), 3, 36, "undeclared type '_thing'"),
        (DOMAIN_OK.replace(":effect (on ?o ?t)", ":effect (forall (?x - _tray) (on ?o ?x))"), 8, 14, "'forall' is not supported"),
    ],
)
def test_bad_domains(text: str, line: int | None, column: int | None, match: str) -> None:
    with pytest.raises(DomainTextError, match=match) as info:
        parse_domain(text)
    assert (info.value.text_line, info.value.text_column) == (line, column)


def test_domain_text_parses() -> None:
    d = parse_domain(DOMAIN_OK)
    assert [t.name for t in d.types] == ["_object", "_tray"]
    assert d.actions[0].name == "_object.drop"
    assert d.actions[0].effect == And(A("on", "?o", "?t"))
    assert d.requirements == frozenset({":strips", ":typing"})


def test_problem_checked_against_domain() -> None:
    d = parse_domain(DOMAIN_OK)
    text = "(define (problem p) (:domain d)\n (:objects b - _object t - _tray)\n (:init (on b b))\n (:goal (on b t)))"
    assert parse_problem(text).init == frozenset({A("on", "b", "b")})
    with pytest.raises(DomainTextError, match="'b' is a '_object', but 'on' expects '_tray'") as info:
        parse_problem(text, domain=d)
    assert (info.value.text_line, info.value.text_column) == (3, 9)
    with pytest.raises(DomainTextError, match="negative literals are not written in :init"):
        parse_problem(text.replace("(on b b)", "(not (on b t))"))
