"""Collision-free motion for one arm (OMPL RRT-Connect, budgeted), straight Cartesian paths, two-arm follows.

:class:`MotionPlanner` keeps, per arm, a
:class:`~grounding.sim.collision.CollisionWorld` whose objects are padded by
``padding`` (1 cm), plus one unpadded world for the post-check. Each call
mirrors the scene first: object poses and joint values, held objects (attached
to their tool frames) and the current configuration of every other joint — so
the other arm is an obstacle where it stands.

Pipeline of :meth:`MotionPlanner.plan`: check start and goal in the exact
world (failures name the pair) → allow, for this call only, the pairs that
collide at start or goal merely because of the padding → RRT-Connect
(:func:`grounding.sim.rrt.rrt_connect`: OMPL's planner, every state checked
in the padded world, at most ``budget`` collision checks) → greedy
shortcutting, segments checked in the padded world every ``shortcut_step``
rad → post-check of the whole path in the exact world every ``check_step``
rad. A path that fails the post-check is replaced by the unshortened RRT path
if that passes, else planning is retried with the next seed (each attempt has
its own budget).

Determinism: a query's result depends only on the scene, the start and goal,
its ``seed`` and the settings, never on the machine's speed. The RRT is bounded
by its budget of collision checks (the work unit reported in
:attr:`MotionResult.checks`); a limit on the thread's CPU time (``safety_time``, 60 s; CPU, so a
loaded machine does not fire it) is only a safety net: when it fires the result is
:attr:`MotionStatus.SAFETY_TIMEOUT`, which callers must not read as a
geometric failure (the grounding layer aborts the run with
:class:`MotionSafetyTimeout`). OMPL's own simplifier is not used (it is
time-bounded); our shortcutting and post-check are deterministic.
"""

from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass, field
from enum import Enum
from typing import Iterable, Mapping, Sequence

import numpy as np

from kb.errors import GroundingError
from kb.pose import Pose
from kb.robots import MOBILE_BASE

from ..simstate import Settings
from .collision import Allow, CollisionResult, CollisionWorld
from .robot import JointValues, RobotModel
from .rrt import RRTStatus, ompl_seed, rrt_connect
from .scene import Attachment, SimScene

_DEFAULTS = Settings()


class MotionSafetyTimeout(GroundingError):
    """A motion query hit the CPU-time safety net: no answer, not a geometric failure.

    :param arm: the arm planned for.
    :param seconds: how long the query ran.
    :param checks: collision checks done before it stopped.
    :param limit: the safety limit (seconds).
    """

    def __init__(self, message: str, *, arm: str, seconds: float, checks: int, limit: float) -> None:
        super().__init__(message)
        self.arm = arm
        self.seconds = seconds
        self.checks = checks
        self.limit = limit


class MotionStatus(Enum):
    """Outcome of a motion query."""

    OK = "ok"
    NO_IK = "no_ik"
    START_IN_COLLISION = "start_in_collision"
    GOAL_IN_COLLISION = "goal_in_collision"
    NO_PATH = "no_path"  # the RRT spent its budget of collision checks
    COLLISION = "collision"
    SAFETY_TIMEOUT = "safety_timeout"  # the CPU-time safety net fired: no answer either way


@dataclass(frozen=True, eq=False)
class MotionResult:
    """A joint path for one or more arms, or why there is none.

    ``paths`` maps each arm to an ``(N, dof)`` array (all arms the same ``N``;
    row 0 is the start). ``collision`` is set for collision failures.
    ``checks`` is the RRT's work: collision checks over all its attempts
    (0 when no RRT ran).
    """

    status: MotionStatus
    reason: str = ""
    paths: Mapping[str, np.ndarray] = field(default_factory=dict)
    collision: CollisionResult | None = None
    seconds: float = 0.0
    checks: int = 0

    @property
    def ok(self) -> bool:
        return self.status is MotionStatus.OK

    @property
    def path(self) -> np.ndarray:
        """The path of the only arm (raises if there are several or none)."""
        if len(self.paths) != 1:
            raise GroundingError(f"motion result has paths for {sorted(self.paths)}, not exactly one arm")
        return next(iter(self.paths.values()))


