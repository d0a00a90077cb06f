"""Obstacles as facts: ``(obstructs ?x ?o ?t)`` in the domain, and which object grounding blames.

A failure predicate declared with ``pc:obstacleFor Q`` (``obstructs`` is an
obstacle for ``on``) says that the movable object ``?x`` stands in the way of
making or undoing ``(Q ?o ?t)``: of picking ``?o`` from ``?t`` or of placing it
there. Planning with such a fact is non-monotonic (the robot must first take
``?x`` away, and may have to bring it back later), which a positive-STRIPS
planner cannot say with a universally quantified precondition.
:func:`obstacle_guards` compiles it, for the active facts of the world only,
into helper predicates, *clearing variants* of the actions that make ``Q`` and
*freeing variants* of the actions that undo it. For an active fact
``(P x o t)`` let ``s`` be what ``x`` stands on in the world (its ``(Q x s)``;
``t`` if it stands on nothing) — the fact is active only while ``x`` has not
moved (its fingerprint), so ``s`` is where ``x`` was in the way:

* ``(P-pending ?o ?t)`` holds for ``(o, t)``; every action that needs or makes
  ``(Q ?o ?t)`` also needs ``(not (P-pending ?o ?t))``;
* ``(P-by ?x ?t)`` holds for ``(x, s)`` and ``(x, t)``; an action that makes
  ``(Q ?x ?t)`` needs ``(not (P-by ?x ?t))``: the obstacle is put back neither
  on what it stood on when it was in the way nor on the obstructed object's
  support, *while the obstructed object is still there*;
* for each action that makes ``(Q ?a ?b)`` (place adds ``(on ?o ?t)``) a variant
  ``<action>-clearing-P`` with two more parameters ``?obstructed ?obstructed_at``,
  which needs ``(P ?a ?obstructed ?obstructed_at)`` and also deletes
  ``(P-pending ?obstructed ?obstructed_at)``: putting the obstacle down
  somewhere else clears the way (holding it above the tray would not);
* for each action that makes ``(Q ?a ?b)`` also a variant ``<action>-freeing-P``
  with three more parameters ``?obstacle ?obstacle_at ?freed_at``, which needs
  ``(P ?obstacle ?a ?freed_at)`` and ``(P-returns ?obstacle ?obstacle_at)`` and
  also deletes ``(P-by ?obstacle ?obstacle_at)`` and ``(P-by ?obstacle ?freed_at)``:
  once the obstructed object has been put down, the obstacle may go back where
  it stood — to its own goal, in a non-monotonic problem
  (``scenes/nonmonotonic.yaml``). An action that is both (the obstacle of one
  fact is the obstructed object of another) also gets the variant
  ``<action>-clearing-P-freeing-P`` with all five parameters.
  ``(P-returns x s)`` is static and holds only for an obstacle ``x`` of exactly
  one active fact: the deletion is then sound (no other object ``x`` was in the
  way of still needs the way). An obstacle of several facts keeps the
  restriction for the whole plan (it goes elsewhere, as before the freeing
  variant existed): "not before the last of them" would need a count, which
  STRIPS cannot say without one variant per subset of facts.

  Why this encoding: positive STRIPS with negative preconditions can end a
  restriction only by an action deleting a fact, so some action of the
  obstructed object must delete ``-by``. The earliest sound one is the pick
  that takes ``o`` off ``t``; the freeing variant is on the *place* of ``o``
  instead, one step later: with the pick, the shortest plans put the obstacle
  back while the other hand still held ``o`` lifted just above the spot
  (measured on ``scenes/nonmonotonic.yaml``, justin, seed 0: both arms' put-backs
  collided with the arm holding the target, and no plan was left). Requiring
  ``o`` put down first loses only plans where ``x`` must be back before ``o``
  can be put down (``o`` stacked on ``x``), none of the problems here.
  Keying ``-by`` on ``x``'s own support ``s`` as well as ``t`` matters when
  ``x`` stands on a region on the table: keyed on ``t`` only, the planner
  "cleared" the way by putting ``x`` straight back on its region (measured on
  the same scene before this change).

:attr:`Task.variants <reasoner.domain.Task.variants>` maps each variant back to
its action and the number of arguments the template body takes; the plan the
reasoner hands on names the original action. A variant is made only where the
action's arguments fit the obstacle predicate's types (``_block.unstack``'s
``?t`` is a block, never an obstructed ``_tray``: no freeing variant).

The fact itself expires by its geometry fingerprint when ``?x`` (or ``?o``,
``?t``) moves (:mod:`kb.failures`), so after a plan that moved ``?x`` or ``?o``
has been executed the guards are gone — also when ``?x`` is back at its old
pose to the millimetre, since ``?o`` has moved. One fact per ``(?o, ?t)`` is
written at a time; if moving ``?x`` reveals a second obstacle, grounding fails
again and writes it.

:func:`blame` decides, for a grounding failure, whether an obstacle fact is
written instead of ``(unreachable ?o ?m)`` (see its docstring).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

from kb import FailureReason, FailureRecord, KnowledgeBase
from kb.errors import DomainError

from .pddl import Action, And, Atom, Not, Predicate

if TYPE_CHECKING:
    from .domain import Task
    from .solve import PlanStep

__all__ = ["Obstacle", "blame", "moved_objects", "obstacle_guards", "obstacle_predicates", "placed_in_the_way"]

#: the extra parameters of a clearing variant: what the obstacle was in the way of, and where
EXTRA, FROM = "?obstructed", "?obstructed_at"
#: the extra parameters of a freeing variant: the obstacle that may go back, where it stood, and where it
#: was in the way of the object put down
OBSTACLE, OBSTACLE_AT, FREED_AT = "?obstacle", "?obstacle_at", "?freed_at"


def obstacle_predicates(kb: KnowledgeBase) -> dict[str, tuple[str, ...]]:
    """Failure predicates declared with ``pc:obstacleFor``, to the predicates they are obstacles for."""
    return {rec.name: rec.obstacle_for for rec in kb.predicates() if rec.obstacle_for}


def moved_objects(kb: KnowledgeBase, task: Task, steps: Sequence[PlanStep]) -> tuple[str, ...]:
    """The objects ``steps`` move, in order, read from their actions' declared effects (not from the order
    of their arguments): each argument in the first place (``?o``) of an atom the action adds or deletes
    whose predicate says where things stand — one that an obstacle predicate is declared for
    (``pc:obstacleFor``: ``on``). A pick deletes ``(on ?o ?t)``, a place adds it: both move ``?o``; a
    dispenser's serve changes no ``on`` and moves nothing that stays moved.

    :raises DomainError: when no predicate is declared a place where things stand (no ``pc:obstacleFor``
        in the ontology): what a step moves cannot be read then.
    """
    stands = {q for qs in obstacle_predicates(kb).values() for q in qs}
    if not stands:
        raise DomainError("no predicate says where things stand (none is named by pc:obstacleFor): "
                          "which objects a plan step moves cannot be read from its action's effects")
    out: list[str] = []
    for step in steps:
        action = task.action(step.template)
        binding = dict(zip(action.variables, step.args))
        for atom in (*action.add_effects, *action.del_effects):
            if atom.pred in stands and atom.args:
                x = binding.get(atom.args[0], atom.args[0])
                if x not in out:
                    out.append(x)
    return tuple(out)


def _fits(kb: KnowledgeBase, have: str, want: str) -> bool:
    """Whether an argument of type ``have`` may stand where ``want`` is expected (unknown types: yes)."""
    if have == want or have not in kb.classes or want not in kb.classes:
        return True
    return kb.is_subclass(have, want)


def obstacle_guards(kb: KnowledgeBase, actions: list[Action], facts: list[tuple[str, ...]],
                    preds: dict[str, Predicate]
                    ) -> tuple[list[Action], list[Predicate], set[Atom], dict[str, tuple[str, int]]]:
    """Compile the active obstacle facts into guards, clearing and freeing variants (see the module docstring).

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
                    Predicate(f"{p}-by", (("?x", tx), ("?t", tt))),
                    Predicate(f"{p}-returns", (("?x", tx), ("?t", tt)))]
        mine = [f for f in facts if f[0] == p]
        count = Counter(f[1] for f in mine)
        for _, x, o, t in mine:
            stands = [f[2] for f in facts if f[0] == q and len(f) == 3 and f[1] == x]
            s = stands[0] if len(stands) == 1 else t
            init |= {Atom(f"{p}-pending", (o, t)), Atom(f"{p}-by", (x, t)), Atom(f"{p}-by", (x, s))}
            if count[x] == 1:
                init.add(Atom(f"{p}-returns", (x, s)))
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
        types = dict(act.params)
        for p, q in rules:
            (_, tx), (_, to), (_, tt) = preds[p].params
            ts = preds[q].params[1][1]
            for atom in dict.fromkeys(e for e in act.add_effects if e.pred == q):
                obj = atom.args[0]
                # clearing: ?a was in someone's way and is put down elsewhere; freeing: ?a was in the way
                # of an obstacle, and now that it is down, the obstacle may go back
                clearing = (f"clearing-{p}", ((EXTRA, to), (FROM, tt)), [Atom(p, (obj, EXTRA, FROM))],
                            [Not(Atom(f"{p}-pending", (EXTRA, FROM)))], _fits(kb, types.get(obj, tx), tx))
                freeing = (f"freeing-{p}", ((OBSTACLE, tx), (OBSTACLE_AT, ts), (FREED_AT, tt)),
                           [Atom(p, (OBSTACLE, obj, FREED_AT)), Atom(f"{p}-returns", (OBSTACLE, OBSTACLE_AT))],
                           [Not(Atom(f"{p}-by", (OBSTACLE, OBSTACLE_AT))), Not(Atom(f"{p}-by", (OBSTACLE, FREED_AT)))],
                           _fits(kb, types.get(obj, to), to))
                usable = [e for e in (clearing, freeing) if e[4]]  # arguments that can be those of a fact
                for combo in (*([e] for e in usable), *([usable] if len(usable) == 2 else [])):
                    name = "-".join((act.name, *(e[0] for e in combo)))
                    if name in variants:  # one variant per action, kind and obstacle predicate
                        continue
                    params = tuple(x for e in combo for x in e[1])
                    clash = [v for v, _ in params if v in act.variables]
                    if clash:
                        raise DomainError(f"action {act.name} already has a parameter {clash[0]}")
                    pre = And(*act.precondition.parts, *(x for e in combo for x in e[2]))
                    eff = And(*act.effect.parts, *(x for e in combo for x in e[3]))
                    out.append(Action(name, (*act.params, *params), pre, eff))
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
          alternatives: tuple[tuple[str, str], ...], in_the_way: tuple[str, ...],
          moved: tuple[str, ...] = ()) -> Obstacle | None:
    """The movable object to blame for a failed step, or ``None`` (then ``unreachable`` is written).

    Counted over the step's failed alternatives: each alternative's colliding obstacle
    (``alternatives``: ``(attempt, obstacle)`` with ``""`` for no obstacle), plus the objects the
    body found in the way before any alternative (``in_the_way``: what covers a surface with no
    free spot, one hit each). Only movable objects count (:func:`movable`; never the step's own
    object, its support, the table or a manipulator), and none the plan moved before the failed step
    (``moved``: held in a hand or put elsewhere in the simulation, it is not where the world graph has
    it, and a fact about it, fingerprinted with the world's pose, would be false). The one with the
    most hits is blamed, ties broken by name. Static obstacles (a cubby, walls) are never blamed here: for them
    ``(unreachable ?o ?m)`` sends the planner to the other arm.
    """
    exclude = (obj, support, *args, *moved)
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
                     obj: str, in_the_way: tuple[str, ...], moved: tuple[str, ...] = ()) -> FailureRecord | None:
    """The obstacle fact to write for a failed step instead of ``record`` (``unreachable``), or ``None``.

    The step's support is the ``?t`` of the atom ``(Q ?o ?t)`` of an obstacle predicate's ``Q``
    that the step's action needs, makes or undoes for ``obj`` (a pick's ``(on ?o ?t)``); the
    obstacle is chosen by :func:`blame` from the colliding obstacles of the step's tried
    alternatives (``record.tried``) and ``in_the_way``, never one of ``moved`` (the objects the
    plan's earlier steps acted on). The fact's reason is the original one, with the blamed obstacle.
    """
    binding = dict(zip(action.variables, args))
    for pred, qs in sorted(obstacle_predicates(kb).items()):
        for atom in (*action.precondition.positive, *action.add_effects, *action.del_effects):
            if atom.pred not in qs or len(atom.args) != 2 or binding.get(atom.args[0]) != obj:
                continue
            support = binding.get(atom.args[1], atom.args[1])
            hits = tuple((t.attempt, t.reason.obstacle) for t in record.tried
                         if t.reason is not None and t.reason.kind == "collision")
            found = blame(kb, obj=obj, support=support, args=args, alternatives=hits, in_the_way=in_the_way,
                          moved=moved)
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
                                   (("hits", float(found.hits)),), r.blocker)
            return obstacle_record(pred, found, obj, support, record, reason)
    return None


def placed_in_the_way(record: FailureRecord, moved: tuple[str, ...]) -> tuple[str, ...]:
    """The objects the plan moved that every alternative of the failed step collided with, or ``()``.

    Non-empty when each alternative ``record`` tried failed on a collision with one of ``moved`` (the objects
    the plan's earlier steps acted on): the failure then depends on where the plan put them, which the world
    graph does not have (it still has them where they were), so ``(unreachable ?o ?m)`` fingerprinted with the
    world's poses would say something false about the world (the target on ``blocked``, whose every placement
    on the tray hit the blocker the plan had just put there).
    """
    hit = [t.reason.obstacle if t.reason is not None and t.reason.kind == "collision" else "" for t in record.tried]
    if not hit or not all(x in moved for x in hit):
        return ()
    return tuple(dict.fromkeys(hit))
