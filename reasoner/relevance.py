"""Goal-directed pruning: keep only the objects a plan for this goal is likely to involve.

A world may hold a thousand objects while the goal touches five. Planners
ground every action over every object, so the domain and problem should hold
only what matters. This is a backward analysis over the action schemas, bound
one variable at a time (never grounding whole actions):

* start from the goal atoms (ground);
* for a pattern atom (some arguments bound) and each action whose effect can
  produce it, bind the action's variables from the pattern. Every other
  variable takes

  1. the objects that *init* facts offer for the preconditions it shares with
     a bound variable (type-checked): the bottle's current tray for
     ``(on ?o ?t)`` when ``?o`` is bound; else
  2. the objects of its type already found relevant: the goal's tray is where
     a hand can put down what it holds; else
  3. all objects of its type (a shear for ``cut`` when none is relevant yet);

* each precondition then becomes a new pattern, once per candidate of one of
  its unbound variables (or as it is, when all its variables are bound).

A variable guarded by a substitution (``(<template>-substitute ?h)``,
:mod:`reasoner.substitution`) takes the objects the guard's init facts offer:
the stone standing in for the missing hammer, which no other rule would find.

Manipulators are always kept. A pattern about manipulators only (``(free
right_arm)``) is expanded with init's objects alone: freeing a hand brings in
what it holds in init (and a place to put it, by rule 2); a hand that becomes
busy during a plan holds what the plan picked, which is relevant already, so a
pattern that leaves the object open (``(bound ? right_arm)``) is not expanded
(expanding it offered every relevant object for pick, and every tray to put
each down on, by rule 3, whenever no tray was relevant yet).

The analysis is deliberately *not* complete. A sound backward relevance
analysis keeps every object that can stand in a relevant atom; for
``(on small_bottle tray)`` that is every ``_tray`` in the world (the bottle
could be put on each of them before it is picked for the last time), and each
tray's own ``on`` fact makes it pickable in turn. In the benchmark's world of
1000 objects with 100 trays, that kept 108 objects for a 5-object goal and Fast
Downward needed 3.7 s, pyperplan 2 minutes; rules 1 and 2 keep 13 objects (the
current supports and the surfaces already involved) and both plan in 0.05-0.12 s.
They lose plans only when the objects init offers (or the relevant ones)
cannot serve while another object could, e.g. a goal that names a shear both
arms cannot reach while another shear would cut
(``tests/reasoner/test_reasoner_pruning.py`` builds that world). So pruning
is an optimisation, never a restriction: when the pruned problem has no plan,
:func:`reasoner.solve.plan_goal` plans again on the full one.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from typing import Callable, Iterable

from .pddl import Action, Atom

Pattern = tuple[str, tuple[str | None, ...], bool]  # predicate, args (None = unbound), positive?
Fact = tuple[str, tuple[str, ...]]  # a ground init atom as (predicate, args): no Atom built for pruned facts
Fits = Callable[[str, str], bool]

__all__ = ["Fact", "Relevance", "relevant_objects"]


@dataclass(frozen=True)
class Relevance:
    """What the analysis kept.

    :param objects: the relevant objects (manipulators included)
    :param patterns: how many patterns were expanded (the analysis' work)
    """

    objects: frozenset[str]
    patterns: int


class _InitIndex:
    """Init facts by predicate and by (predicate, position, object)."""

    def __init__(self, init: Iterable[Fact]) -> None:
        self.by_pred: dict[str, list[tuple[str, ...]]] = defaultdict(list)
        self.by_arg: dict[tuple[str, int, str], list[tuple[str, ...]]] = defaultdict(list)
        for pred, args in init:
            self.by_pred[pred].append(args)
            for i, x in enumerate(args):
                self.by_arg[(pred, i, x)].append(args)

    def matches(self, pred: str, args: tuple[str | None, ...]) -> list[tuple[str, ...]]:
        """Init argument tuples of ``pred`` that agree with ``args`` where it is bound."""
        bound = [(i, a) for i, a in enumerate(args) if a is not None]
        if not bound:
            return list(self.by_pred.get(pred, ()))
        pool = min((self.by_arg.get((pred, i, a), []) for i, a in bound), key=len)
        return [c for c in pool if len(c) == len(args) and all(a is None or a == x for a, x in zip(args, c))]


class _Objects:
    """Objects by type (subtypes included), all of them or the relevant ones only."""

    def __init__(self, object_types: dict[str, str], fits: Fits, relevant: set[str]) -> None:
        self.types = object_types
        self.fits = fits
        self.relevant = relevant
        self._by_type: dict[str, list[str]] = defaultdict(list)
        for obj, t in sorted(object_types.items()):
            self._by_type[t].append(obj)
        self._all: dict[str, list[str]] = {}

    def fit(self, obj: str, wanted: str) -> bool:
        return obj in self.types and self.fits(self.types[obj], wanted)

    def all_of(self, wanted: str) -> list[str]:
        if wanted not in self._all:
            self._all[wanted] = [o for t, objs in self._by_type.items() if self.fits(t, wanted) for o in objs]
        return self._all[wanted]

    def relevant_of(self, wanted: str) -> list[str]:
        return sorted(o for o in self.relevant if self.fit(o, wanted))


def relevant_objects(actions: Iterable[Action], init: Iterable[Fact], goal: Iterable[tuple[Atom, bool]],
                     object_types: dict[str, str], fits: Fits, manipulators: Iterable[str],
                     *, limit: int = 100_000, offers: Iterable[str] = ()) -> Relevance:
    """The objects a plan for ``goal`` is likely to involve (see the module docstring).

    :param actions: the domain's actions (after overrides and failure guards)
    :param init: the initial facts as (predicate, args)
    :param goal: (atom, positive?) pairs of the goal conjunction
    :param object_types: object -> its type
    :param fits: ``fits(type, wanted_type)`` subtype test
    :param manipulators: the robot's manipulators (always kept)
    :param limit: stop after expanding this many patterns (what was found so far is kept)
    :param offers: static guard predicates whose init facts offer their objects to an unbound variable
        (the substitution guards)
    """
    actions = list(actions)
    index = _InitIndex(init)
    relevant: set[str] = set(manipulators)
    objects = _Objects(object_types, fits, relevant)
    seen: set[Pattern] = set()
    work: list[Pattern] = []

    def push(p: Pattern) -> None:
        if p not in seen:
            seen.add(p)
            work.append(p)

    for atom, positive in goal:
        relevant.update(atom.args)
    for atom, positive in reversed(list(goal)):
        push((atom.pred, tuple(atom.args), positive))
    manips = set(manipulators)
    offer_set = frozenset(offers)
    expanded = 0
    while work and expanded < limit:
        pred, args, positive = work.pop()
        if all(a is None for a in args) and args:
            continue
        hands_only = all(a is None or a in manips for a in args)
        if hands_only and None in args:
            continue  # (bound ? right_arm): what a hand comes to hold is what the plan picked, relevant already
        expanded += 1
        for action in actions:
            effects = action.add_effects if positive else action.del_effects
            for eff in effects:
                if eff.pred != pred or len(eff.args) != len(args):
                    continue
                binding = _bind(action, eff, args, objects)
                if binding is None:
                    continue
                cands = _candidates(action, binding, index, objects, init_only=hands_only, offers=offer_set)
                if cands is None:
                    continue
                for objs in cands.values():
                    relevant.update(objs)
                for pre in action.precondition.positive:
                    base = tuple(binding.get(a) for a in pre.args)
                    free = [i for i, v in enumerate(pre.args) if v not in binding]
                    if not free:
                        push((pre.pred, base, True))
                    for i in free:
                        for obj in cands.get(pre.args[i], ()):
                            push((pre.pred, base[:i] + (obj,) + base[i + 1:], True))
    return Relevance(frozenset(relevant), expanded)


def _bind(action: Action, eff: Atom, args: tuple[str | None, ...], objects: _Objects) -> dict[str, str] | None:
    """The binding of ``action``'s variables that makes ``eff`` match the pattern ``args`` (None: no match)."""
    ptypes = dict(action.params)
    binding: dict[str, str] = {}
    for var, val in zip(eff.args, args):
        if val is None:
            continue
        if binding.get(var, val) != val or not objects.fit(val, ptypes.get(var, "")):
            return None
        binding[var] = val
    return binding


def _candidates(action: Action, binding: dict[str, str], index: _InitIndex, objects: _Objects,
                *, init_only: bool = False, offers: frozenset[str] = frozenset()) -> dict[str, list[str]] | None:
    """Objects each unbound variable of ``action`` may take, given ``binding`` (rules 1-3).

    With ``init_only``, a variable that shares a precondition with a bound one
    takes init's objects only, and ``None`` says init offers none.
    """
    out: dict[str, list[str]] = {}
    for var, typ in action.params:
        if var in binding:
            continue
        found: set[str] = set()
        narrowed = False
        for pre in action.precondition.positive:
            if var not in pre.args:
                continue
            pattern = tuple(binding.get(a) for a in pre.args)
            if all(p is None for p in pattern) and pre.pred not in offers:
                continue  # nothing bound in this atom: it does not narrow the variable
            narrowed = True
            for args in index.matches(pre.pred, pattern):
                for a, v in zip(pre.args, args):
                    if a == var and objects.fit(v, typ):
                        found.add(v)
        if init_only and narrowed and not found:
            return None
        out[var] = sorted(found) or objects.relevant_of(typ) or objects.all_of(typ)
    return out
