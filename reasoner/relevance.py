"""Goal-directed pruning: keep only the objects a plan for this goal can involve.

A world may hold a thousand objects while the goal touches five. Planners
ground every action over every object, so the domain and problem should hold
only what is relevant. This is a backward relevance analysis over the action
schemas, bound one variable at a time (never grounding whole actions):

* start from the goal atoms (ground);
* for a pattern atom (some arguments bound) and each action whose effect can
  produce it, bind the action's variables from the pattern; every other
  variable takes the objects that *init* facts offer for the preconditions it
  appears in (type-checked), or — when nothing in init constrains it and the
  pattern names a non-manipulator object — all objects of its type;
* each precondition then becomes a new pattern, once per candidate of one
  variable; patterns whose only bound arguments are manipulators are not
  expanded (freeing a hand needs only what it holds, found through init).

Manipulators are always kept. Pruning is an optimisation, not a restriction:
when the pruned problem has no plan, :mod:`reasoner.solve` plans again
without it.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from typing import Any, Callable, Iterable

from .pddl import Action, Atom

Pattern = tuple[str, tuple[str | None, ...], bool]  # predicate, args (None = unbound), positive?


@dataclass(frozen=True)
class Relevance:
    objects: frozenset[str]
    patterns: int  # how many patterns were expanded (the analysis' work)


class _InitIndex:
    def __init__(self, init: Iterable[Atom]) -> None:
        self.by_pred: dict[str, list[tuple[str, ...]]] = defaultdict(list)
        for a in init:
            self.by_pred[a.pred].append(a.args)

    def matches(self, pred: str, args: tuple[str | None, ...]) -> list[tuple[str, ...]]:
        out = []
        for cand in self.by_pred.get(pred, ()):
            if all(a is None or a == c for a, c in zip(args, cand)):
                out.append(cand)
        return out


def relevant_objects(actions: Iterable[Action], init: Iterable[Atom], goal: Iterable[tuple[Atom, bool]],
                     object_types: dict[str, str], fits: Callable[..., Any], manipulators: Iterable[str],
                     *, limit: int = 100_000) -> Relevance:
    """The objects a plan for ``goal`` can involve (see the module docstring).

    :param goal: (atom, positive?) pairs of the goal conjunction
    :param object_types: object -> its type
    :param fits: ``fits(type, wanted_type)`` subtype test
    """
    actions = list(actions)
    index = _InitIndex(init)
    manips = set(manipulators)
    by_type: dict[str, list[str]] = defaultdict(list)
    for obj, t in sorted(object_types.items()):
        by_type[t].append(obj)
    type_cache: dict[str, list[str]] = {}

    def of_type(wanted: str) -> list[str]:
        if wanted not in type_cache:
            type_cache[wanted] = [o for t, objs in by_type.items() if fits(t, wanted) for o in objs]
        return type_cache[wanted]

    relevant: set[str] = set(manips)
    seen: set[Pattern] = set()
    work: list[Pattern] = []

    def push(p: Pattern) -> None:
        if p not in seen:
            seen.add(p)
            work.append(p)

    for atom, positive in goal:
        relevant.update(atom.args)
        push((atom.pred, tuple(atom.args), positive))
    expanded = 0
    while work and expanded < limit:
        pred, args, positive = work.pop()
        bound_objects = [a for a in args if a is not None and a not in manips]
        if not bound_objects:
            continue
        expanded += 1
        for action in actions:
            effects = action.add_effects if positive else action.del_effects
            ptypes = dict(action.params)
            for eff in effects:
                if eff.pred != pred or len(eff.args) != len(args):
                    continue
                binding: dict[str, str] = {}
                ok = True
                for var, val in zip(eff.args, args):
                    if val is None:
                        continue
                    if binding.get(var, val) != val or not fits(object_types.get(val, ""), ptypes.get(var, "")):
                        ok = False
                        break
                    binding[var] = val
                if not ok:
                    continue
                cands = _candidates(action, binding, index, object_types, fits, of_type)
                for objs in cands.values():
                    relevant.update(objs)
                for pre in action.precondition.positive:
                    base = tuple(binding.get(a) for a in pre.args)
                    push((pre.pred, base, True))
                    for i, var in enumerate(pre.args):
                        if var in binding:
                            continue
                        for obj in cands.get(var, ()):
                            push((pre.pred, base[:i] + (obj,) + base[i + 1:], True))
    return Relevance(frozenset(relevant), expanded)


def _candidates(action: Action, binding: dict[str, str], index: _InitIndex, object_types: dict[str, str],
                fits: Callable[..., Any], of_type: Callable[..., Any]) -> dict[str, list[str]]:
    """Objects each unbound variable of ``action`` may take, given ``binding``."""
    out: dict[str, list[str]] = {}
    for var, typ in action.params:
        if var in binding:
            continue
        found: set[str] = set()
        for pre in action.precondition.positive:
            if var not in pre.args:
                continue
            pattern = tuple(binding.get(a) for a in pre.args)
            if all(p is None for p in pattern):
                continue  # nothing bound in this atom: it does not narrow the variable
            for args in index.matches(pre.pred, pattern):
                for a, v in zip(pre.args, args):
                    if a == var and fits(object_types.get(v, ""), typ):
                        found.add(v)
        # unconstrained, or constrained only by facts a plan can still make true: any object of the type
        out[var] = sorted(found) if found else list(of_type(typ))
    return out
