"""Simulating an alternative on a mobile robot: where it stands first, else at sampled base poses.

:func:`simulate` is the engine's one call for an alternative's operations. A
robot whose base stands still simulates them where it is
(:meth:`grounding.robot.Robot.simulate`, unchanged). A mobile one does the
same first; when that fails, it takes the alternative's first ``plan_to``
target (the tool frame's world goal, resolved in the current state) and tries
base poses around it (:func:`grounding.base.stance.stances`), nearest first:

1. the travel pose: every arm not at home is parked there (``pc:home``;
   its planned motion is a ``park`` like any other);
2. the robot in its travel pose at the candidate must be collision-free;
3. the alternative's operations must work from there (the same
   simulation, filter-first, as without a base);
4. the base path from where it stands to the candidate is planned by the
   arms' own work-bounded OMPL RRT-Connect (:meth:`grounding.sim.MotionPlanner.plan`)
   in the base's joint space x, y, yaw (yaw within ±2π, so no wrap-around),
   every state checked with the whole robot and what it holds against the
   scene, padded by 1 cm, shortcut and post-checked unpadded.

The first candidate that passes all four is the alternative's grounding:
its segments are the parks, the base path (a ``path`` segment of the
manipulator ``base``, ``op`` ``move_base``) and the operations'. When none
passes, the failure is a ``no_stance`` reason (family ``out_of_reach``) whose
``value`` is the number of base poses tried, ``status`` the commonest way
they failed and ``detail`` every one of them with how it failed — unless the
alternative failed on a collision where the robot stands: that failure
stays, since it names what is in the way (a blocker the planner may move
first), and the base poses tried go into the attempt's parameters
(``stances``: ``tried``, ``status``, ``poses`` as x, y, yaw in degrees and
outcome) either way.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import replace
from typing import Any, Sequence

import numpy as np

from kb.pose import Pose
from kb.robots import MOBILE_BASE

from ..ops import Op, Target
from ..reasons import Reason
from ..robot import Robot, Simulation
from ..simstate import OpContext, Segment, SimState
from .stance import StanceSettings, stances

__all__ = ["simulate"]


def simulate(robot: Robot, state: SimState, ops: Sequence[Op], *, rng: np.random.Generator, grasp: str = "",
             removes: Sequence[str] = (), settings: StanceSettings = StanceSettings()
             ) -> tuple[Simulation, dict[str, Any]]:
    """Simulate ``ops`` (see the module docstring); the outcome and what to add to the attempt's parameters
    (``base``: the base pose stood at, x, y in metres and yaw in degrees; ``stance``: its rank; on a failure
    after base poses were tried, ``stances``)."""
    first = robot.simulate(state, ops, rng=rng, grasp=grasp, removes=removes)
    if first.ok or not robot.model.mobile:
        return first, {}
    goal = _first_goal(robot, state, ops)
    if goal is None:
        return first, {}
    arm, obj, tool = goal
    here = tuple(float(v) for v in robot.arm_q(state, MOBILE_BASE))
    travel, parks = _travel(robot, state)
    seed = int(rng.integers(2**62))
    t0 = time.perf_counter()
    with robot.stats.timing("base_placement"):
        every = stances(robot.model, arm, tool, (here[0], here[1], here[2]), np.random.default_rng(seed), settings,
                        every=True)
        allow = robot.allowed(travel, (MOBILE_BASE,))
        free = [robot.check(robot.with_arm(travel, MOBILE_BASE, np.asarray(p)), allow).ok for p in every]
    # sampling and checking the base poses, their collision checks included (the timing above excludes them)
    robot.stats.record_work("base_placement", "free" if any(free) else "none_free", len(every),
                            time.perf_counter() - t0)
    # the collision-free poses first (nearest first), then the others: a pose in the table is not worth a try
    cands = ([p for p, ok in zip(every, free) if ok] + [p for p, ok in zip(every, free) if not ok])[:settings.tries]
    tried: list[tuple[tuple[float, float, float], str]] = []
    blocked: Simulation | None = None  # the first base pose's failure on a collision with an object
    for k, pose in enumerate(cands):
        if not free[every.index(pose)]:
            tried.append((pose, "collision"))
            continue
        at = robot.with_arm(travel, MOBILE_BASE, np.asarray(pose))
        sim = robot.simulate(at, ops, rng=np.random.default_rng([seed, k]), grasp=grasp, removes=removes)
        if not sim.ok:
            tried.append((pose, sim.why.family if sim.why is not None else "other"))
            if blocked is None and sim.why is not None and sim.why.family == "collision" and sim.why.pair:
                blocked = sim
            continue
        drive = _drive(robot, state, parks, pose, np.random.default_rng([seed, k, 1]))
        if isinstance(drive, Reason):
            tried.append((pose, drive.family))
            continue
        extra = {"base": [round(pose[0], 4), round(pose[1], 4), round(float(np.degrees(pose[2])), 2)],
                 "stance": k + 1}
        return replace(sim, segments=drive + sim.segments, parked=sorted({*sim.parked, *parks})), extra
    kinds = Counter(kind for _, kind in tried)
    status = kinds.most_common(1)[0][0] if kinds else ""
    listed = "; ".join(f"({p[0]:.2f}, {p[1]:.2f}, {np.degrees(p[2]):.0f} deg) {kind}" for p, kind in tried)
    record = {"stances": {"tried": len(tried), "status": status,
                          "poses": [[round(p[0], 4), round(p[1], 4), round(float(np.degrees(p[2])), 2), kind]
                                    for p, kind in tried]}}
    if first.why is not None and first.why.family == "collision":  # what is in the way where it stands: that
        return first, record  # names the obstacle (a symbolic remedy may move it), and stays the failure
    if blocked is not None:  # out of reach here, and where it could reach, an object is in the way: that names it
        return replace(blocked, state=state, segments=(), before=state), record
    why = Reason("no_stance", arm=arm, obj=obj, target=tool.p, value=float(len(tried)), status=status,
                 detail=listed)
    return Simulation(False, state, (), why.text(), f"move_base({arm}, {obj})", 0, arm, obj, "", why, (),
                      state), record


def _first_goal(robot: Robot, state: SimState, ops: Sequence[Op]) -> tuple[str, str, Pose] | None:
    """The arm, object and tool-frame world goal of the first ``plan_to`` whose goal resolves in ``state``."""
    for op in ops:
        if op.name != "plan_to" or not op.manipulators or not isinstance(op.args[0], Target):
            continue
        target: Target = op.args[0]
        goal, _ = robot.tool_goal(state, op.manipulators[0], target)
        if goal is not None:
            return op.manipulators[0], target.moving or target.ref or "", goal
    return None


def _travel(robot: Robot, state: SimState) -> tuple[SimState, list[str]]:
    """``state`` with every parkable arm at home (the travel pose), and those arms."""
    parks = [a for a in robot.model.arms if robot._parkable(state, a)]
    travel = state
    for a in parks:
        travel = robot.with_arm(travel, a, np.asarray(robot.model.arm(a).home, dtype=float))
    return travel, parks


def _drive(robot: Robot, state: SimState, parks: Sequence[str], pose: tuple[float, float, float],
           rng: np.random.Generator) -> tuple[Segment, ...] | Reason:
    """The planned motions from ``state``: the ``parks`` arms home, then the base to ``pose``; or why not."""
    segments: list[Segment] = []
    s = state
    for a in parks:
        out = robot.park(s, a, OpContext(rng, False))
        if not out.ok:
            assert out.why is not None
            return out.why
        s = out.state
        segments.extend(replace(seg, op="park") for seg in out.segments)
    robot.apply(s)
    allow = robot.allowed(s, (MOBILE_BASE,))
    with robot.stats.timing("base_motion"):
        res = robot.planner.plan(robot.scene, MOBILE_BASE, np.asarray(pose), start_q=robot.arm_q(s, MOBILE_BASE),
                                 seed=int(rng.integers(1, 2**31 - 1)), allow=allow,
                                 attachments=robot.attachments(s))
    if res.checks:
        robot.stats.record_work("base_motion", res.status.value, res.checks, res.seconds)
    if not res.ok:
        target = robot.tcp(s, robot.model.arms[0])
        return robot._motion_reason(res, MOBILE_BASE, target)
    moved = robot._moved(s, {MOBILE_BASE: res.path})
    return tuple(segments) + tuple(replace(seg, op="move_base") for seg in moved.segments)