def densify(path: np.ndarray, step: float) -> np.ndarray:
    """Insert states so that no joint moves more than ``step`` between rows."""
    path = np.atleast_2d(np.asarray(path, dtype=float))
    rows = [path[0]]
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(math.ceil(float(np.max(np.abs(b - a))) / step)))
        rows.extend(a + (b - a) * (k / n) for k in range(1, n + 1))
    return np.array(rows)


#: how often a straight-line step whose joints would jump more than ``max_jump`` is halved and tracked again
LINE_BISECTIONS = 4


def _halfway(a: Pose, b: Pose) -> Pose:
    """The pose halfway between ``a`` and ``b``: the midpoint, and the rotation halfway (the normalized sum of
    the quaternions, which is the spherical midpoint)."""
    qa, qb = np.asarray(a.q, dtype=float), np.asarray(b.q, dtype=float)
    if np.dot(qa, qb) < 0:
        qb = -qb
    q = qa + qb
    return Pose(tuple((np.asarray(a.p, dtype=float) + np.asarray(b.p, dtype=float)) / 2),
                tuple(q / np.linalg.norm(q)))


def track_line(robot: RobotModel, arm: str, poses: Sequence[Pose], q0: JointValues, *, max_jump: float = 0.25,
               base: Mapping[str, float] | None = None, bisections: int = LINE_BISECTIONS) -> list[np.ndarray] | None:
    """The rows of ``arm`` following tool ``poses`` from ``q0`` (``q0`` first), or ``None``.

    Each pose is solved from the previous row by :meth:`RobotModel.track` (no random restart, so the path stays
    continuous). A step that would move a joint more than ``max_jump`` rad is halved (a row for the pose halfway,
    then one for the pose) up to ``bisections`` times before it counts as a failure: where two joint axes come
    close to each other (the Panda's first and third folded close to its base) a 1 cm step can swing the pair
    by up to 1.3 rad of motion that hardly moves the tool (within 3.4 mm of the line, measured), and the halved
    steps stay within ``max_jump``. Where no step jumps, the rows are exactly one per pose, as without halving.
    """
    q = np.asarray(q0, dtype=float)
    rows = [q]
    prev: Pose | None = None

    def step(qa: np.ndarray, a: Pose | None, b: Pose, depth: int) -> list[np.ndarray] | None:
        nxt = robot.track(arm, b, qa, base=base)
        if nxt is not None and float(np.max(np.abs(nxt - qa))) <= max_jump:
            return [nxt]
        if nxt is None or depth == 0:
            return None
        a = a if a is not None else robot.fk(arm, qa, base=base)
        mid = _halfway(a, b)
        first = step(qa, a, mid, depth - 1)
        if first is None:
            return None
        rest = step(first[-1], mid, b, depth - 1)
        return None if rest is None else first + rest

    for pose in poses:
        got = step(q, prev, pose, bisections)
        if got is None:
            return None
        rows.extend(got)
        q, prev = got[-1], pose
    return rows


def linear_poses(start: Pose, goal: Pose, *, step: float = 0.01, angle_step: float = 0.05) -> list[Pose]:
    """Tool poses on the straight line (and shortest rotation) from ``start`` to ``goal``,
    at most ``step`` metres / ``angle_step`` radians apart, excluding ``start``."""
    d, ang = start.distance(goal)
    n = max(1, int(math.ceil(max(d / step, ang / angle_step))))
    p0, p1 = np.asarray(start.p), np.asarray(goal.p)
    q0, q1 = np.asarray(start.q), np.asarray(goal.q)
    if np.dot(q0, q1) < 0:
        q1 = -q1
    out = []
    for k in range(1, n + 1):
        t = k / n
        theta = math.acos(min(1.0, float(np.dot(q0, q1))))
        if theta < 1e-9:
            q = q1
        else:
            q = (math.sin((1 - t) * theta) * q0 + math.sin(t * theta) * q1) / math.sin(theta)
        out.append(Pose(tuple(p0 + (p1 - p0) * t), tuple(q)))  # type: ignore[arg-type]
    return out


