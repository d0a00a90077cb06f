"""A grounded plan's motion: keyframes for pictures (``render_frames``) and the full record for the trace.

:func:`motion_record` writes the chosen steps' segments as JSON-ready data
(the trace's ``motion``, schema ``docs/schema/trace-v2.schema.json``): per arm
the joint names and every row of every path with its commanded trajectory
timed within the URDF's limits (:func:`trajectory_json`), finger openings, grasps with the
object's pose in the tool frame, releases with the pose the object was set
down at, removals, the joint values of an articulated object along a
``follow`` (one per row), and after every segment the poses of the objects it
moved. :func:`grounding.replay.replay` rebuilds the motion from that alone.

:func:`motion_keyframes` replays the chosen steps' segments with forward
kinematics only: a frame at the start and at the end of every arm path, held
objects carried by their hand, grasps and releases through the robot's own
``bind``/``release`` (so set-downs match grounding), fingers set directly, a
removed object gone at the end of its step. An articulated object's joints
change at the end of the motion that moves them. The last frame is the
grounded final state.
"""

from __future__ import annotations

from types import MappingProxyType
from typing import TYPE_CHECKING, Mapping, Sequence

import numpy as np

from kb.errors import GroundingError
from kb.pose import Pose

from .engine import ChosenStep
from .ops import Op
from .robot import Robot
from .simstate import OpContext, SimState
from .timing import time_arms

if TYPE_CHECKING:
    from .sim.execute import Track
    from .sim.robot import RobotModel

__all__ = ["Keyframe", "attempt_motion", "motion_keyframes", "motion_record", "pose_json", "trajectory_json", "with_measured"]

#: one moment of the executed motion: ``(robot joint values, object poses, object joint values)``
#: (read-only mappings), the frame format of :func:`grounding.render.render_frames`
Keyframe = tuple[Mapping[str, float], Mapping[str, Pose], Mapping[str, Mapping[str, float]]]


def motion_keyframes(robot: Robot, start: SimState, chosen: Sequence[ChosenStep],
                     names: Sequence[str] = ()) -> tuple[tuple[Keyframe, ...], tuple[str, ...]]:
    """The grounded plan's motion as keyframes and their captions: the start, then the end of every arm motion.

    The chosen steps' segments are replayed kinematically from ``start``: the arms
    take the last configuration of each joint path, held objects ride with their
    hand (forward kinematics and the grasp, as in grounding), ``hand`` sets the
    fingers, ``bind`` / ``release`` (with the set-down on a support) and
    ``remove`` change what is held and present. An articulated object's joint
    values change at the end of the ``follow`` motion that moves them (its last
    waypoint), not in between. The last keyframe is the state after the last
    segment, i.e. the grounded plan's final state. Cheap: forward kinematics only.

    :param names: a short name per step for the captions (default ``step N``).
    """
    state = start
    ctx = OpContext(np.random.default_rng(0))
    frames: list[Keyframe] = []
    labels: list[str] = []

    def keep(label: str) -> None:
        poses = {n: p for n, p in state.poses.items() if n not in state.removed}
        joints = {n: MappingProxyType(dict(v)) for n, v in state.joints.items() if v and n not in state.removed}
        frames.append((MappingProxyType(dict(state.robot)), MappingProxyType(poses), MappingProxyType(joints)))
        labels.append(label)

    keep("start")
    for c in chosen:
        name = names[c.step] if c.step < len(names) else f"step {c.step + 1}"
        follows = iter([op for op in c.alternative.ops if op.name == "follow"])
        removes = [seg for seg in c.segments if seg.kind == "remove"]
        for seg in c.segments:
            if seg.kind == "path":
                for arm, path in seg.paths.items():
                    state = robot.with_arm(state, arm, np.asarray(path)[-1])
                if seg.op == "follow":
                    op = next(follows, None)
                    if op is not None and op.args[1]:
                        obj, waypoints = op.args[0], op.args[1]
                        joints = {k: dict(v) for k, v in state.joints.items()}
                        joints[obj] = {**joints.get(obj, {}), **dict(waypoints[-1].joints)}
                        state = robot.carry(state.replace(joints=joints))
                keep(f"{c.step + 1} {name}: {seg.op or 'move'}")
            elif seg.kind == "hand":
                hand = robot.model.arm(seg.arms[0])
                values = dict(state.robot)
                values.update(zip(hand.finger_joints, hand.fingers_for(seg.value)))
                state = state.replace(robot=values)
            elif seg.kind == "bind":
                out = robot.bind(state, Op("bind", seg.arms, (seg.obj, seg.link)), ctx)
                state = out.state if out.ok else state
            elif seg.kind == "release":
                out = robot.release(state, Op("release", seg.arms, (seg.obj,)), ctx)
                state = out.state if out.ok else state
        if removes:
            state = state.replace(removed=state.removed | frozenset(s.obj for s in removes))
    if len(frames) > 1:  # the last frame shows the final state (after the last release, set-down and removals)
        frames.pop()
        last = labels.pop()
        keep(last)
    return tuple(frames), tuple(labels)


