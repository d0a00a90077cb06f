"""Executing joint paths and hand commands in the physics scene.

:class:`Executor` drives the robot of a :class:`~grounding.sim.scene.SimScene`
through SAPIEN's PD joint drives (``set_drive_property`` / ``set_drive_target``
on the articulation joints, found by name), stepping the physics at the
scene's rate (480 Hz by default; a grounded plan executes with the physics its
settings name, :data:`grounding.physics.PHYSICS`). Paths are timed within the URDF's velocity
limits (:mod:`grounding.timing`, Ruckig); every physics step the drives get the
trajectory's position and velocity; then the arm is allowed to settle. The arm
joints are measured every ``sample_every`` physics steps (simulated time, never
the wall clock) into the result's :class:`Track`.

Hands: :meth:`Executor.gripper` drives both fingers to an opening with a force
limit on each finger drive; :meth:`close` uses ``grip_force`` (20 N) and
:meth:`squeeze` ``squeeze_force`` (60 N); the fingers stop where the object
stops them.

Grasping: friction plus, by default, an explicit grasp constraint.
:meth:`Executor.bind` records the :class:`~grounding.sim.scene.Attachment`
(object pose in the tool frame) that collision checking and planning use and,
with ``constraint=True`` (the default), :meth:`SimScene.attach` also creates a
SAPIEN drive (``scene.create_drive``) between the palm link and the object,
stiff in all six directions, at the relative pose of that moment;
:meth:`Executor.release` removes both. After every hand command the relative
pose is re-measured, so slip is counted from the established grasp.

Why the constraint (measured with a 6 cm, 0.3 kg cylinder, 20 N per finger,
finger friction 1.5, object 0.8): the pure friction grasp lifted it 15 cm
with 0.2 mm slip, but it crept 17 mm during one second of holding still after
the lift, slid 20 mm in the hand during a 1.2 s swing, and with 30 solver
position iterations instead of 10 it dropped the object outright. The layer
above must be able to trust a successful ``bind`` — its backtracking is about
geometry, not grip physics — so the constraint is on by default;
``constraint=False`` keeps the pure friction grasp for experiments. Closing
the fingers on a constrained object is harmless: they stop on it.

Every command returns an :class:`ExecutionResult` with the object poses at
the end and, for held objects, how far they slipped in the hand.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from enum import Enum
from typing import Mapping

import numpy as np
import sapien

from kb.errors import GroundingError
from kb.pose import Pose

from .scene import Attachment, SimScene, part_name


class ExecutionStatus(Enum):
    """Outcome of executing a command."""

    OK = "ok"
    TRACKING_ERROR = "tracking_error"  # the arm did not reach its final target
    SLIPPED = "slipped"  # a held object moved in the hand beyond tolerance
    MISSED = "missed"  # the hand closed on a bound object without both fingers touching it


@dataclass(frozen=True, eq=False)
class ExecutionResult:
    """What happened: status, the object poses afterwards, the slip of held objects.

    :param slip: per held body (``obj`` or ``obj/link``), how far (metres, radians) its pose in
        the holding tool frame moved since the grasp was established.
    :param error: per arm, the largest final joint tracking error (radians).
    :param seconds: simulated time spent.
    :param track: for a path, the joint states measured along it.
    """

    status: ExecutionStatus
    reason: str = ""
    object_poses: Mapping[str, Pose] = field(default_factory=dict)
    slip: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    error: Mapping[str, float] = field(default_factory=dict)
    seconds: float = 0.0
    track: "Track | None" = None

    @property
    def ok(self) -> bool:
        return self.status is ExecutionStatus.OK


@dataclass(frozen=True, eq=False)
class Track:
    """The arm joints measured during a :meth:`Executor.follow`, in simulated time from its start.

    :param positions: per arm, one row per sample (its manipulator's joint order).
    :param max_error: the largest joint error (rad) against the commanded trajectory at the samples.
    :param mean_error: the mean over the samples of the largest joint error.
    """

    times: tuple[float, ...]
    positions: Mapping[str, np.ndarray]
    max_error: float
    mean_error: float


class Executor:
    """Runs commands on ``scene``'s robot.

    :param scene: the physics scene.
    :param max_speed: if given, a joint speed limit for paths below the URDF's (rad/s).
    :param grip_force: force limit per finger for :meth:`close` (N).
    :param squeeze_force: force limit per finger for :meth:`squeeze` (N).
    :param tolerance: final joint error accepted after a path (rad).
    :param slip_tolerance: (metres, radians) a held object may move in the hand.
    :param constraint: bind objects with a grasp constraint (see module docstring).
    :param sample_every: measure the arm joints every this many physics steps along a path
        (24 by default: 20 Hz at 480 Hz).
    """

    def __init__(self, scene: SimScene, *, max_speed: float | None = None, grip_force: float = 20.0,
                 squeeze_force: float = 60.0, tolerance: float = 0.02,
                 slip_tolerance: tuple[float, float] = (0.01, math.radians(5)), constraint: bool = True,
                 sample_every: int = 24) -> None:
        self.scene = scene
        self.max_speed = max_speed
        self.grip_force = grip_force
        self.squeeze_force = squeeze_force
        self.tolerance = tolerance
        self.slip_tolerance = slip_tolerance
        self.constraint = constraint
        self.sample_every = max(1, int(sample_every))

    # -- reporting -----------------------------------------------------------------------
    def _slip(self) -> dict[str, tuple[float, float]]:
        out = {}
        for att in self.scene.attachments.values():
            now = self.scene.tcp_pose(att.arm).inv() * self.scene.link_pose(att.obj, att.link)
            out[part_name(att.obj, att.link)] = now.distance(att.relative)
        return out

    def _result(self, seconds: float, error: Mapping[str, float] | None = None) -> ExecutionResult:
        poses = {n: self.scene.get_pose(n) for n in self.scene.objects}
        slip = self._slip()
        err = dict(error or {})
        bad = [o for o, (d, a) in slip.items() if d > self.slip_tolerance[0] or a > self.slip_tolerance[1]]
        if bad:
            o = bad[0]
            return ExecutionResult(ExecutionStatus.SLIPPED, f"{o} moved {slip[o][0] * 1000:.1f} mm / "
                                   f"{math.degrees(slip[o][1]):.1f} deg in the hand", poses, slip, err, seconds)
        late = {a: e for a, e in err.items() if e > self.tolerance}
        if late:
            a = max(late, key=late.__getitem__)
            return ExecutionResult(ExecutionStatus.TRACKING_ERROR, f"{a} ended {late[a]:.3f} rad from its target",
                                   poses, slip, err, seconds)
        return ExecutionResult(ExecutionStatus.OK, "", poses, slip, err, seconds)

    # -- arms ----------------------------------------------------------------------------
    def follow(self, paths: Mapping[str, np.ndarray], *, max_speed: float | None = None,
               settle: float = 0.5) -> ExecutionResult:
        """Drive one or more arms along joint paths (rows of joint values) at once.

        The paths are timed together by :func:`grounding.timing.time_arms` (within the URDF's velocity
        limits and the acceleration default; ``max_speed``, if given, lowers every velocity limit to it):
        at every physics step the drives get the trajectory's position and velocity. Afterwards up to
        ``settle`` seconds pass until every joint is within ``tolerance`` of its final target. Every
        ``sample_every`` physics steps the arm joints are measured (:attr:`ExecutionResult.track`).
        """
        from ..timing import time_arms

        sim = self.scene
        arms = list(paths)
        if not arms:
            return replace(self._result(0.0), track=Track((0.0,), {}, 0.0, 0.0))
        arrays = {a: np.atleast_2d(np.asarray(paths[a], dtype=float)) for a in arms}
        n = {len(v) for v in arrays.values()}
        if len(n) != 1:
            raise GroundingError(f"paths differ in length: { {a: len(v) for a, v in arrays.items()} }")
        joints = {a: [sim.joint(j) for j in sim.robot.arm(a).joints] for a in arms}
        timed = time_arms(sim.robot, arrays, max_speed=max_speed if max_speed is not None else self.max_speed)
        dt = sim.timestep
        total = int(math.ceil(timed.duration / dt))
        settle_steps = int(settle / dt)
        final = np.hstack([arrays[a][-1] for a in arms])
        track_t: list[float] = []
        track_q: list[np.ndarray] = []
        track_e: list[float] = []
        targets, speeds = timed.at_steps(dt, total)
        drives = [j for a in arms for j in joints[a]]

        def measure(step: int) -> None:
            if step % self.sample_every == 0:
                q = np.hstack([sim.arm_q(a) for a in arms])
                track_t.append(round(step * dt, 6))
                track_q.append(q)
                want = targets[step - 1] if 0 < step <= total else timed.at(step * dt)[0]
                track_e.append(float(np.max(np.abs(q - want))))

        steps = 0
        measure(0)
        for steps in range(1, total + 1):
            for j, p, v in zip(drives, targets[steps - 1], speeds[steps - 1]):
                j.set_drive_target(p)
                j.set_drive_velocity_target(v)
            sim.step()
            measure(steps)
        self._set_targets(arms, joints, final, np.zeros(len(final)))
        errors: dict[str, float] = {}
        for _ in range(settle_steps):
            errors = {a: float(np.max(np.abs(sim.arm_q(a) - arrays[a][-1]))) for a in arms}
            if max(errors.values()) <= self.tolerance * 0.25:
                break
            sim.step()
            steps += 1
            measure(steps)
        errors = {a: float(np.max(np.abs(sim.arm_q(a) - arrays[a][-1]))) for a in arms}
        res = self._result(steps * dt, errors)
        sizes = [len(sim.robot.arm(a).joints) for a in arms]
        cuts = np.cumsum([0] + sizes)
        q = np.array(track_q)
        track = Track(tuple(track_t), {a: q[:, cuts[i]:cuts[i + 1]] for i, a in enumerate(arms)},
                      max(track_e), float(np.mean(track_e)))
        return replace(res, track=track)

    @staticmethod
    def _set_targets(arms: list[str], joints: Mapping[str, list[sapien.physx.PhysxArticulationJoint]],
                     row: np.ndarray, vel: np.ndarray) -> None:
        col = 0
        for a in arms:
            for j in joints[a]:
                j.set_drive_target(float(row[col]))
                j.set_drive_velocity_target(float(vel[col]))
                col += 1

    # -- hands ---------------------------------------------------------------------------
    def gripper(self, arm: str, opening: float, *, force: float, timeout: float = 1.0) -> ExecutionResult:
        """Drive ``arm``'s fingers towards a gap of ``opening`` m, each with at most ``force`` N,
        until they stop (blocked by an object or at the target) or ``timeout`` s pass."""
        sim = self.scene
        m = sim.robot.arm(arm)
        targets = m.fingers_for(opening)
        fingers = [sim.joint(j) for j in m.finger_joints]
        for j, t in zip(fingers, targets):
            j.set_drive_property(2000.0, 100.0, force, "force")
            j.set_drive_target(t)
        idx = sim.robot.indices(m.finger_joints)
        dt = sim.timestep
        steps = 0
        history: list[np.ndarray] = []
        while steps * dt < timeout:
            sim.step()
            steps += 1
            history.append(np.asarray(sim.articulation.get_qpos(), dtype=float)[idx])
            if len(history) > 20 and float(np.max(np.abs(history[-1] - history[-21]))) < 2e-4:
                break  # the fingers stopped: at the target or blocked by the object
        sim.remeasure(arm)  # a grasp is now established: measure slip from here on
        att = sim.attachments.get(arm)
        if att is not None and opening < sim.opening(arm):
            touching = sim.contacts(att.obj)
            if not all(f in touching for f in m.finger_links):
                return ExecutionResult(ExecutionStatus.MISSED, f"{arm} closed to {sim.opening(arm) * 1000:.1f} mm "
                                       f"but its fingers do not both touch {att.obj}",
                                       {n: sim.get_pose(n) for n in sim.objects}, seconds=steps * dt)
        return self._result(steps * dt)

    def open(self, arm: str, opening: float | None = None) -> ExecutionResult:
        """Open the hand (fully, or to ``opening`` m)."""
        m = self.scene.robot.arm(arm)
        return self.gripper(arm, m.max_opening if opening is None else opening, force=self.grip_force)

    def close(self, arm: str, opening: float = 0.0) -> ExecutionResult:
        """Close the hand (towards ``opening`` m) with the grip force: a friction grasp."""
        return self.gripper(arm, opening, force=self.grip_force)

    def squeeze(self, arm: str) -> ExecutionResult:
        """Close the hand with the higher squeeze force (a squeeze bottle's serve)."""
        return self.gripper(arm, 0.0, force=self.squeeze_force)

    # -- binding -------------------------------------------------------------------------
    def bind(self, arm: str, obj: str, *, link: str = "base", constraint: bool | None = None) -> Attachment:
        """Declare ``link`` of ``obj`` held by ``arm`` at its current relative pose (constrained by default)."""
        return self.scene.attach(arm, obj, constrained=self.constraint if constraint is None else constraint,
                                 link=link)

    def release(self, arm: str) -> Attachment | None:
        """Let go: forget the attachment of ``arm`` and remove its constraint (the fingers stay)."""
        return self.scene.detach(arm)