class MotionPlanner:
    """Motion queries for one robot against a :class:`SimScene`.

    :param robot: the robot model.
    :param padding: obstacle growth for planning (metres).
    :param check_step: joint resolution of the exact post-check (radians).
    :param shortcut_step: joint resolution of shortcut checks in the padded world.
    :param rrt_range: RRT-Connect extension length (radians); 0 lets OMPL choose (a fifth of the
        joint space's extent, 2.8 rad for a 7-joint arm). OMPL's RRT-Connect adds nothing when an
        extension is blocked, so long extensions waste checks near obstacles; measured in collision
        checks per successful plan (paper scenes, seeds 0-5, and the hard query of
        ``test_engine_robot``, seeds 0-7): OMPL's choice median 300, max 24,795 and 37,579;
        1.0 rad max 15,644 and 22,658; 0.5 rad (the default) max 6,881 and 17,591.
    :param rrt_step: largest joint-space distance (Euclidean, radians) between two states the RRT
        checks along an edge (0.03 rad cost 2.5x the checks with the same post-check failures).
    :param budget: collision checks per RRT attempt; a query with no path found within it is ``NO_PATH``
        (default: ``Settings.motion_budget``).
    :param safety_time: CPU-time safety net per RRT attempt (seconds of the thread's CPU time); ``SAFETY_TIMEOUT`` when it fires
        (default: ``Settings.motion_safety_time``).
    :param retries: further seeds tried when a path fails the post-check.
    """

    def __init__(self, robot: RobotModel, *, padding: float = 0.01, check_step: float = 0.005,
                 shortcut_step: float = 0.02, rrt_range: float = 0.5, rrt_step: float = 0.1,
                 budget: int = _DEFAULTS.motion_budget,
                 safety_time: float = _DEFAULTS.motion_safety_time, retries: int = 2) -> None:
        if budget < 1 or safety_time <= 0 or rrt_step <= 0:
            raise GroundingError(f"motion planner needs budget >= 1, safety_time > 0 and rrt_step > 0; "
                                 f"got {budget}, {safety_time}, {rrt_step}")
        self.robot = robot
        self.padding = padding
        self.check_step = check_step
        self.shortcut_step = shortcut_step
        self.rrt_range = rrt_range
        self.rrt_step = rrt_step
        self.budget = int(budget)
        self.safety_time = float(safety_time)
        self.retries = retries
        self.padded = {arm: CollisionWorld(robot, padding=padding, move_group=arm) for arm in robot.arms}
        if robot.mobile:  # the base plans in a padded world too (which arm's: checks set every joint by name)
            self.padded[MOBILE_BASE] = self.padded[robot.arms[0]]
        self.exact = CollisionWorld(robot)

    def sync(self, scene: SimScene, attachments: Mapping[str, Attachment] | None = None) -> None:
        """Mirror ``scene`` into every world (done by each query)."""
        if scene.robot.description is not self.robot.description:
            raise GroundingError(f"planner is for robot {self.robot.name!r}, scene has {scene.robot.name!r}")
        self.exact.sync(scene, attachments=attachments)
        for w in self.padded.values():
            w.sync(scene, attachments=attachments)

    # -- checks -------------------------------------------------------------------------
    def check_path(self, paths: Mapping[str, np.ndarray], *, allow: Iterable[Allow] = (),
                   world: CollisionWorld | None = None, step: float | None = None) -> CollisionResult | None:
        """First collision along joint paths (arms moving together), densified at ``step``; ``None`` if free."""
        w = world or self.exact
        arms = list(paths)
        stacked = np.hstack([np.asarray(paths[a], dtype=float) for a in arms])
        dense = densify(stacked, step or self.check_step)
        idx = np.concatenate([w.arm_indices(a) for a in arms])
        saved = w.full_q()
        q = saved.copy()
        try:
            with w.allowing(allow):
                q[idx] = dense[0]
                w.set_full_q(q)
                if w.colliding():
                    return w.check()
                with w.only_moving(arms):  # the start is free: only what the arms move can collide further on
                    for row in dense[1:]:
                        q[idx] = row
                        w.set_full_q(q)
                        if w.colliding():
                            break
                    else:
                        return None
            return w.check()  # the first row that collides, its pairs named with every pair checked
        finally:
            w.set_full_q(saved)

    def _segment_free(self, w: CollisionWorld, arm: str, a: np.ndarray, b: np.ndarray) -> bool:
        return self.check_path({arm: np.vstack([a, b])}, world=w, step=self.shortcut_step) is None

    def _shortcut(self, w: CollisionWorld, arm: str, path: np.ndarray) -> np.ndarray:
        """Greedy shortcutting: from each kept state jump to the farthest of a halving series that is free."""
        out = [path[0]]
        i, n = 0, len(path)
        while i < n - 1:
            j = n - 1
            while j > i + 1 and not self._segment_free(w, arm, path[i], path[j]):
                j = i + (j - i) // 2
            out.append(path[j])
            i = j
        return np.array(out)

    # -- queries -------------------------------------------------------------------------
    def plan(self, scene: SimScene, arm: str, goal_q: JointValues, *, start_q: JointValues | None = None,
             seed: int = 0, allow: Iterable[Allow] = (),
             attachments: Mapping[str, Attachment] | None = None) -> MotionResult:
        """A collision-free joint path of ``arm`` from ``start_q`` (default: as in the scene) to ``goal_q``.

        :param allow: contacts allowed along the whole path (see :mod:`grounding.sim.collision`).
        :param attachments: held objects (default: ``scene.attachments``).
        """
        t0 = time.perf_counter()
        m = self.robot.arm(arm)
        allow = list(allow)
        self.sync(scene, attachments)
        start = np.asarray(scene.arm_q(arm) if start_q is None else start_q, dtype=float)
        goal = np.asarray(goal_q, dtype=float)
        for label, q in (("start", start), ("goal", goal)):
            if q.shape != (m.dof,) or not m.within_limits(q, tol=1e-3):
                raise GroundingError(f"{label} configuration of {arm!r} is not {m.dof} values within limits: {q}")
        start = np.clip(start, m.lower, m.upper)  # measured values may overshoot a limit by float noise
        goal = np.clip(goal, m.lower, m.upper)
        res = self.exact.check_arm(arm, start, allow=allow)
        if not res.ok:
            return MotionResult(MotionStatus.START_IN_COLLISION, f"start: {res.reason}", collision=res,
                                seconds=time.perf_counter() - t0)
        res = self.exact.check_arm(arm, goal, allow=allow)
        if not res.ok:
            return MotionResult(MotionStatus.GOAL_IN_COLLISION, f"goal: {res.reason}", collision=res,
                                seconds=time.perf_counter() - t0)
        w = self.padded[arm]
        grazing = set(w.check_arm(arm, start, allow=allow).pairs) | set(w.check_arm(arm, goal, allow=allow).pairs)
        plan_allow = allow + sorted(grazing)
        w.set_arm_q(arm, start)
        last: CollisionResult | None = None
        checks = 0
        for attempt in range(self.retries + 1):
            with w.allowing(plan_allow), w.only_moving([arm]) if not w.colliding() else contextlib.nullcontext():
                run = rrt_connect(w, arm, start, goal, seed=ompl_seed(seed, attempt), budget=self.budget,
                                  step=self.rrt_step, rrt_range=self.rrt_range, safety_time=self.safety_time)
                checks += run.checks
                if run.status is RRTStatus.SAFETY_TIMEOUT:
                    return MotionResult(MotionStatus.SAFETY_TIMEOUT,
                                        f"RRT-Connect for {arm!r} stopped by the {self.safety_time:g} s safety "
                                        f"limit after {run.checks} collision checks (budget {self.budget})",
                                        seconds=time.perf_counter() - t0, checks=checks)
                if run.path is None:
                    return MotionResult(MotionStatus.NO_PATH, f"RRT-Connect found no path for {arm!r} within "
                                        f"{self.budget} collision checks", seconds=time.perf_counter() - t0,
                                        checks=checks)
                raw = np.vstack([start, run.path[1:-1], goal])
                short = self._shortcut(w, arm, raw)
            for candidate in (short, raw):
                last = self.check_path({arm: candidate}, allow=allow)
                if last is None:
                    return MotionResult(MotionStatus.OK, paths={arm: candidate}, seconds=time.perf_counter() - t0,
                                        checks=checks)
        assert last is not None
        return MotionResult(MotionStatus.COLLISION, f"post-check: {last.reason}", collision=last,
                            seconds=time.perf_counter() - t0, checks=checks)

    def plan_to_pose(self, scene: SimScene, arm: str, target: Pose, *, rng: np.random.Generator, seed: int = 0,
                     allow: Iterable[Allow] = (), attachments: Mapping[str, Attachment] | None = None,
                     ik_attempts: int = 40, best_of: int = 8) -> MotionResult:
        """IK for ``target`` then :meth:`plan`.

        The goal is the most comfortable collision-free IK solution (see
        :meth:`RobotModel.ik`) among the first ``best_of`` found (attempts start
        from the current configuration, then random restarts from ``rng``).
        """
        t0 = time.perf_counter()
        allow = list(allow)
        self.sync(scene, attachments)
        start = scene.arm_q(arm)

        def free(q: np.ndarray) -> bool:
            return self.exact.check_arm(arm, q, allow=allow).ok

        goal = self.robot.ik(arm, target, seed_q=start, rng=rng, attempts=ik_attempts, accept=free, best_of=best_of,
                             base=self.robot.base_of(scene.robot_values()))
        if goal is None:
            return MotionResult(MotionStatus.NO_IK, f"no collision-free IK for {arm!r} at {target}",
                                seconds=time.perf_counter() - t0)
        res = self.plan(scene, arm, goal, start_q=start, seed=seed, allow=allow, attachments=attachments)
        return MotionResult(res.status, res.reason, res.paths, res.collision, time.perf_counter() - t0, res.checks)

    def cartesian(self, scene: SimScene, arm: str, poses: Sequence[Pose], *,
                  start_q: JointValues | None = None, allow: Iterable[Allow] = (),
                  attachments: Mapping[str, Attachment] | None = None, max_jump: float = 0.25) -> MotionResult:
        """Follow tool poses in order (e.g. from :func:`linear_poses`) by IK continuity, then post-check."""
        return self.follow(scene, {arm: poses}, start_q=None if start_q is None else {arm: start_q},
                           allow=allow, attachments=attachments, max_jump=max_jump)

    def follow(self, scene: SimScene, poses: Mapping[str, Sequence[Pose]], *,
               start_q: Mapping[str, JointValues] | None = None, allow: Iterable[Allow] = (),
               attachments: Mapping[str, Attachment] | None = None, max_jump: float = 0.25) -> MotionResult:
        """Several arms follow their tool-pose sequences simultaneously (equal lengths required).

        Each pose is solved from the arm's previous solution by
        :meth:`RobotModel.track` (Newton steps with a null-space pull away from
        the limits; no random restart, so the path stays continuous); a step
        that moves a joint more than ``max_jump`` rad counts as a failure. The combined
        motion is post-checked in the exact world. Paths have ``len(poses) + 1``
        rows, row 0 being the start.
        """
        t0 = time.perf_counter()
        lengths = {a: len(p) for a, p in poses.items()}
        if len(set(lengths.values())) > 1:
            raise GroundingError(f"pose sequences differ in length: {lengths}")
        if not poses or not next(iter(lengths.values())):
            raise GroundingError("follow needs at least one arm with at least one pose")
        allow = list(allow)
        self.sync(scene, attachments)
        paths: dict[str, np.ndarray] = {}
        base = self.robot.base_of(scene.robot_values())
        one = len(poses) == 1  # arms moving together need rows in step: only a single arm's steps are halved
        for arm, seq in poses.items():
            q = np.asarray(scene.arm_q(arm) if not start_q or arm not in start_q else start_q[arm], dtype=float)
            if one:
                rows = track_line(self.robot, arm, seq, q, max_jump=max_jump, base=base)
                if rows is None:
                    return MotionResult(MotionStatus.NO_IK, f"{arm}: no IK, or a joint jump over {max_jump:g} rad "
                                        f"after {LINE_BISECTIONS} halvings, along the line to {seq[-1]}",
                                        seconds=time.perf_counter() - t0)
                paths[arm] = np.array(rows)
                continue
            rows = [q]
            for k, pose in enumerate(seq):
                nxt = self.robot.track(arm, pose, q, base=base)
                if nxt is None or float(np.max(np.abs(nxt - q))) > max_jump:
                    why = "no IK" if nxt is None else f"a joint jump of {float(np.max(np.abs(nxt - q))):.2f} rad"
                    return MotionResult(MotionStatus.NO_IK, f"{arm}: {why} at waypoint {k} ({pose})",
                                        seconds=time.perf_counter() - t0)
                rows.append(nxt)
                q = nxt
            paths[arm] = np.array(rows)
        hit = self.check_path(paths, allow=allow)
        if hit is not None:
            return MotionResult(MotionStatus.COLLISION, f"along the path: {hit.reason}", paths=paths,
                                collision=hit, seconds=time.perf_counter() - t0)
        return MotionResult(MotionStatus.OK, paths=paths, seconds=time.perf_counter() - t0)
