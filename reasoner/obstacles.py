"""Obstacles as facts: ``(obstructs ?x ?o ?t)`` in the domain, and which object grounding blames.

A failure predicate declared with ``pc:obstacleFor Q`` (``obstructs`` is an
obstacle for ``on``) says that the movable object ``?x`` stands in the way of
making or undoing ``(Q ?o ?t)``: of picking ``?o`` from ``?t`` or of placing it
there. Planning with such a fact is non-monotonic (the robot must first take
``?x`` away), which a positive-STRIPS planner cannot say with a universally
quantified precondition. :func:`obstacle_guards` compiles it, for the active
facts of the world only, into helper predicates and one *clearing variant* per
action that undoes ``Q``:

* ``(P-pending ?o ?t)`` holds for each active fact ``(P x o t)``; every action
  that needs or makes ``(Q ?o ?t)`` also needs ``(not (P-pending ?o ?t))``;
* ``(P-by ?x ?t)`` holds for each active fact; an action that makes ``(Q ?x ?t)``
  needs ``(not (P-by ?x ?t))``: the obstacle is not put back where it was in
  the way (it goes to another surface);
* for each action that makes ``(Q ?a ?b)`` (place adds ``(on ?o ?t)``) a variant
  ``<action>-clearing-P`` with two more parameters ``?obstructed ?obstructed_at``,
  which needs ``(P ?a ?obstructed ?obstructed_at)`` and also deletes
  ``(P-pending ?obstructed ?obstructed_at)``: putting the obstacle down
  somewhere else clears the way (holding it above the tray would not).
  :attr:`Task.variants <reasoner.domain.Task.variants>` maps it back to its
  action and the number of arguments the template body takes; the plan the
  reasoner hands on names the original action.

The fact itself expires by its geometry fingerprint when ``?x`` (or ``?o``,
``?t``) moves (:mod:`kb.failures`), so after a plan that moved ``?x`` has been
executed the guards are gone. One fact per ``(?o, ?t)`` is written at a time;
if moving ``?x`` reveals a second obstacle, grounding fails again and writes it.

:func:`blame` decides, for a grounding failure, whether an obstacle fact is
written instead of ``(unreachable ?o ?m)`` (see its docstring).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

from kb import FailureReason, FailureRecord, KnowledgeBase
from kb.errors import DomainError

from .pddl import Action, And, Atom, Not, Predicate

__all__ = ["Obstacle", "blame", "obstacle_guards", "obstacle_predicates"]

#: the extra parameters of a clearing variant: what the obstacle was in the way of, and where
EXTRA, FROM = "?obstructed", "?obstructed_at"


def obstacle_predicates(kb: KnowledgeBase) -> dict[str, tuple[str, ...]]:
    """Failure predicates declared with ``pc:obstacleFor``, to the predicates they are obstacles for."""
    return {rec.name: rec.obstacle_for for rec in kb.predicates() if rec.obstacle_for}


def obstacle_guards(kb: KnowledgeBase, actions: list[Action], facts: list[tuple[str, ...]],
                    preds: dict[str, Predicate]
                    ) -> tuple[list[Action], list[Predicate], set[Atom], dict[str, tuple[str, int]]]:
    """Compile the active obstacle facts into guards and clearing variants (see the module docstring).

    :param facts: the world's facts, active failure facts included.
    :returns: the actions (guarded, plus variants), helper predicates, helper init atoms, and the
        variants (name to ``(action name, number of its parameters)``).
    :raises DomainError: for an obstacle predicate that is not ``(P ?x ?o ?t)`` over a binary ``Q``.
    """
    present = {f[0] for f in facts}
    rules = [(p, q) for p, qs in obstacle_predicates(kb).items() if p in present for q in qs]
    if not rules:
        return actions, [], set(), {}
    helpers: list[Predicate] = []
    init: set[Atom] = set()
    for p, q in rules:
        if p not in preds or q not in preds or preds[p].arity != 3 or preds[q].arity != 2:
            raise DomainError(f"predicate {p} is declared an obstacle for {q}: it must have three parameters "
                              f"(?x ?o ?t) and {q} two (?o ?t)")
        (_, tx), _, _ = preds[p].params
        (_, to), (_, tt) = preds[q].params
        helpers += [Predicate(f"{p}-pending", (("?o", to), ("?t", tt))),
                    Predicate(f"{p}-by", (("?x", tx), ("?t", tt)))]
        for f in facts:
            if f[0] == p:
                init |= {Atom(f"{p}-pending", (f[2], f[3])), Atom(f"{p}-by", (f[1], f[3]))}
    guarded: list[Action] = []
    for act in actions:
        extra: list[Not] = []
        for p, q in rules:
            needs = [a for a in (*act.precondition.positive, *act.add_effects) if a.pred == q]
            for atom in dict.fromkeys(needs):
                extra.append(Not(Atom(f"{p}-pending", atom.args)))
            for atom in dict.fromkeys(a for a in act.add_effects if a.pred == q):
                extra.append(Not(Atom(f"{p}-by", atom.args)))
        if extra:
            act = Action(act.name, act.params, And(*act.precondition.parts, *extra), act.effect)
        guarded.append(act)
    out = list(guarded)
    variants: dict[str, tuple[str, int]] = {}
    for act in guarded:
        for p, q in rules:
            for atom in dict.fromkeys(a for a in act.add_effects if a.pred == q):
                name = f"{act.name}-clearing-{p}"
                if name in variants:  # one variant per action and obstacle predicate
                    continue
                if EXTRA in act.variables or FROM in act.variables:
                    raise DomainError(f"action {act.name} already has a parameter {EXTRA} or {FROM}")
                a, _ = atom.args
                (_, to), (_, tt) = preds[p].params[1], preds[p].params[2]
                params = (*act.params, (EXTRA, to), (FROM, tt))
                pre = And(*act.precondition.parts, Atom(p, (a, EXTRA, FROM)))
                eff = And(*act.effect.parts, Not(Atom(f"{p}-pending", (EXTRA, FROM))))
                out.append(Action(name, params, pre, eff))
                variants[name] = (act.name, len(act.params))
    return out, helpers, init, variants


@dataclass(frozen=True)
class Obstacle:
    """The movable object blamed for a failed step, and how many failed alternatives hit it."""

    name: str
    hits: int


def movable(kb: KnowledgeBase, name: str, *, exclude: tuple[str, ...] = ()) -> bool:
    """Whether pick and place can handle ``name``: movable by the ontology (:meth:`kb.KnowledgeBase.is_movable`:
    an ``_object``, not static, with a grasp set), standing on something, and none of ``exclude``."""
    w = kb.world
    if name in exclude or not w.has(name) or not w.has_pose(name) or not kb.is_movable(name):
        return False
    return any(f[0] == "on" and f[1] == name for f in w.facts("on"))


def blame(kb: KnowledgeBase, *, obj: str, support: str, args: tuple[str, ...],
          alternatives: tuple[tuple[str, str], ...], in_the_way: tuple[str, ...]) -> Obstacle | None:
    """The movable object to blame for a failed step, or ``None`` (then ``unreachable`` is written).

    Counted over the step's failed alternatives: each alternative's colliding obstacle
    (``alternatives``: ``(attempt, obstacle)`` with ``""`` for no obstacle), plus the objects the
    body found in the way before any alternative (``in_the_way``: what covers a surface with no
    free spot, one hit each). Only movable objects count (:func:`movable`; never the step's own
    object, its support, the table or a manipulator). The one with the most hits is blamed, ties
    broken by name. Static obstacles (a cubby, walls) are never blamed here: for them
    ``(unreachable ?o ?m)`` sends the planner to the other arm.
    """
    exclude = (obj, support, *args)
    hits: Counter[str] = Counter()
    for _, x in alternatives:
        if x and movable(kb, x, exclude=exclude):
            hits[x] += 1
    for x in in_the_way:
        if movable(kb, x, exclude=exclude):
            hits[x] += 1
    if not hits:
        return None
    name, n = sorted(hits.items(), key=lambda kv: (-kv[1], kv[0]))[0]
    return Obstacle(name, n)


def obstacle_record(predicate: str, obstacle: Obstacle, obj: str, support: str, base: FailureRecord,
                    reason: FailureReason) -> FailureRecord:
    """The failure record ``(predicate obstacle obj support)`` with ``base``'s provenance."""
    return FailureRecord(predicate, (obstacle.name, obj, support), reason, base.tried,
                         tuple(dict.fromkeys((*base.depends_on, obstacle.name))), base.step, base.template,
                         base.run, base.seed)


