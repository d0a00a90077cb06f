"""Recovery from a deviation seen in execution: write what was observed into the world graph.

When execution monitoring (:mod:`grounding.monitor`) stops a plan after step *k*,
the world graph is brought to what the physics shows:

* the symbolic effects of the steps that were completed (by the domain's
  action semantics, as for a successful plan);
* every movable object's pose from the physics (:meth:`kb.World.set_pose`);
* for every movable object, the facts the physics shows (the one place where
  physics is mapped to predicates): held by an arm — ``(bound o m)`` and not
  ``(free m)``; standing on a support — ``(on o s)`` for the highest support
  area under it, and no other ``on``; an arm that holds nothing — ``(free m)``.

Then the run plans again and grounds from the observed state (the robot's
joints where they are). :func:`observe_into_world` returns what it changed, for
the trace.
"""

from __future__ import annotations

from typing import Any, Sequence

from grounding import Observation
from kb import KnowledgeBase

from .pddl import apply_step
from .solve import PlanOutcome

__all__ = ["observe_into_world"]

#: the predicates physics observations map to (declared in ontology/families.ttl)
ON, BOUND, FREE = "on", "bound", "free"


def observe_into_world(kb: KnowledgeBase, outcome: PlanOutcome, completed: int, obs: Observation,
                       arms: Sequence[str]) -> list[dict[str, Any]]:
    """Apply the first ``completed`` steps' symbolic effects, then the observation (module docstring).

    :returns: the fact changes, each ``{"fact": "(on o s)", "change": "asserted" | "retracted"}``.
    """
    world = kb.world
    task = outcome.task
    init = task.problem.init
    state = init
    for s in outcome.steps[:completed]:
        state = apply_step(task.domain, state, (s.template, s.args))
    sigs = world.signatures()
    for atom in sorted(init - state, key=str):
        if atom.pred in sigs and len(atom.args) <= 2:
            world.retract_fact(atom.pred, *atom.args)
    for atom in sorted(state - init, key=str):
        if atom.pred in sigs and len(atom.args) <= 2:
            world.assert_fact(atom.pred, *atom.args)
    changes: list[dict[str, Any]] = []

    def put(pred: str, args: tuple[str, ...], true: bool) -> None:
        if world.holds(pred, *args) == true:
            return
        (world.assert_fact if true else world.retract_fact)(pred, *args)
        changes.append({"fact": "(" + " ".join((pred, *args)) + ")", "change": "asserted" if true else "retracted"})

    holder = {o: a for a, o in obs.held.items()}
    for name, pose in sorted(obs.poses.items()):
        if not world.has(name) or not kb.is_movable(name):
            continue
        world.set_pose(name, pose)
        now = obs.supports.get(name)
        for f in world.facts(ON):
            if f[1] == name and (name in holder or f[2] != now):
                put(ON, (f[1], f[2]), False)
        for a in arms:
            put(BOUND, (name, a), holder.get(name) == a)
        if name not in holder and now is not None:
            put(ON, (name, now), True)
    for a in arms:
        put(FREE, (a,), a not in obs.held)
    world.refresh_failures()
    return changes
