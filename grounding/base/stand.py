"""Where a mobile robot stands for an alternative: where it is first, then base poses, each tried as an alternative.

:class:`Stances` is what the engine simulates of each alternative a template
body yields (a grasp, a placement sample). Its first stance is where the
robot stands: :meth:`grounding.robot.Robot.simulate`, unchanged, so a robot
whose base stands still has that one stance and nothing else. A mobile one
has more: the alternative's first ``plan_to`` target (the tool frame's world
goal, resolved in the state before the step) ringed by base poses
(:func:`grounding.base.stance.stances`), the collision-free ones first,
nearest first, then the others, at most ``StanceSettings.tries``. Each base
pose is a stance of its own, an attempt in the attempt tree that the engine
tries and backtracks over like the body's alternatives:

1. the travel pose: every parkable arm (:meth:`grounding.robot.Robot.parkable`)
   is at home there (``pc:home``); a base pose where the robot in its travel
   pose collides fails as such (``collision``, the pair), without simulating;
2. the alternative's operations must work from there (the same simulation,
   filter-first, as without a base);
3. the arms are parked (planned motions, ``op`` ``park``) and the base path
   from where it stands to the pose is planned by the arms' own work-bounded
   OMPL RRT-Connect (:meth:`grounding.planning.PlanningScene.move_joints`) in
   the base's joint space x, y, yaw (yaw within ±2π, so no wrap-around), every
   state checked with the whole robot and what it holds against the scene.

A stance that passes is a grounding of the alternative: its segments are the
parks, the base path (a ``path`` segment of the manipulator ``base``, ``op``
``move_base``) and the operations'; its attempt's parameters say where
(``base``: x, y in metres and yaw in degrees; ``stance``: its rank).

When every stance failed, :meth:`Stances.failure` is the alternative's one
failure, what failure facts are derived from: a ``no_stance`` reason (family
``out_of_reach``) whose ``value`` is the number of base poses tried,
``status`` the commonest way they failed and ``detail`` every one of them —
unless the alternative failed on a collision where the robot stands (that
failure stays: it names what is in the way, a blocker the planner may move
first), or at a free base pose on a collision with an object (the first such
pose's failure: it names the object in the way where the arm reaches).
:meth:`Stances.record` lists the base poses tried, as data.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, replace
from typing import Any, Callable, Sequence

import numpy as np

from kb.pose import Pose
from kb.robots import MOBILE_BASE

from ..ops import Op, Target
from ..reasons import Reason
from ..robot import Robot, Simulation
from ..sim import CollisionResult
from ..simstate import OpContext, Segment, SimState
from .stance import StanceSettings, stances

__all__ = ["Stance", "Stances", "base_params"]

BasePose = tuple[float, float, float]


def base_params(pose: BasePose) -> list[float]:
    """A base pose as an attempt's parameters and the trace show it: x, y in metres, yaw in degrees."""
    return [round(pose[0], 4), round(pose[1], 4), round(float(np.degrees(pose[2])), 2)]


@dataclass(frozen=True, eq=False)
class Stance:
    """One stance of an alternative, simulated.

    :param sim: its outcome (for a base pose that failed: from the state before the step, nothing planned).
    :param rank: 0 where the robot stands, k for the k-th base pose tried.
    :param pose: the base pose (x, y, yaw in radians); ``None`` where the robot stands.
    """

    sim: Simulation
    rank: int = 0
    pose: BasePose | None = None

    @property
    def params(self) -> dict[str, Any]:
        """What the attempt's parameters add: ``base`` and ``stance`` at a base pose, nothing where it stands."""
        return {} if self.pose is None else {"base": base_params(self.pose), "stance": self.rank}


@dataclass(frozen=True)
class _Candidate:
    pose: BasePose
    hit: CollisionResult  # the robot in its travel pose there