def pose_json(pose: Pose) -> dict[str, list[float]]:
    """A pose as the trace writes it: ``{"p": [x, y, z], "q": [w, x, y, z]}`` (rounded to 1e-7)."""
    return {"p": [round(float(c), 7) for c in pose.p], "q": [round(float(c), 7) for c in pose.q]}


def _changed(before: SimState, after: SimState) -> dict[str, dict[str, list[float]]]:
    return {n: pose_json(after.poses[n]) for n in sorted(after.poses)
            if n not in after.removed and (n not in before.poses or max(after.poses[n].distance(before.poses[n])) > 1e-9)}


def _state_json(state: SimState) -> dict[str, object]:
    return {"robot": {k: round(float(v), 7) for k, v in sorted(state.robot.items())},
            "objects": {n: pose_json(p) for n, p in sorted(state.poses.items()) if n not in state.removed},
            "object_joints": {n: {k: round(float(x), 7) for k, x in sorted(v.items())}
                              for n, v in sorted(state.joints.items()) if v and n not in state.removed},
            "removed": sorted(state.removed)}


def trajectory_json(model: "RobotModel", paths: Mapping[str, object]) -> dict[str, object]:
    """The commanded trajectory of a path segment as the trace writes it (:func:`grounding.timing.time_arms`):
    ``times`` (s from the segment's start, every :data:`~grounding.timing.SAMPLE_PERIOD` and at every row),
    ``row_times`` (when each row is reached), per arm ``positions`` and ``velocities`` (one row per time)."""
    arms = list(paths)
    timed = time_arms(model, {a: np.asarray(paths[a], dtype=float) for a in arms})
    times, pos, vel = timed.samples()
    cuts = np.cumsum([0] + [len(model.arm(a).joints) for a in arms])
    return {"times": np.round(times, 6).tolist(), "row_times": np.round(timed.row_times, 6).tolist(),
            "positions": {a: np.round(pos[:, cuts[i]:cuts[i + 1]], 6).tolist() for i, a in enumerate(arms)},
            "velocities": {a: np.round(vel[:, cuts[i]:cuts[i + 1]], 6).tolist() for i, a in enumerate(arms)}}


def with_measured(motion: Mapping[str, object], tracks: Sequence["Track"]) -> dict[str, object]:
    """``motion`` with each path segment's ``measured`` joint states: the ``tracks`` of an execution,
    one per path segment in order (:attr:`grounding.playback.ExecutionReport.tracks`).

    :raises GroundingError: when the tracks are not one per path segment.
    """
    segments = [dict(s) for s in motion["segments"]]  # type: ignore[attr-defined]
    paths = [s for s in segments if s["kind"] == "path"]
    if len(paths) != len(tracks):
        raise GroundingError(f"execution measured {len(tracks)} path(s), the motion has {len(paths)}")
    for seg, tr in zip(paths, tracks):
        seg["measured"] = {"times": [round(float(t), 6) for t in tr.times],
                           "positions": {a: np.round(np.asarray(q, dtype=float), 6).tolist()
                                         for a, q in tr.positions.items()},
                           "max_error": round(float(tr.max_error), 6), "mean_error": round(float(tr.mean_error), 6)}
    return {**motion, "segments": segments}


