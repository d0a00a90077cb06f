"""Choose which arm does what, among plans that differ only in that.

Symbolic planners break ties between manipulators arbitrarily (Fast Downward
takes ``left_arm`` for the paper's pick-and-place, pyperplan ``right_arm``).
Both plans are valid; the geometry decides which one has a chance. This
module renames the manipulators of a found plan by the permutation that keeps
it valid and puts each manipulator nearest to the objects it works with (the
objects sharing an atom with it in the step's header, or else the step's own
object): a deterministic, reach-based preference, checked by re-validating.

:func:`hold_briefly` also moves each step that *takes* a manipulator (its
action deletes an atom of manipulators only, ``(free ?m)``) as late as the plan
stays valid. Planners order independent steps arbitrarily, and pyperplan often
takes an object with one hand long before it is needed (the non-monotonic
problem's blocker, picked again right after it was parked); that hand then
waits with the object lifted where it took it, in the way of the other arm
(``docs/tamp.md``). Taking it just before the step that needs it is the same
plan in another order, checked by re-validating. After that, holds that no
longer overlap may each be done by another manipulator: :func:`reassign_holds`
gives each hold (from the step that takes a manipulator to the one that frees
it) the manipulator nearest its objects, by the same cost and re-validation.
With one hand doing a whole sequence the other stays where it is, out of the way.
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
    """World positions of the manipulators' mounts (derived from the URDF in the robot's base frame,
    :func:`kb.urdf.shoulder`: a light XML reading, cached, no simulator)."""
    robot = kb.world.robot()
    if robot is None:
        return {}
    desc = kb.robot(robot)
    base = kb.world.robot_base() or desc.base
    return {a.name: tuple(float(v) for v in base.apply(a.shoulder)) for a in desc.arms  # type: ignore[misc]
            if a.shoulder is not None}


def _takes(kb: KnowledgeBase, task: Task, step: tuple[str, Sequence[str]]) -> bool:
    """Whether the step makes one of its manipulators busy: it deletes an atom of manipulator parameters only."""
    action = task.action(step[0])
    manips = {v for v, typ in action.params if typ in kb.classes and kb.is_subclass(typ, MANIPULATOR)}
    return any(a.args and set(a.args) <= manips for a in action.del_effects)


def hold_briefly(kb: KnowledgeBase, task: Task, steps: Steps) -> list[tuple[str, tuple[str, ...]]]:
    """The plan with each step that takes a manipulator moved as late as it stays valid (module docstring).

    Steps are visited from the last to the first; each one that takes a manipulator moves to the latest
    position where the whole plan still validates. Deterministic; the plan itself if nothing moves.
    """
    plan = [(a, tuple(args)) for a, args in steps]
    for i in reversed(range(len(plan))):
        if not _takes(kb, task, plan[i]):
            continue
        for j in range(len(plan) - 1, i, -1):
            cand = plan[:i] + plan[i + 1:j + 1] + [plan[i]] + plan[j + 1:]
            if validate_plan(task.domain, task.problem, cand)[0]:
                plan = cand
                break
    return plan


def _frees(kb: KnowledgeBase, task: Task, step: tuple[str, Sequence[str]], m: str) -> bool:
    """Whether the step gives manipulator ``m`` back: it adds an atom of manipulators only, ``m`` among them."""
    action = task.action(step[0])
    binding = dict(zip(action.variables, step[1]))
    manips = {v for v, typ in action.params if typ in kb.classes and kb.is_subclass(typ, MANIPULATOR)}
    return any(a.args and set(a.args) <= manips and m in {binding.get(x) for x in a.args} for a in action.add_effects)


def reassign_holds(kb: KnowledgeBase, task: Task, steps: Steps) -> list[tuple[str, tuple[str, ...]]]:
    """Each hold given the manipulator nearest its objects where the plan stays valid (module docstring).

    A hold is the steps from one that takes a manipulator to the first later one that frees it; its
    manipulator is renamed in those steps only. Holds are visited first to last; a renaming is kept
    when the plan validates and the reach cost drops. Deterministic.
    """
    plan = [(a, tuple(args)) for a, args in steps]
    shoulders = _shoulders(kb)
    manips = sorted(o for o, t in task.problem.objects if t in kb.classes and kb.is_subclass(t, MANIPULATOR))
    if len(manips) < 2 or not shoulders:
        return plan
    for i in range(len(plan)):
        if not _takes(kb, task, plan[i]):
            continue
        action = task.action(plan[i][0])
        binding = dict(zip(action.variables, plan[i][1]))
        held = [binding[v] for v, typ in action.params
                if typ in kb.classes and kb.is_subclass(typ, MANIPULATOR) and binding[v] in manips]
        for m in held:
            end = next((j for j in range(i + 1, len(plan)) if _frees(kb, task, plan[j], m)), len(plan) - 1)
            best, best_cost = plan, _cost(kb, task, plan, shoulders)
            for other in manips:
                if other == m:
                    continue
                swap = {m: other, other: m}
                cand = plan[:i] + [(a, tuple(swap.get(x, x) for x in args)) for a, args in plan[i:end + 1]] + \
                    plan[end + 1:]
                if not validate_plan(task.domain, task.problem, cand)[0]:
                    continue
                c = _cost(kb, task, cand, shoulders)
                if c < best_cost - 1e-9:
                    best, best_cost = cand, c
            plan = best
    return plan


def _cost(kb: KnowledgeBase, task: Task, steps: Steps, shoulders: dict[str, tuple[float, float, float]]) -> float:
    total = 0.0
    for name, args in steps:
        action = task.action(name)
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
