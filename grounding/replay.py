"""Replaying a run from its trace alone: the executed motion rebuilt without planning.

:func:`replay` reads the trace's ``motion`` (see :mod:`grounding.trace`) and
walks its segments: every path row sets the arm joints, a ``hand`` segment the
fingers, a ``bind`` makes the object ride with the hand at the recorded pose in
the tool frame (forward kinematics of the robot model named in the trace, the
only thing loaded), a ``release`` leaves it at the pose it was set down at, a
``remove`` takes it out; an articulated object's joints follow the recorded
values per row. Nothing is planned, sampled or simulated. The result is a list
of :class:`ReplayFrame` with a time stamp each: a path follows the times of its
commanded ``trajectory`` (trace version 2, timed within the URDF's limits as
:class:`~grounding.sim.Executor` drives it); in a version 1 trace a row takes
as long as its largest joint change needs at ``speed``; a hand command takes
``hand_seconds``.

The replay's final object poses are the run's (tested on the paper's scenes);
:func:`final_poses` gives them.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np

from kb.errors import GroundingError
from kb.pose import Pose

if TYPE_CHECKING:
    from .sim.robot import RobotModel

__all__ = ["LIMIT_TOLERANCE", "ReplayFrame", "check_motion", "final_poses", "final_robot_mismatch", "frames_at",
           "pose_of", "replay"]


@dataclass(frozen=True)
class ReplayFrame:
    """One moment of a replayed run: the robot, the objects, what is being done.

    :param time: seconds since the start (the commanded trajectories' times).
    :param step: plan step index (-1 before the first segment).
    :param attempt: the attempt whose motion this is (``""`` at the start).
    :param caption: ``2 place: plan_to (place_8)``.
    """

    time: float
    robot: Mapping[str, float]
    poses: Mapping[str, Pose]
    joints: Mapping[str, Mapping[str, float]]
    step: int = -1
    attempt: str = ""
    caption: str = "start"

    def frame(self) -> tuple[Mapping[str, float], Mapping[str, Pose], Mapping[str, Mapping[str, float]]]:
        """``(robot values, object poses, object joint values)``: a frame for :mod:`grounding.render`."""
        return self.robot, self.poses, self.joints


def pose_of(data: Mapping[str, Sequence[float]]) -> Pose:
    """The :class:`Pose` of a trace pose ``{"p": [x, y, z], "q": [w, x, y, z]}``."""
    return Pose(tuple(float(c) for c in data["p"]), tuple(float(c) for c in data["q"]))  # type: ignore[arg-type]


def _motion(trace: Mapping[str, Any]) -> Mapping[str, Any]:
    motion = trace.get("motion")
    if not motion:
        raise GroundingError(f"the trace of {trace.get('scene') or 'this run'} has no motion to replay "
                             "(no plan was grounded)")
    return motion  # type: ignore[no-any-return]


class _Walker:
    def __init__(self, motion: Mapping[str, Any], model: "RobotModel", speed: float, hand_seconds: float) -> None:
        self.model = model
        self.arm_order = list(motion["arms"])
        self.joint_names = {a: list(v["joints"]) for a, v in motion["arms"].items()}
        start = motion["start"]
        self.robot = {k: float(v) for k, v in start["robot"].items()}
        self.poses = {n: pose_of(p) for n, p in start["objects"].items()}
        self.joints = {n: dict(v) for n, v in start.get("object_joints", {}).items()}
        self.removed = set(start.get("removed", ()))
        self.held: dict[str, tuple[str, str, Pose, bool]] = {}  # arm -> (object, link, base in tool, fixed)
        self.speed, self.hand_seconds = speed, hand_seconds
        self.time = 0.0
        self.frames: list[ReplayFrame] = []
        self.step, self.attempt, self.caption = -1, "", "start"

    def carry(self) -> None:
        for obj in sorted({h[0] for h in self.held.values() if not h[3]}):
            arms = [a for a in self.arm_order if a in self.held and self.held[a][0] == obj]
            primary = next((a for a in arms if self.held[a][1] == "base"), arms[0])
            q = [self.robot[j] for j in self.joint_names[primary]]
            self.poses[obj] = self.model.fk(primary, q) * self.held[primary][2]

    def keep(self) -> None:
        poses = {n: p for n, p in self.poses.items() if n not in self.removed}
        joints = {n: MappingProxyType(dict(v)) for n, v in self.joints.items() if v and n not in self.removed}
        self.frames.append(ReplayFrame(self.time, MappingProxyType(dict(self.robot)), MappingProxyType(poses),
                                       MappingProxyType(joints), self.step, self.attempt, self.caption))

    def path(self, seg: Mapping[str, Any], step: float | None) -> None:
        arms = list(seg["arms"])
        rows = {a: np.asarray(seg["rows"][a], dtype=float) for a in arms}
        n = len(rows[arms[0]])
        obj_rows = {o: list(v) for o, v in seg.get("object_joints", {}).items()}
        traj = seg.get("trajectory")
        if traj:  # trace v2: the commanded trajectory's times
            row_times = np.asarray(traj["row_times"], dtype=float)
        else:  # trace v1: each row as long as its largest joint change needs at ``speed``
            stacked = np.hstack([rows[a] for a in arms])
            deltas = np.max(np.abs(np.diff(stacked, axis=0)), axis=1) if n > 1 and stacked.shape[1] else np.zeros(n - 1)
            row_times = np.concatenate([[0.0], np.cumsum(deltas / self.speed)])
        if traj and step is not None:
            times = np.asarray(traj["times"], dtype=float)
            points = {a: np.asarray(traj["positions"][a], dtype=float) for a in arms}
        else:
            times, points = row_times, rows

        def object_joints(t: float) -> dict[str, dict[str, float]]:
            k = int(np.clip(np.searchsorted(row_times, t, side="right") - 1, 0, max(n - 2, 0)))
            span = float(row_times[k + 1] - row_times[k]) if n > 1 else 0.0
            f = float(np.clip((t - row_times[k]) / span, 0.0, 1.0)) if span > 0 else 1.0
            out = {}
            for o, per_row in obj_rows.items():
                lo, hi = per_row[k], per_row[min(k + 1, n - 1)]
                out[o] = {j: float(lo.get(j, hi[j]) + (hi[j] - lo.get(j, hi[j])) * f) for j in hi}
            return out

        start = self.time
        prev = np.hstack([points[a][0] for a in arms])
        for r in range(1, len(times)):
            cur = np.hstack([points[a][r] for a in arms])
            delta = float(np.max(np.abs(cur - prev))) if len(cur) else 0.0
            k = max(1, int(np.ceil(delta / step))) if step else 1
            for i in range(1, k + 1):
                f = i / k
                for a in arms:
                    q = points[a][r - 1] + (points[a][r] - points[a][r - 1]) * f
                    self.robot.update(zip(self.joint_names[a], (float(x) for x in q)))
                t = float(times[r - 1] + (times[r] - times[r - 1]) * f)
                self.joints.update(object_joints(t))
                self.carry()
                self.time = start + t
                self.keep()
            prev = cur

    def run(self, segments: Sequence[Mapping[str, Any]], step: float | None) -> list[ReplayFrame]:
        self.keep()
        for seg in segments:
            self.step, self.attempt = int(seg["step"]), str(seg["attempt"])
            self.caption = f"{self.step + 1} {seg.get('step_name', '')}: {seg.get('op') or seg['kind']} ({self.attempt})"
            kind = seg["kind"]
            if kind == "path":
                self.path(seg, step)
            elif kind == "hand":
                self.robot.update({j: float(v) for j, v in seg["fingers"].items()})
                self.time += self.hand_seconds
                self.keep()
            elif kind == "bind":
                self.held[seg["arm"]] = (seg["object"], seg.get("link", "base"), pose_of(seg["relative"]),
                                         bool(seg.get("fixed", False)))
            elif kind == "release":
                self.held.pop(seg["arm"], None)
                for name, p in seg.get("objects", {}).items():  # where it was set down
                    self.poses[name] = pose_of(p)
            elif kind == "remove":
                self.removed.add(seg["object"])
            elif kind != "squeeze":
                raise GroundingError(f"trace motion: unknown segment kind {kind!r}")
        self.caption = "end"
        self.keep()
        return self.frames


def replay(trace: Mapping[str, Any], *, model: "RobotModel | None" = None, step: float | None = None,
           speed: float = 0.8, hand_seconds: float = 0.4) -> list[ReplayFrame]:
    """The run's motion, frame by frame, rebuilt from the trace (see the module docstring).

    :param trace: a trace document (:meth:`grounding.trace.Trace.to_json`, or loaded from JSON).
    :param model: the robot model (default: loaded by the name in the trace).
    :param step: if given, the trajectory's samples (a version 1 trace: the rows) are interpolated so
        that no joint moves more than ``step`` rad between frames; otherwise one frame per path row.
    :param speed: joint speed (rad/s) for the time stamps of a version 1 trace; ``hand_seconds``: time of a
        hand command.
    :raises GroundingError: for a trace without motion, or a robot that is not known.
    """
    motion = _motion(trace)
    if model is None:
        from .sim.robot import RobotModel

        model = RobotModel(str(motion["robot"]))
    if step is not None and step <= 0:
        raise GroundingError(f"replay step must be positive, got {step}")
    check_motion(motion, model)
    return _Walker(motion, model, speed, hand_seconds).run(motion["segments"], step)


#: how far (rad or m) a recorded joint value may lie outside the URDF's limits (rounding)
LIMIT_TOLERANCE = 1e-6


def check_motion(motion: Mapping[str, Any], model: "RobotModel") -> None:
    """The trace's motion fits the robot it names: known arms and joints, rows as long as the arm's
    joints, every joint value finite and within the URDF's limits, every pose finite and in range.

    :raises GroundingError: naming the place in the trace (``motion/segments/3/rows/right_arm/5``) and
        what is wrong; a tampered trace is refused before anything is replayed.
    """
    from kb import limits as value_limits
    from kb.ontology import closest

    joint_limits = model.limits

    def joint(where: str, name: Any, value: Any) -> None:
        if name not in joint_limits:
            raise _bad(f"trace {where}: unknown joint {name!r} of robot {model.name}"
                                 f"{closest(str(name), joint_limits)}")
        lo, hi = joint_limits[name]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                not lo - LIMIT_TOLERANCE <= value <= hi + LIMIT_TOLERANCE:
            raise _bad(f"trace {where}: joint {name} = {value_limits.shown(value)} lies outside its "
                                 f"limits {lo:g}..{hi:g} in the URDF of {model.name}")

    def config(where: str, values: Mapping[str, Any]) -> None:
        for name, value in values.items():
            joint(where, name, value)

    def pose(where: str, p: Mapping[str, Any]) -> None:
        try:
            value_limits.check_pose(pose_of(p), where)
        except (ValueError, TypeError, KeyError) as e:
            raise _bad(f"trace {where}: {e}") from None

    def poses(where: str, objects: Mapping[str, Any]) -> None:
        for name, p in objects.items():
            pose(f"{where}/{name}", p)

    joints_of: dict[str, list[str]] = {}
    for arm, spec in motion["arms"].items():
        if arm not in model.manipulators:  # the arms, and a mobile base
            raise _bad(f"trace motion/arms: unknown arm {arm!r} of robot {model.name} "
                                 f"(its arms: {', '.join(model.manipulators)})")
        for name in [*spec["joints"], *spec.get("fingers", [])]:
            if name not in joint_limits:
                raise _bad(f"trace motion/arms/{arm}: unknown joint {name!r} of robot {model.name}"
                                     f"{closest(str(name), joint_limits)}")
        joints_of[arm] = list(spec["joints"])
    for state in ("start", "final"):
        config(f"motion/{state}/robot", motion[state]["robot"])
        poses(f"motion/{state}/objects", motion[state]["objects"])
    for i, seg in enumerate(motion["segments"]):
        at = f"motion/segments/{i}"
        for arm, rows in seg.get("rows", {}).items():
            if arm not in joints_of:
                raise _bad(f"trace {at}/rows: arm {arm!r} is not one of the trace's arms "
                                     f"({', '.join(joints_of)})")
            names = joints_of[arm]
            for r, row in enumerate(rows):
                if len(row) != len(names):
                    raise _bad(f"trace {at}/rows/{arm}/{r}: a row of {len(row)} values; {arm} has "
                                         f"{len(names)} joints ({', '.join(names)})")
                for name, value in zip(names, row):
                    joint(f"{at}/rows/{arm}/{r}", name, value)
        config(f"{at}/fingers", seg.get("fingers", {}))
        poses(f"{at}/objects", seg.get("objects", {}))
        if "relative" in seg:
            pose(f"{at}/relative", seg["relative"])


def _bad(message: str) -> GroundingError:
    """A :class:`GroundingError` about the trace's content: ``in_trace`` is set (the caller may name the file)."""
    err = GroundingError(message)
    err.in_trace = True  # type: ignore[attr-defined]
    return err


def final_robot_mismatch(trace: Mapping[str, Any], frames: Sequence[ReplayFrame],
                         tolerance: float = LIMIT_TOLERANCE) -> list[str]:
    """The joints whose replayed final value differs from the trace's ``motion/final/robot`` by more
    than ``tolerance`` (or that only one of them has), sorted."""
    recorded = _motion(trace)["final"]["robot"]
    ended = frames[-1].robot if frames else {}
    out = [j for j in sorted(set(recorded) | set(ended))
           if j not in recorded or j not in ended or abs(float(recorded[j]) - float(ended[j])) > tolerance]
    return out


def final_poses(frames: Sequence[ReplayFrame]) -> dict[str, Pose]:
    """The object poses of the last frame."""
    if not frames:
        raise GroundingError("no frames")
    return dict(frames[-1].poses)


def frames_at(frames: Sequence[ReplayFrame], fps: float, *, max_frames: int | None = None,
              hold: float = 0.5) -> list[ReplayFrame]:
    """Frames at a fixed rate: for each tick the latest frame at or before it, the last one held ``hold`` s.

    :param max_frames: if the run would need more frames, the rate is lowered to fit.
    """
    if not frames:
        raise GroundingError("no frames")
    if fps <= 0:
        raise GroundingError(f"fps must be positive, got {fps}")
    end = frames[-1].time + hold
    n = int(np.floor(end * fps)) + 1
    if max_frames is not None and n > max_frames:
        n = max(2, max_frames)
    ticks = np.linspace(0.0, end, n) if n > 1 else np.zeros(1)
    times = np.array([f.time for f in frames])
    idx = np.searchsorted(times, ticks, side="right") - 1
    return [frames[int(max(0, i))] for i in idx]
