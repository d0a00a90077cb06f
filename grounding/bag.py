"""A run as a ROS 2 bag: joint states, commanded trajectories and object poses, written without ROS.

:func:`write_bag` turns a trace (version 2, :mod:`grounding.trace`) into a
rosbag2 directory with MCAP storage, written by the pure-Python ``rosbags``
library with its ROS 2 Humble message definitions (no ROS installation):

- ``/joint_states`` (``sensor_msgs/msg/JointState``): every joint of the robot
  (names sorted as in the trace's start state), at each sample the physics
  measured along a path (``measured``; the commanded trajectory's samples
  when the run was not executed), and once after each hand command;
- ``/joint_trajectory`` (``trajectory_msgs/msg/JointTrajectory``): one per
  path, the commanded trajectory (positions, velocities, ``time_from_start``),
  stamped when the path starts;
- ``/tf`` (``tf2_msgs/msg/TFMessage``): every object's pose in frame
  ``world`` at the start, then the poses of the objects each segment moved, at
  its end.

Time starts at 0 (the bag's clock is the run's, not the wall clock): a path
lasts as long as its commanded trajectory or its measured samples, whichever
is longer, a hand command ``hand_seconds``. The same trace gives the same
messages.
"""

from __future__ import annotations

import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from kb.errors import GroundingError

__all__ = ["BagSummary", "TOPICS", "write_bag"]

#: topic -> message type
TOPICS = {"/joint_states": "sensor_msgs/msg/JointState", "/joint_trajectory": "trajectory_msgs/msg/JointTrajectory",
          "/tf": "tf2_msgs/msg/TFMessage"}


@dataclass(frozen=True)
class BagSummary:
    """What :func:`write_bag` wrote: the bag directory, messages per topic, where joint states came from."""

    path: Path
    counts: Mapping[str, int]
    joint_states: str  # "measured" | "commanded"
    seconds: float


def _ns(t: float) -> int:
    return int(round(t * 1e9))


def write_bag(trace: Mapping[str, Any], out: str | Path, *, hand_seconds: float = 0.4) -> BagSummary:
    """Write ``trace``'s motion as a ROS 2 bag directory ``out`` (MCAP storage; see the module docstring).

    :raises GroundingError: for a trace without motion or without timed trajectories (version 1), or an
        ``out`` that exists already.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    motion = trace.get("motion")
    if not motion:
        raise GroundingError("the trace has no motion to export (no plan was grounded)")
    paths = [s for s in motion["segments"] if s["kind"] == "path"]
    if any("trajectory" not in s for s in paths):
        raise GroundingError(f"a version {trace.get('version')} trace has no timed trajectories to export; "
                             "write a new trace with 'pragmata run --trace'")
    target = Path(out)
    if target.exists():
        raise GroundingError(f"{target} exists already: a bag is a new directory")
    ts = get_typestore(Stores.ROS2_HUMBLE)
    measured = bool(paths) and all("measured" in s for s in paths)
    counts = dict.fromkeys(TOPICS, 0)
    target.parent.mkdir(parents=True, exist_ok=True)
    scratch = Path(tempfile.mkdtemp(prefix=f".{target.name}-", dir=target.parent))
    try:
        bag = scratch / target.name
        t = _write(Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP), ts, motion, measured, counts,
                   hand_seconds)
        bag.rename(target)  # written aside and moved: a failed export leaves no bag behind
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return BagSummary(target, counts, "measured" if measured else "commanded", t)


def _write(bag: Any, ts: Any, motion: Mapping[str, Any], measured: bool, counts: dict[str, int],
           hand_seconds: float) -> float:
    T = ts.types
    names = sorted(motion["start"]["robot"])
    robot = {k: float(v) for k, v in motion["start"]["robot"].items()}
    joints_of = {a: list(v["joints"]) for a, v in motion["arms"].items()}

    def header(t: float, frame: str = "") -> Any:
        sec, nsec = divmod(_ns(t), 1_000_000_000)
        return T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec), frame_id=frame)

    def duration(t: float) -> Any:
        sec, nsec = divmod(_ns(t), 1_000_000_000)
        return T["builtin_interfaces/msg/Duration"](sec=sec, nanosec=nsec)

    def tf(t: float, poses: Mapping[str, Mapping[str, list[float]]]) -> Any:
        out = []
        for name, p in sorted(poses.items()):
            w, x, y, z = (float(c) for c in p["q"])
            tr = T["geometry_msgs/msg/Transform"](
                translation=T["geometry_msgs/msg/Vector3"](x=float(p["p"][0]), y=float(p["p"][1]), z=float(p["p"][2])),
                rotation=T["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w))
            out.append(T["geometry_msgs/msg/TransformStamped"](header=header(t, "world"), child_frame_id=name,
                                                                 transform=tr))
        return T["tf2_msgs/msg/TFMessage"](transforms=out)

    empty = np.zeros(0)
    with bag as writer:
        conns = {topic: writer.add_connection(topic, kind, typestore=ts) for topic, kind in TOPICS.items()}

        def write(topic: str, t: float, msg: Any) -> None:
            writer.write(conns[topic], _ns(t), ts.serialize_cdr(msg, TOPICS[topic]))
            counts[topic] += 1

        def state(t: float, velocity: Mapping[str, float] | None = None) -> None:
            vel = np.array([velocity.get(n, 0.0) for n in names]) if velocity is not None else empty
            write("/joint_states", t, T["sensor_msgs/msg/JointState"](
                header=header(t), name=list(names), position=np.array([robot[n] for n in names]),
                velocity=vel, effort=empty))

        t = 0.0
        write("/tf", t, tf(t, motion["start"]["objects"]))
        state(t)
        for seg in motion["segments"]:
            kind = seg["kind"]
            if kind == "path":
                arms = list(seg["arms"])
                traj = seg["trajectory"]
                joint_names = [j for a in arms for j in joints_of[a]]
                pts = [T["trajectory_msgs/msg/JointTrajectoryPoint"](
                    positions=np.array([x for a in arms for x in traj["positions"][a][i]]),
                    velocities=np.array([x for a in arms for x in traj["velocities"][a][i]]),
                    accelerations=empty, effort=empty, time_from_start=duration(float(tt)))
                    for i, tt in enumerate(traj["times"])]
                write("/joint_trajectory", t, T["trajectory_msgs/msg/JointTrajectory"](
                    header=header(t), joint_names=joint_names, points=pts))
                src = seg["measured"] if measured else traj
                for i, tt in enumerate(src["times"]):
                    for a in arms:
                        robot.update(zip(joints_of[a], (float(x) for x in src["positions"][a][i])))
                    vel = None if measured else {j: float(x) for a in arms
                                                 for j, x in zip(joints_of[a], traj["velocities"][a][i])}
                    state(t + float(tt), vel)
                t += max(float(traj["row_times"][-1]), float(src["times"][-1]))
            elif kind == "hand":
                robot.update({j: float(v) for j, v in seg["fingers"].items()})
                t += hand_seconds
                state(t)
            if seg.get("objects"):
                write("/tf", t, tf(t, seg["objects"]))
    return t
