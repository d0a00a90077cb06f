"""Checks of a problem against a domain (the domain checks its actions itself,
see :func:`reasoner.pddl.model.check_action`)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from .model import Atom, Domain, Predicate, Problem, TypeHierarchy


def check_problem(domain: Domain, problem: Problem) -> list[str]:
    """List what is wrong with a problem against a domain (empty: fine).

    Reports a domain-name mismatch, objects of unknown types, and init or goal
    atoms with undeclared predicates, wrong arity, undeclared objects or objects
    whose type does not fit.
    """
    issues: list[str] = []
    if problem.domain_name != domain.name:
        issues.append(f"problem {problem.name!r} is for domain {problem.domain_name!r}, not {domain.name!r}")
    h = domain.hierarchy
    for obj, typ in problem.objects:
        if not h.known(typ):
            issues.append(f"object {obj!r} has unknown type {typ!r}")
    sections: list[tuple[str, Iterable[Atom]]] = [
        ("init", sorted(problem.init, key=str)),
        ("goal", problem.goal.atoms()),
    ]
    for section, atoms in sections:
        for atom in atoms:
            issues.extend(ground_atom_issues(atom, domain.predicate_map, problem.object_types, h, where=section))
    return issues


def ground_atom_issues(
    atom: Atom,
    predicates: Mapping[str, Predicate],
    objects: Mapping[str, str],
    hierarchy: TypeHierarchy | None,
    *,
    where: str,
) -> list[str]:
    """Problems of one ground atom: predicate, arity, objects, and (if a hierarchy is given) types."""
    pred = predicates.get(atom.pred)
    if pred is None:
        return [f"{where} {atom}: undeclared predicate {atom.pred!r}"]
    if pred.arity != len(atom.args):
        return [f"{where} {atom}: predicate {atom.pred!r} takes {pred.arity} argument(s), got {len(atom.args)}"]
    issues: list[str] = []
    for arg, want in zip(atom.args, pred.types):
        have = objects.get(arg)
        if have is None:
            issues.append(f"{where} {atom}: undeclared object {arg!r}")
        elif hierarchy is not None and hierarchy.known(have) and not hierarchy.fits(have, want):
            issues.append(f"{where} {atom}: {arg!r} is a {have!r}, but {atom.pred!r} expects {want!r} there")
    return issues
