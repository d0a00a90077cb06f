"""Compile negative preconditions and negative goals away, for planners that
accept positive STRIPS only (pyperplan).

For every predicate ``p`` that occurs negated in a precondition or in the goal,
a complement predicate ``not-p`` with the same parameters is added:

- its initial facts are all well-typed argument tuples (objects whose type fits
  each parameter type, subtypes included) for which ``p`` is *not* in init;
- every effect that adds ``p(x)`` also deletes ``not-p(x)``, every effect that
  deletes ``p(x)`` also adds ``not-p(x)``, so ``not-p`` stays the complement;
- ``(not (p x))`` in preconditions and the goal becomes ``(not-p x)``.

The compilation is exact, with one caveat of lifted STRIPS: if an action adds
``p(?a)`` and deletes ``p(?b)`` and a grounding binds ``?a`` and ``?b`` to the
same object, STRIPS semantics keep ``p`` true (add wins), and so would the
compiled ``not-p`` be. :func:`complements_to_delete` says which complement
atoms such a grounded step must delete instead; the pyperplan backend applies
it to its grounded operators.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass

from .model import STRIPS, TYPING, Action, And, Atom, Domain, Literal, Not, Predicate, Problem
from .validate import Step, bind_step

PREFIX = "not-"


@dataclass(frozen=True)
class Compiled:
    """The result of :func:`compile_negations`.

    :param domain: the positive domain
    :param problem: the problem with complement facts in init and a positive goal
    :param complements: original predicate name to its complement's name
    """

    domain: Domain
    problem: Problem
    complements: Mapping[str, str]


def negated_predicates(domain: Domain, problem: Problem) -> tuple[str, ...]:
    """Names of predicates that occur negated in a precondition or the goal, sorted."""
    names = {a.pred for action in domain.actions for a in action.precondition.negative}
    names |= {a.pred for a in problem.goal.negative}
    return tuple(sorted(names))


def _complement_name(pred: str, taken: set[str]) -> str:
    name = PREFIX + pred
    while name in taken:
        name = PREFIX + name
    return name


def compile_negations(domain: Domain, problem: Problem) -> Compiled:
    """Compile negated preconditions and goal atoms into complement predicates.

    Returns the inputs unchanged (with an empty mapping) when nothing is negated.
    """
    negated = negated_predicates(domain, problem)
    if not negated:
        return Compiled(domain, problem, {})
    taken = {p.name for p in domain.predicates}
    complements: dict[str, str] = {}
    for pred in negated:
        complements[pred] = _complement_name(pred, taken)
        taken.add(complements[pred])

    def positive(literal: Literal) -> Atom:
        if isinstance(literal, Not):
            return Atom(complements[literal.atom.pred], literal.atom.args)
        return literal

    def effect(eff: And) -> And:
        parts: list[Literal] = []
        for lit in eff.parts:
            parts.append(lit)
            atom = lit.atom if isinstance(lit, Not) else lit
            if atom.pred in complements:
                comp = Atom(complements[atom.pred], atom.args)
                parts.append(comp if isinstance(lit, Not) else Not(comp))
        return And(*parts)

    actions = tuple(
        Action(a.name, a.params, And(*(positive(p) for p in a.precondition.parts)), effect(a.effect))
        for a in domain.actions
    )
    preds = domain.predicate_map
    new_preds = tuple(Predicate(complements[p], preds[p].params) for p in negated)
    new_domain = Domain(
        domain.name, domain.types, domain.predicates + new_preds, actions, frozenset({STRIPS, TYPING})
    )

    h = domain.hierarchy
    init = set(problem.init)
    for pred in negated:
        candidates = [
            [obj for obj, typ in problem.objects if h.fits(typ, want)] for want in preds[pred].types
        ]
        for args in itertools.product(*candidates):
            if Atom(pred, args) not in problem.init:
                init.add(Atom(complements[pred], args))
    goal = And(*(positive(p) for p in problem.goal.parts))
    new_problem = Problem(problem.name, problem.domain_name, problem.objects, frozenset(init), goal)
    return Compiled(new_domain, new_problem, complements)


def conflicted_actions(domain: Domain, complements: Mapping[str, str]) -> frozenset[str]:
    """Names of actions that add and delete atoms of the same complemented predicate.

    Only their groundings can need :func:`complements_to_delete`.
    """
    names = set()
    for action in domain.actions:
        both = {a.pred for a in action.add_effects} & {a.pred for a in action.del_effects}
        if both & set(complements):
            names.add(action.name)
    return frozenset(names)


def complements_to_delete(domain: Domain, step: Step, complements: Mapping[str, str]) -> frozenset[Atom]:
    """Complement atoms a grounded step of the *original* domain must make false.

    When the step both adds and deletes ``p(x)`` (two parameters bound to the
    same object), ``p(x)`` stays true, so ``not-p(x)`` must be deleted, though
    the compiled effects add it. ``domain`` is the original domain.
    """
    action, binding = bind_step(domain, step)

    def ground(atom: Atom) -> Atom:
        return Atom(atom.pred, tuple(binding.get(a, a) for a in atom.args))

    both = {ground(a) for a in action.add_effects} & {ground(a) for a in action.del_effects}
    return frozenset(Atom(complements[a.pred], a.args) for a in both if a.pred in complements)