def motion_record(robot: Robot, start: SimState, chosen: Sequence[ChosenStep],
                  names: Sequence[str] = ()) -> dict[str, object]:
    """The grounded plan's motion as the trace's ``motion`` (see the module docstring).

    The segments are walked kinematically from ``start`` as :func:`motion_keyframes`
    does (the robot's own ``bind`` / ``release`` for grasps and set-downs), so each
    segment's ``objects`` are the grounded poses at its end and ``final`` is the
    grounded final state.

    :param names: a short name per step (default ``step N``), written as ``step_name``.
    """
    model = robot.model
    state = start
    ctx = OpContext(np.random.default_rng(0))
    segments: list[dict[str, object]] = []
    for c in chosen:
        name = names[c.step] if c.step < len(names) else f"step {c.step + 1}"
        follows = iter([op for op in c.alternative.ops if op.name == "follow"])
        for seg in c.segments:
            before = state
            out: dict[str, object] = {"step": c.step, "step_name": name, "attempt": c.attempt, "op": seg.op,
                                      "kind": seg.kind}
            if seg.kind == "path":
                rows = {arm: np.round(np.asarray(path, dtype=float), 7).tolist() for arm, path in seg.paths.items()}
                out["arms"] = list(seg.paths)
                out["rows"] = rows
                out["trajectory"] = trajectory_json(model, seg.paths)
                n = len(next(iter(rows.values())))
                for arm, path in seg.paths.items():
                    state = robot.with_arm(state, arm, np.asarray(path)[-1])
                if seg.op == "follow":
                    op = next(follows, None)
                    if op is not None and op.args[1]:
                        obj, waypoints = op.args[0], op.args[1]
                        values = dict(before.joints.get(obj, {}))
                        per_row = [dict(values)]
                        for wp in waypoints:
                            values = {**values, **dict(wp.joints)}
                            per_row.append(dict(values))
                        if len(per_row) != n:  # rows not one per waypoint: the joints change at the end
                            per_row = [dict(before.joints.get(obj, {}))] * (n - 1) + [per_row[-1]]
                        out["object_joints"] = {obj: [{k: round(float(v), 7) for k, v in sorted(r.items())}
                                                      for r in per_row]}
                        joints = {k: dict(v) for k, v in state.joints.items()}
                        joints[obj] = {**joints.get(obj, {}), **per_row[-1]}
                        state = robot.carry(state.replace(joints=joints))
            elif seg.kind == "hand":
                hand = model.arm(seg.arms[0])
                fingers = hand.fingers_for(seg.value)
                values = dict(state.robot)
                values.update(zip(hand.finger_joints, fingers))
                state = state.replace(robot=values)
                out.update(arm=seg.arms[0], opening=round(float(seg.value), 7),
                           fingers={j: round(float(v), 7) for j, v in zip(hand.finger_joints, fingers)})
            elif seg.kind == "squeeze":
                out.update(arm=seg.arms[0], force=round(float(seg.value), 7))
            elif seg.kind == "bind":
                res = robot.bind(state, Op("bind", seg.arms, (seg.obj, seg.link)), ctx)
                state = res.state if res.ok else state
                tcp = robot.tcp(state, seg.arms[0])
                out.update(arm=seg.arms[0], object=seg.obj, link=seg.link, fixed=seg.fixed,
                           relative=pose_json(tcp.inv() * state.poses[seg.obj]))
            elif seg.kind == "release":
                res = robot.release(state, Op("release", seg.arms, (seg.obj,)), ctx)
                state = res.state if res.ok else state
                out.update(arm=seg.arms[0], object=seg.obj, link=seg.link, fixed=seg.fixed)
            elif seg.kind == "remove":
                out.update(object=seg.obj)
                state = state.replace(removed=state.removed | {seg.obj})
            out["objects"] = _changed(before, state)
            segments.append(out)
    arms = {a: {"joints": list(m.joints), "fingers": list(m.finger_joints)}  # a mobile base's joints too
            for a, m in model.manipulators.items()}
    return {"robot": model.name, "arms": arms, "start": _state_json(start), "segments": segments,
            "final": _state_json(state)}


def attempt_motion(robot: Robot, start: SimState, planned: ChosenStep, name: str = "") -> dict[str, object]:
    """A failed attempt's planned segments (those before its failed operation) as a trace ``motion``, from
    ``start``, the state before the attempt: :func:`motion_record` of that one step, each path's
    trajectory kept at its rows only (times, positions and zero velocities there: rest to rest), so that
    the trace stays small; :func:`grounding.replay.replay` plays it like the run's motion."""
    rec = motion_record(robot, start, [planned], [*([""] * planned.step), name])
    for seg in rec["segments"]:  # type: ignore[attr-defined]
        traj = seg.get("trajectory")
        if traj is None:
            continue
        at = set(traj["row_times"])
        keep = [k for k, t in enumerate(traj["times"]) if t in at]
        seg["trajectory"] = {"times": [traj["times"][k] for k in keep], "row_times": traj["row_times"],
                             **{key: {a: [rows[k] for k in keep] for a, rows in traj[key].items()}
                                for key in ("positions", "velocities")}}
    return rec
