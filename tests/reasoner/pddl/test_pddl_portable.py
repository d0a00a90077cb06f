"""Portable names and plan files (:mod:`reasoner.pddl.portable`)."""

from __future__ import annotations

import pytest
from pddl.parser.domain import DomainParser
from pddl.parser.problem import ProblemParser

from reasoner.pddl import Domain, PlanFileError, Problem, check_plan, portable_task, read_plan
from reasoner.pddl.names import is_strict
from reasoner.pddl.portable import format_portable_domain, format_portable_problem, portable_names


def test_names_are_legal_and_injective() -> None:
    names = ["_object", "_object.pick", "fc-object", "object-pick", "_object-pick", "a.b", "a-b", "tray", "_x.y.z",
             "_either", "_and"]
    table = portable_names(names)
    mapped = [table.portable(n) for n in names]
    assert all(is_strict(m) for m in mapped)
    assert len(set(mapped)) == len(names)
    assert table.portable("tray") == "tray" and table.portable("fc-object") == "fc-object"
    assert table.portable("_object") != "fc-object"  # the legal name keeps its own spelling
    assert all(table.pragmata(table.portable(n)) == n for n in names)
    assert set(table.to_portable) == {n for n in names if not is_strict(n)}


def test_names_are_deterministic() -> None:
    a = portable_names(["_b.c", "_a", "x"])
    b = portable_names(["x", "_a", "_b.c"])
    assert a == b


def test_portable_task_parses_with_the_strict_parser(domain: Domain, problem: Problem) -> None:
    port = portable_task(domain, problem)
    DomainParser()(format_portable_domain(port))
    ProblemParser()(format_portable_problem(port))
    assert not any(a.precondition.negative for a in port.domain.actions)


def test_plan_in_portable_names_validates_against_the_original(domain: Domain, problem: Problem) -> None:
    from reasoner.pddl import get_planner

    port = portable_task(domain, problem)
    result = get_planner("pyperplan").solve(port.domain, port.problem)
    assert result.solved
    text = "\n".join("(" + " ".join((name, *args)) + ")" for name, args in result.steps)
    lines = read_plan(text, names=port.names)
    verdict = check_plan(domain, problem, [pl.step for pl in lines])
    assert verdict.ok, verdict.reason
    assert [pl.line for pl in lines] == list(range(1, len(lines) + 1))


def test_read_plan_errors_carry_kind_line_and_column() -> None:
    names = portable_names(["_object.pick"])
    with pytest.raises(PlanFileError, match=r"p\.txt:3: expected one step") as info:
        read_plan("; c\n(fc-object-pick a)\n  pick a b\n", names=names, path="p.txt")
    assert info.value.kind == "syntax" and info.value.line == 3 and info.value.column == 3
    with pytest.raises(PlanFileError) as info:
        read_plan("(fc-object-pick a zz)\n", names=names, known={"_object.pick", "a"})
    assert info.value.kind == "unknown_name" and info.value.column == 19
    steps = read_plan("1: (FC-OBJECT-PICK a)\n", names=names)
    assert steps[0].step == ("_object.pick", ("a",))


def test_check_plan_fields(domain: Domain, problem: Problem) -> None:
    verdict = check_plan(domain, problem, [("nope", ())])
    assert (verdict.ok, verdict.failed_step, verdict.kind) == (False, 1, "bad_step")
    verdict = check_plan(domain, problem, [])
    assert verdict.kind == "goal" and verdict.atom is not None and verdict.failed_step is None