class Stances:
    """The stances of one alternative (see the module docstring), simulated one per :meth:`next`.

    :param rng: the alternative's generator: where the robot stands uses it as :meth:`Robot.simulate` does, then
        it draws the seed of the base poses' ring offset, simulations and drives.
    :param first: where it stands, when that is known already (an earlier failure on the same geometry taken
        over, :mod:`grounding.repeats`): not simulated again.
    """

    def __init__(self, robot: Robot, state: SimState, ops: Sequence[Op], *, rng: np.random.Generator,
                 grasp: str = "", removes: Sequence[str] = (), settings: StanceSettings = StanceSettings(),
                 first: Simulation | None = None, ahead: Callable[[SimState], bool] | None = None) -> None:
        self.robot, self.state, self.ops = robot, state, tuple(ops)
        self._ahead = ahead  # where it stands: the look-ahead before its motions (grounding.lookahead)
        self.grasp, self.removes, self.settings = grasp, tuple(removes), settings
        self._rng = rng
        #: where it stands, known already (a failure taken over, :mod:`grounding.repeats`): not simulated again
        self._known = first
        self._first: Simulation | None = None
        self._cands: list[_Candidate] | None = None  # computed when a base pose is first needed
        self._next = 0
        self._seed = 0
        self._goal: tuple[str, str, Pose] | None = None
        self._travel: SimState = state
        self._parks: list[str] = []
        #: the base poses tried so far, each with how it failed (a reason's family) or ``ok``
        self.tried: list[tuple[BasePose, str]] = []
        self._blocked: Simulation | None = None  # the first free base pose's failure on a collision with an object
        #: whether a stance has worked (then the alternative is no failure, whatever its later stances do)
        self.worked = False

    def more(self) -> bool:
        """Whether a stance is left to try."""
        if self._first is None:
            return True
        if not self.robot.model.mobile:
            return False
        self._prepare()
        assert self._cands is not None
        return self._next < len(self._cands)

    def next(self) -> Stance:
        """Simulate the next stance (where it stands first); call only while :meth:`more`."""
        if self._first is None:
            self._first = self._known or self.robot.simulate(self.state, self.ops, rng=self._rng, grasp=self.grasp,
                                                             removes=self.removes, ahead=self._ahead)
            self.worked = self._first.ok
            return Stance(self._first)
        self._prepare()
        assert self._cands is not None and self._goal is not None
        k = self._next
        self._next += 1
        cand, robot = self._cands[k], self.robot
        arm, obj, tool = self._goal
        if not cand.hit.ok:  # the robot in its travel pose stands in something there: not worth simulating
            robot.apply(robot.with_arm(self._travel, MOBILE_BASE, np.asarray(cand.pose)))  # for the pair's order
            why = replace(robot.collision(cand.hit, "goal", arm=MOBILE_BASE, target=tool.p), obj=obj)
            return self._failed(k, cand.pose, self._failure(why, f"move_base({arm}, {obj})"))
        at = robot.with_arm(self._travel, MOBILE_BASE, np.asarray(cand.pose))
        sim = robot.simulate(at, self.ops, rng=np.random.default_rng([self._seed, k]), grasp=self.grasp,
                             removes=self.removes)
        if not sim.ok:
            if self._blocked is None and sim.why is not None and sim.why.family == "collision" and sim.why.pair:
                self._blocked = replace(sim, state=self.state, segments=(), before=self.state)
            return self._failed(k, cand.pose, replace(sim, state=self.state, segments=(), before=self.state))
        drive = _drive(robot, self.state, self._parks, cand.pose, np.random.default_rng([self._seed, k, 1]))
        if isinstance(drive, Reason):
            return self._failed(k, cand.pose, self._failure(drive, f"move_base({arm}, {obj})"))
        self.tried.append((cand.pose, "ok"))
        self.worked = True
        done = replace(sim, segments=drive + sim.segments, parked=sorted({*sim.parked, *self._parks}))
        return Stance(done, k + 1, cand.pose)

    def failure(self) -> Simulation:
        """The alternative's failure once every stance failed (the module docstring says which)."""
        first = self._first
        assert first is not None and not first.ok
        if self._cands is None or self._goal is None:  # no base pose to try: where it stands is all
            return first
        if first.why is not None and first.why.family == "collision":  # what is in the way where it stands
            return first
        if self._blocked is not None:  # out of reach here, and where it could reach an object is in the way
            return self._blocked
        arm, obj, tool = self._goal
        status = self.status()
        listed = "; ".join(f"({p[0]:.2f}, {p[1]:.2f}, {np.degrees(p[2]):.0f} deg) {kind}" for p, kind in self.tried)
        why = Reason("no_stance", arm=arm, obj=obj, target=tool.p, value=float(len(self.tried)), status=status,
                     detail=listed)
        return self._failure(why, f"move_base({arm}, {obj})")

    def status(self) -> str:
        """The commonest way the base poses tried failed (``""`` if none was tried)."""
        kinds = Counter(kind for _, kind in self.tried if kind != "ok")
        return kinds.most_common(1)[0][0] if kinds else ""

    def record(self, ids: Sequence[str] = ()) -> dict[str, Any]:
        """The base poses tried, as data: ``tried``, ``status`` and ``poses`` (x, y, yaw in degrees, outcome and,
        given ``ids`` in order, the attempt that tried it); empty before any base pose was sampled."""
        if self._cands is None:
            return {}
        poses = [[*base_params(p), kind, *ids[k:k + 1]] for k, (p, kind) in enumerate(self.tried)]
        return {"tried": len(self.tried), "status": self.status(), "poses": poses}

    # -- internals ------------------------------------------------------------------------------------
    def _failed(self, k: int, pose: BasePose, sim: Simulation) -> Stance:
        self.tried.append((pose, sim.why.family if sim.why is not None else "other"))
        return Stance(sim, k + 1, pose)

    def _failure(self, why: Reason, op: str) -> Simulation:
        return Simulation(False, self.state, (), why.text(), op, 0, why.arm, why.obj, "", why, (), self.state)

    def _prepare(self) -> None:
        """Sample the base poses around the first target and check the robot in its travel pose at each."""
        if self._cands is not None:
            return
        self._cands = []
        robot, state = self.robot, self.state
        self._goal = _first_goal(robot, state, self.ops)
        if self._goal is None:
            return
        arm, _, tool = self._goal
        here = tuple(float(v) for v in robot.arm_q(state, MOBILE_BASE))
        self._travel, self._parks = _travel(robot, state)
        self._seed = int(self._rng.integers(2**62))
        t0 = time.perf_counter()
        # the timer's own time is the sampling's: the collision checks inside it count as collision time
        # (Stats timers are exclusive); the work record's seconds are the whole, checks included
        with robot.stats.timing("base_placement"):
            rings = [stances(robot.model, arm, tool, (here[0], here[1], here[2]), np.random.default_rng(self._seed),
                             replace(self.settings, rings=radii), every=True)
                     for radii in (self.settings.rings, self.settings.outer)]
            allow = robot.allowed(self._travel, (MOBILE_BASE,))
            near, far = ([_Candidate(p, robot.check(robot.with_arm(self._travel, MOBILE_BASE, np.asarray(p)), allow))
                          for p in poses] for poses in rings)
        robot.stats.record_work("base_placement", "free" if any(c.hit.ok for c in near + far) else "none_free",
                                len(near) + len(far), time.perf_counter() - t0)
        # the collision-free poses first (nearest first; the outer rings' after the others'), then those in
        # collision: a pose in the table is not worth a simulation
        free = [c for c in near if c.hit.ok] + [c for c in far if c.hit.ok]
        self._cands = (free + [c for c in near if not c.hit.ok])[:self.settings.tries]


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
    parks = [a for a in robot.model.arms if robot.parkable(state, a)]
    travel = state
    for a in parks:
        travel = robot.with_arm(travel, a, np.asarray(robot.model.arm(a).home, dtype=float))
    return travel, parks


def _drive(robot: Robot, state: SimState, parks: Sequence[str], pose: BasePose,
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
    allow = robot.allowed(s, (MOBILE_BASE,))
    moved = robot.move_joints(s, MOBILE_BASE, np.asarray(pose), rng, allow=allow,
                              goal=robot.tcp(s, robot.model.arms[0]), kind="base_motion")
    if not moved.ok:
        assert moved.why is not None
        return moved.why
    return tuple(segments) + tuple(replace(seg, op="move_base") for seg in moved.segments)
