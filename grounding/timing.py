"""Timed joint trajectories: a planned joint path timed within the URDF's velocity and acceleration limits.

A motion planner's path is a list of waypoints (rows of joint values) whose
straight segments in joint space were checked for collisions. :func:`time_path`
times it with **Ruckig** (``ruckig``): each segment is a rest-to-rest
trajectory of one parameter ``s`` from 0 to 1 along the straight line to the
next waypoint (``q = a + s (b - a)``: every joint starts and stops together),
time-optimal within the joints' velocity and acceleration limits (jerk
unbounded): the limits of ``s`` are the tightest of ``limit / |b - a|`` over
the joints. Because each segment stays on its line, the timed motion passes
only through configurations the planner checked.

Why one parameter and not Ruckig's own phase synchronisation of all joints
(``Synchronization.Phase``): Ruckig scales the profile of the joint that needs
longest alone, and where that profile would take another joint past its own
limit it falls back to time synchronisation *without saying so*, each joint
on its own profile, off the line. Measured on justin's transport of b2 in
``packed`` (the uniform sampler, seed 19): joints 4 and 5 move 3.34 and
3.45 rad with limits of 2.2 and 2.6 rad/s; scaled from joint 5, joint 4 would
need 2.52 rad/s, so the trajectory left its line by up to 0.098 rad and the
held block hit a block the planner had passed at 5 cm.

Why Ruckig rather than TOPP-RA (``toppra`` 0.6, measured on random 7-joint
paths of eight waypoints up to 4 rad apart): TOPP-RA times a cubic spline
*through* the waypoints, which left the straight segments by up to 1.08 rad
(unchecked configurations), and took ≈ 170 ms per path; Ruckig keeps the
segments and takes ≈ 0.1 ms per segment, analytically (no grid, no solver
tolerance, the same numbers every time). The price is a stop at every
waypoint: the same path took 15.5 s against TOPP-RA's 13.4 s.

Limits: the velocity of each joint is its URDF ``<limit velocity>``
(:func:`velocity_limits`). URDFs state no acceleration limits and the robots'
Turtle descriptions state none either, so every joint uses
:data:`DEFAULT_ACCELERATION`.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np

from kb.errors import GroundingError

if TYPE_CHECKING:
    from .sim.robot import RobotModel

__all__ = ["DEFAULT_ACCELERATION", "SAMPLE_PERIOD", "TimedPath", "time_arms", "time_path", "velocity_limits"]

#: acceleration limit of every joint (rad/s², m/s² for a prismatic joint): neither URDF nor Turtle states one
DEFAULT_ACCELERATION = 2.0
#: the period (s) at which a timed path is sampled for the trace (besides every waypoint)
SAMPLE_PERIOD = 0.05


@lru_cache(maxsize=32)
def _urdf_velocities(urdf: str) -> dict[str, float]:
    try:
        root = ET.parse(urdf).getroot()
    except (OSError, ET.ParseError) as e:
        raise GroundingError(f"{urdf}: cannot read the joint limits: {e}") from None
    out = {}
    for j in root.iter("joint"):
        lim = j.find("limit")
        if lim is not None and lim.get("velocity") is not None:
            out[str(j.get("name"))] = float(lim.get("velocity", "0"))
    return out


def velocity_limits(urdf: str | Path, joints: Sequence[str]) -> tuple[float, ...]:
    """The URDF's ``<limit velocity>`` of each of ``joints``, in order.

    :raises GroundingError: naming the URDF and the joint when a joint states no positive velocity limit.
    """
    table = _urdf_velocities(str(urdf))
    out = []
    for j in joints:
        v = table.get(j, 0.0)
        if not (v > 0 and math.isfinite(v)):
            raise GroundingError(f"{urdf}: joint {j!r} has no positive <limit velocity>, so its path cannot be timed")
        out.append(v)
    return tuple(out)


@dataclass(frozen=True, eq=False)
class TimedPath:
    """A joint path timed by Ruckig: one rest-to-rest trajectory per pair of waypoints.

    :param row_times: the time (s from the start) each waypoint is reached (``row_times[0] == 0``).
    """

    pieces: tuple["_Line", ...]  # one per segment
    rows: np.ndarray
    row_times: np.ndarray

    @property
    def duration(self) -> float:
        return float(self.row_times[-1])

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Position and velocity at time ``t`` (held at the ends)."""
        if not self.pieces or t <= 0:
            return self.rows[0].copy(), np.zeros(self.rows.shape[1])
        if t >= self.duration:
            return self.rows[-1].copy(), np.zeros(self.rows.shape[1])
        k = int(np.searchsorted(self.row_times, t, side="right")) - 1
        pos, vel, _acc = self.pieces[k].at_time(t - float(self.row_times[k]))
        return pos, vel

    def at_steps(self, dt: float, count: int) -> tuple[list[list[float]], list[list[float]]]:
        """Positions and velocities at ``dt, 2 dt, ..., count dt`` as lists of floats (the values :meth:`at`
        gives at those times, held at the ends): one pass over the pieces for a physics loop that sets drive
        targets every step, without a search and an array per step."""
        dofs = self.rows.shape[1]
        zero = [0.0] * dofs
        first, last = self.rows[0].tolist(), self.rows[-1].tolist()
        pos: list[list[float]] = []
        vel: list[list[float]] = []
        duration = self.duration
        starts = [float(t) for t in self.row_times]
        k = 0
        for n in range(1, count + 1):
            t = n * dt
            if not self.pieces or t <= 0:
                pos.append(list(first))
                vel.append(list(zero))
                continue
            if t >= duration:
                pos.append(list(last))
                vel.append(list(zero))
                continue
            while k + 1 < len(self.pieces) and starts[k + 1] <= t:
                k += 1
            p, v, _acc = self.pieces[k].at_time(t - starts[k])
            pos.append(p.tolist())
            vel.append(v.tolist())
        return pos, vel

    def samples(self, period: float = SAMPLE_PERIOD) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(times, positions, velocities)`` every ``period`` s and at every waypoint, in time order."""
        times = np.union1d(np.arange(0.0, self.duration, period), self.row_times)
        pv = [self.at(float(t)) for t in times]
        for k, t in enumerate(self.row_times):  # waypoints exactly
            i = int(np.searchsorted(times, t))
            pv[i] = (self.rows[k].copy(), pv[i][1] if 0 < k < len(self.row_times) - 1 else np.zeros(self.rows.shape[1]))
        return times, np.array([p for p, _ in pv]), np.array([v for _, v in pv])


def time_path(rows: np.ndarray, max_velocity: Sequence[float],
              max_acceleration: Sequence[float] | None = None) -> TimedPath:
    """Time the waypoints ``rows`` (one row per waypoint, one column per joint) within the limits.

    :param max_acceleration: per joint (default :data:`DEFAULT_ACCELERATION` for all).
    :raises GroundingError: when Ruckig finds no trajectory (the message names the segment and Ruckig's result).
    """
    from ruckig import InputParameter, Result, Ruckig, Trajectory

    rows = np.atleast_2d(np.asarray(rows, dtype=float))
    dofs = rows.shape[1]
    vmax = np.array([float(v) for v in max_velocity])
    amax = (np.array([float(a) for a in max_acceleration]) if max_acceleration is not None
            else np.full(dofs, DEFAULT_ACCELERATION))
    if len(vmax) != dofs or len(amax) != dofs:
        raise GroundingError(f"time_path: {dofs} joints but {len(vmax)} velocity and {len(amax)} acceleration limits")
    otg = Ruckig(1)
    pieces: list[_Line] = []
    times = [0.0]
    for k, (a, b) in enumerate(zip(rows[:-1], rows[1:])):
        step = b - a
        moving = np.abs(step) > 0
        traj = Trajectory(1)
        if moving.any():
            inp = InputParameter(1)
            inp.current_position = [0.0]
            inp.target_position = [1.0]
            inp.max_velocity = [float(np.min(vmax[moving] / np.abs(step[moving])))]
            inp.max_acceleration = [float(np.min(amax[moving] / np.abs(step[moving])))]
            inp.max_jerk = [math.inf]
            result = otg.calculate(inp, traj)
            if result not in (Result.Working, Result.Finished):
                raise GroundingError(f"time_path: Ruckig found no trajectory for segment {k} ({result.name})")
        pieces.append(_Line(traj if moving.any() else None, a, step))
        times.append(times[-1] + pieces[-1].duration)
    return TimedPath(tuple(pieces), rows, np.asarray(times))


@dataclass(frozen=True, eq=False)
class _Line:
    """One segment of a :class:`TimedPath`: ``start + s(t) * step``, ``s`` timed by a 1-DoF Ruckig trajectory
    (``None``: a repeated waypoint, 0 s)."""

    traj: Any  # ruckig.Trajectory (untyped), or None
    start: np.ndarray
    step: np.ndarray

    @property
    def duration(self) -> float:
        return 0.0 if self.traj is None else float(self.traj.duration)

    def at_time(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration ``t`` s into the segment."""
        if self.traj is None:
            zero = np.zeros(len(self.step))
            return self.start.copy(), zero, zero.copy()
        (s,), (ds,), (dds,) = self.traj.at_time(t)
        return self.start + s * self.step, ds * self.step, dds * self.step


def time_arms(model: "RobotModel", paths: Mapping[str, np.ndarray], *, max_speed: float | None = None) -> TimedPath:
    """Time the arms' paths together (one phase-synchronised motion; columns in ``paths`` order, each arm's joints
    in its manipulator's order) within the limits of ``model``'s URDF.

    :param max_speed: if given, every velocity limit is lowered to it (rad/s).
    """
    arms = list(paths)
    rows = np.hstack([np.atleast_2d(np.asarray(paths[a], dtype=float)) for a in arms])
    cap = math.inf if max_speed is None else float(max_speed)
    vmax = [min(v, cap) for a in arms for v in velocity_limits(model.urdf, model.arm(a).joints)]
    return time_path(rows, vmax)
