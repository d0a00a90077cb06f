"""A grounded plan's motion as keyframes, for pictures (``render_frames``).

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
from typing import Mapping, Sequence

import numpy as np

from kb.pose import Pose

from .engine import ChosenStep
from .ops import Op
from .robot import Robot
from .simstate import OpContext, SimState

__all__ = ["Keyframe", "motion_keyframes"]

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
