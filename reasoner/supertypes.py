"""Classes with several superclasses in a PDDL domain: a type tree plus static type predicates.

PDDL's ``:typing`` gives each type one parent, and the planners pragmata drives
take nothing more: Fast Downward rejects ``either`` types, pyperplan is positive
STRIPS with typing only. A functional object class may have several
superclasses (``mustard_bottle`` is a scanned ``_solid`` and a
``_squeeze_bottle``), so the domain is written as follows:

* every class keeps its *first* parent (parents are sorted by name) as its PDDL
  parent: the *type tree*;
* a type ``T`` is *exact* when every class present that derives from ``T`` has
  ``T`` on its tree path: then ``?x - T`` means what the ontology means, and
  nothing changes (an ontology without several superclasses gets the very
  domain it got before);
* otherwise ``?x - T`` (in an action or a predicate) is written with the most
  specific tree type above ``T`` and all those classes (possibly ``object``),
  and an action adds the static precondition ``(is-T ?x)``; the problem's init
  holds ``(is-T o)`` for every object whose class derives from ``T``.

Sound and complete for the ontology's meaning: an action applies to exactly the
objects whose class derives from each parameter's type, and a fact's arguments
keep fitting their (widened) predicate types, since the widened type of a class
lies above the widened type of each of its subclasses. The predicates are
static, so both planners compile them away while grounding; plain ``:strips``
and ``:typing`` suffice, and the portable export renames them like any other
predicate.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Iterable, Mapping

from kb.errors import DomainError

from .pddl import ROOT, Action, And, Atom, Predicate, Type

#: the static predicate standing for membership of type ``T``
TYPE_PREDICATE = "is-{}"

__all__ = ["Encoded", "TYPE_PREDICATE", "encode_supertypes"]


@dataclass(frozen=True)
class Encoded:
    """A domain's parts with every type fitting a tree."""

    types: tuple[Type, ...]
    predicates: tuple[Predicate, ...]
    actions: tuple[Action, ...]
    init: frozenset[Atom]
    #: type -> its static predicate, for the types that needed one
    type_predicates: Mapping[str, str]


def encode_supertypes(types: Iterable[str], ancestors: Callable[[str], tuple[str, ...]],
                      parents: Callable[[str], tuple[str, ...]], predicates: Iterable[Predicate],
                      actions: Iterable[Action], objects: Mapping[str, str]) -> Encoded:
    """Write ``types`` (closed under ancestors) as a tree, with type predicates where the tree is not enough.

    :param types: the types of the domain (every ancestor of each included)
    :param ancestors: a class and all its superclasses (every parent's)
    :param parents: the direct superclasses of a class, in order (the first is its tree parent)
    :param predicates: the domain's predicates, with the ontology's types
    :param actions: the domain's actions, with the ontology's types
    :param objects: the problem's objects and their classes
    :raises DomainError: if a type predicate's name is already a declared predicate
    """
    names = sorted(set(types))
    classes = set(names) | set(objects.values())
    preds = list(predicates)
    actions = tuple(actions)
    if all(len(parents(c)) <= 1 for c in classes):  # a tree already (ancestors are among the types)
        return Encoded(tuple(Type(t, parents(t)[0] if parents(t) else None) for t in names), tuple(preds),
                       actions, frozenset(), {})
    tree_parent = {t: (parents(t)[0] if parents(t) else None) for t in names}

    def chain(t: str) -> list[str]:
        out = [t]
        while tree_parent.get(out[-1]):
            out.append(tree_parent[out[-1]])  # type: ignore[arg-type]
        return out

    # the classes below each type that do not have it on their tree path
    off_tree: dict[str, set[str]] = {}
    chains: dict[str, list[str]] = {}
    for c in classes:
        anc = ancestors(c)
        if len(anc) == 1 or all(len(parents(a)) <= 1 for a in anc):
            continue  # a chain: every ancestor is on the tree path
        chains[c] = chain(c)
        for t in set(anc) - set(chains[c]):
            off_tree.setdefault(t, set()).add(c)
    wide: dict[str, str] = {}
    for t, members in sorted(off_tree.items()):
        if t not in tree_parent:
            continue
        mine = chains.get(t) or chain(t)
        common = set(mine).intersection(*(set(chains[c]) for c in members))
        wide[t] = next((a for a in mine if a in common), ROOT)
    if not wide:
        return Encoded(tuple(Type(t, tree_parent[t]) for t in names), tuple(preds), actions, frozenset(), {})
    declared = {p.name for p in preds}
    guarded = {t for act in actions for _, t in act.params if t in wide}  # types an action's parameter needs
    type_pred = {t: TYPE_PREDICATE.format(t) for t in sorted(guarded)}
    clash = sorted(declared & set(type_pred.values()))
    if clash:
        raise DomainError(f"predicate {clash[0]!r} is declared in the ontology, but pragmata uses that name for "
                          f"the type {clash[0][len(TYPE_PREDICATE.format('')):]!r} (a class with several superclasses)")

    def widen(params: tuple[tuple[str, str], ...]) -> tuple[tuple[str, str], ...]:
        return tuple((v, wide.get(t, t)) for v, t in params)

    out_preds = [Predicate(p.name, widen(p.params)) for p in preds]
    out_preds += [Predicate(type_pred[t], (("?x", wide[t]),)) for t in sorted(type_pred)]
    out_actions = []
    for act in actions:
        guards = [Atom(type_pred[t], (v,)) for v, t in act.params if t in type_pred]
        pre = And(*act.precondition.parts, *guards) if guards else act.precondition
        out_actions.append(Action(act.name, widen(act.params), pre, act.effect))
    init = frozenset(Atom(type_pred[t], (o,)) for o, c in objects.items() for t in ancestors(c) if t in type_pred)
    return Encoded(tuple(Type(t, tree_parent[t]) for t in names), tuple(out_preds), tuple(out_actions), init,
                   type_pred)
