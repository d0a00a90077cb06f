"""The one PDDL formatter: :class:`~reasoner.pddl.model.Domain` and
:class:`~reasoner.pddl.model.Problem` to text.

Output is deterministic: the model is already in canonical order (see
:mod:`reasoner.pddl.model`), init atoms are sorted, and layout is fixed. Names
are written as they are (``_object``, ``_object.pick``): Fast Downward and
pyperplan accept them; :mod:`reasoner.pddl.parse` maps them for the strict parser.

Layout: one type per line as ``child - parent`` (``- object`` for a type at the
root: in a typed list an untyped name would take the type of the next ``- t``),
one predicate per line, every parameter typed, conditions and
effects always as ``(and ...)``.
"""

from __future__ import annotations

from .model import REQUIREMENT_ORDER, ROOT, Action, And, Atom, Domain, Params, Problem

_INDENT = "  "


def format_params(params: Params) -> str:
    """``?o - _object ?m - _manipulator`` for a parameter list."""
    return " ".join(f"{var} - {typ}" for var, typ in params)


def format_formula(formula: And) -> str:
    """``(and (free ?m) (not (on ?o ?t)))``; ``(and)`` when empty."""
    return str(formula)


def format_atom(atom: Atom) -> str:
    """``(on small_bottle tray)``."""
    return str(atom)


def format_action_header(action: Action) -> str:
    """The body of an action as stored in the ontology (``:parameters`` .. ``:effect``)."""
    return (
        f":parameters ({format_params(action.params)})\n"
        f":precondition {format_formula(action.precondition)}\n"
        f":effect {format_formula(action.effect)}"
    )


def _action(action: Action) -> list[str]:
    body = format_action_header(action).split("\n")
    return [f"(:action {action.name}", *(_INDENT + line for line in body), ")"]


def format_domain(domain: Domain) -> str:
    """The PDDL text of a domain, ending with a newline."""
    assert domain.requirements is not None
    reqs = " ".join(r for r in REQUIREMENT_ORDER if r in domain.requirements)
    lines = [f"(define (domain {domain.name})", f"{_INDENT}(:requirements {reqs})"]
    if domain.types:
        lines.append(f"{_INDENT}(:types")
        for t in domain.types:
            lines.append(f"{_INDENT * 2}{t.name} - {t.parent or ROOT}")
        lines.append(f"{_INDENT})")
    if domain.predicates:
        lines.append(f"{_INDENT}(:predicates")
        for p in domain.predicates:
            params = format_params(p.params)
            lines.append(f"{_INDENT * 2}({p.name}{' ' + params if params else ''})")
        lines.append(f"{_INDENT})")
    for action in domain.actions:
        lines.extend(_INDENT + line for line in _action(action))
    lines.append(")")
    return "\n".join(lines) + "\n"


def format_problem(problem: Problem) -> str:
    """The PDDL text of a problem, ending with a newline."""
    lines = [f"(define (problem {problem.name})", f"{_INDENT}(:domain {problem.domain_name})"]
    if problem.objects:
        lines.append(f"{_INDENT}(:objects")
        lines.extend(f"{_INDENT * 2}{obj} - {typ}" for obj, typ in problem.objects)
        lines.append(f"{_INDENT})")
    lines.append(f"{_INDENT}(:init")
    lines.extend(f"{_INDENT * 2}{atom}" for atom in sorted(problem.init, key=_atom_key))
    lines.append(f"{_INDENT})")
    lines.append(f"{_INDENT}(:goal {format_formula(problem.goal)})")
    lines.append(")")
    return "\n".join(lines) + "\n"


def _atom_key(atom: Atom) -> tuple[str, tuple[str, ...]]:
    return atom.pred, atom.args
