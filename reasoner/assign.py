"""Choose which arm does what, among plans that differ only in that.

Symbolic planners break ties between manipulators arbitrarily (Fast Downward
takes ``left_arm`` for the paper's pick-and-place, pyperplan ``right_arm``).
Both plans are valid; the geometry decides which one has a chance. This
module renames the manipulators of a found plan by the permutation that keeps
it valid and puts each manipulator nearest to the objects it works with (the
objects sharing an atom with it in the step's header, or else the step's own
object): a deterministic, reach-based preference, checked by re-validating.
"""

from __future__ import annotations

import itertools
import math
from typing import Sequence

from kb import KnowledgeBase

from .domain import MANIPULATOR, Task
from .pddl import validate_plan

Steps = Sequence[tuple[str, Sequence[str]]]


def _shoulders(kb: KnowledgeBase) -> dict[str, tuple[float, float, float]]:
    """World positions of the manipulators' mounts (``pc:shoulder`` in the robot's base frame)."""
    robot = kb.world.robot()
    if robot is None:
        return {}
    desc = kb.robot(robot)
    base = kb.world.robot_base() or desc.base
    return {a.name: tuple(float(v) for v in base.apply(a.shoulder)) for a in desc.arms  # type: ignore[misc]
            if a.shoulder is not None}


def _cost(kb: KnowledgeBase, task: Task, steps: Steps, shoulders: dict[str, tuple[float, float, float]]) -> float:
    total = 0.0
    for name, args in steps:
        action = task.domain.action_map[name]
        binding = dict(zip(action.variables, args))
        ptypes = dict(action.params)
        for var, typ in action.params:
            if not kb.is_subclass(typ, MANIPULATOR) or binding[var] not in shoulders:
                continue
            partners = {binding[a] for atom in (*action.precondition.atoms(), *action.effect.atoms())
                        if var in atom.args for a in atom.args
                        if a != var and not kb.is_subclass(ptypes[a], MANIPULATOR)}
            if not partners:
                partners = {args[0]}
            for obj in sorted(partners):
                if kb.world.has(obj) and kb.world.has_pose(obj):
                    total += math.dist(kb.world.pose(obj).p, shoulders[binding[var]])
    return total


def assign_manipulators(kb: KnowledgeBase, task: Task, steps: Steps) -> list[tuple[str, tuple[str, ...]]]:
    """The plan with its manipulators renamed for the best reach (the plan itself if none is better)."""
    plan = [(a, tuple(args)) for a, args in steps]
    shoulders = _shoulders(kb)
    manips = sorted(o for o, t in task.problem.objects if t in kb.classes and kb.is_subclass(t, MANIPULATOR))
    if len(manips) < 2 or len(manips) > 4 or not shoulders:
        return plan
    best, best_cost = plan, _cost(kb, task, plan, shoulders)
    for perm in itertools.permutations(manips):
        rename = dict(zip(manips, perm))
        cand = [(a, tuple(rename.get(x, x) for x in args)) for a, args in plan]
        if cand == plan:
            continue
        ok, _ = validate_plan(task.domain, task.problem, cand)
        if not ok:
            continue
        c = _cost(kb, task, cand, shoulders)
        if c < best_cost - 1e-9:
            best, best_cost = cand, c
    return best