def obstacle_failure(kb: KnowledgeBase, action: Action, args: tuple[str, ...], record: FailureRecord,
                     obj: str, in_the_way: tuple[str, ...]) -> FailureRecord | None:
    """The obstacle fact to write for a failed step instead of ``record`` (``unreachable``), or ``None``.

    The step's support is the ``?t`` of the atom ``(Q ?o ?t)`` of an obstacle predicate's ``Q``
    that the step's action needs, makes or undoes for ``obj`` (a pick's ``(on ?o ?t)``); the
    obstacle is chosen by :func:`blame` from the colliding obstacles of the step's tried
    alternatives (``record.tried``) and ``in_the_way``. The fact's reason is the original one,
    with the blamed obstacle.
    """
    binding = dict(zip(action.variables, args))
    for pred, qs in sorted(obstacle_predicates(kb).items()):
        for atom in (*action.precondition.positive, *action.add_effects, *action.del_effects):
            if atom.pred not in qs or len(atom.args) != 2 or binding.get(atom.args[0]) != obj:
                continue
            support = binding.get(atom.args[1], atom.args[1])
            hits = tuple((t.attempt, t.reason.obstacle) for t in record.tried
                         if t.reason is not None and t.reason.kind == "collision")
            found = blame(kb, obj=obj, support=support, args=args, alternatives=hits, in_the_way=in_the_way)
            if found is None:
                continue
            r = record.reason
            pairs = [t.reason.pair for t in record.tried if t.reason is not None and
                     t.reason.kind == "collision" and t.reason.obstacle == found.name and t.reason.pair]
            pair = r.pair if r.obstacle == found.name else (pairs[0] if pairs else ())
            how = (f"{found.hits} failed alternative(s) collided with it" if pairs else
                   f"it covers the free surface of {support}")
            text = f"{found.name} is in the way of {action.name} {' '.join(args)}: {how}; {r.text}"
            reason = FailureReason("collision" if pairs else r.kind, text, pair, found.name,
                                   (("hits", float(found.hits)),))
            return obstacle_record(pred, found, obj, support, record, reason)
    return None
