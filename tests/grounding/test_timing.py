"""Timing a joint path within velocity and acceleration limits (Ruckig): no physics, numbers only."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

import numpy as np
import pytest

from grounding.timing import DEFAULT_ACCELERATION, time_path, velocity_limits
from kb.errors import GroundingError

ROWS = np.array([[0.0, 0.0, 0.0], [1.0, -0.5, 0.2], [1.0, 2.0, 0.2], [-1.6, 2.0, -1.0]])
VMAX = (1.0, 2.0, 0.5)


def test_a_timed_path_stays_on_its_segments_within_the_limits() -> None:
    timed = time_path(ROWS, VMAX)
    times, pos, vel = timed.samples(0.01)
    assert np.all(np.diff(times) > 0) and times[0] == 0.0 and times[-1] == pytest.approx(timed.duration)
    assert np.all(np.abs(vel) <= np.asarray(VMAX) + 1e-9)
    acc = np.diff(vel, axis=0) / np.diff(times)[:, None]
    assert np.all(np.abs(acc) <= DEFAULT_ACCELERATION + 1e-6)
    assert np.allclose(pos[np.searchsorted(times, timed.row_times)], ROWS)  # through every waypoint, at rest
    for k, (a, b) in enumerate(zip(ROWS[:-1], ROWS[1:])):  # on the straight line between two waypoints
        inside = (times > timed.row_times[k]) & (times < timed.row_times[k + 1])
        f = (pos[inside] - a) @ (b - a) / float((b - a) @ (b - a))
        assert np.allclose(pos[inside], a + np.outer(f, b - a), atol=1e-9)
    # the slowest joint at its limit: segment 1 -> 2 moves joint 2 by 2.5 rad at up to 2 rad/s
    assert timed.row_times[2] - timed.row_times[1] == pytest.approx(2.5 / 2.0 + 2.0 / DEFAULT_ACCELERATION)
    again = time_path(ROWS, VMAX).samples()
    assert all(np.array_equal(x, y) for x, y in zip(timed.samples(), again))


def test_limits_come_from_the_urdf_and_a_missing_one_is_an_error(tmp_path: Path) -> None:
    urdf = tmp_path / "r.urdf"
    urdf.write_text('<robot name="r"><joint name="a" type="revolute"><limit velocity="1.5" lower="-1" upper="1"/>'
                    '</joint><joint name="b" type="revolute"><limit lower="-1" upper="1"/></joint></robot>')
    assert velocity_limits(urdf, ["a"]) == (1.5,)
    with pytest.raises(GroundingError, match="joint 'b' has no positive <limit velocity>"):
        velocity_limits(urdf, ["a", "b"])
    with pytest.raises(GroundingError, match="3 joints but 2 velocity"):
        time_path(ROWS, VMAX[:2])


def test_the_physics_loop_gets_the_same_targets_as_at_every_step() -> None:
    timed = time_path(np.vstack([ROWS[:2], ROWS[1:2], ROWS[2:]]), VMAX)  # a repeated waypoint: a piece of 0 s
    dt = 1 / 120
    count = int(np.ceil(timed.duration / dt)) + 3  # past the end: held at the last row
    pos, vel = timed.at_steps(dt, count)
    for n in range(1, count + 1):
        p, v = timed.at(n * dt)
        assert pos[n - 1] == p.tolist() and vel[n - 1] == v.tolist()
    assert pos[-1] == ROWS[-1].tolist() and vel[-1] == [0.0, 0.0, 0.0]


def test_a_segment_whose_slowest_joint_is_not_the_one_at_its_limit_stays_on_its_line() -> None:
    """justin's right arm carrying b2 in ``packed`` (the uniform sampler, seed 19): joints 4 and 5 move 3.34 and
    3.45 rad with limits of 2.2 and 2.6 rad/s. Ruckig's phase synchronisation, scaled from joint 5, would drive
    joint 4 at 2.52 rad/s, so it fell back to timing each joint on its own: the arm left the planned line by
    0.098 rad and the held block knocked over a block the plan passed at 5 cm."""
    urdf = files("grounding.robots") / "justin.urdf"
    vmax = velocity_limits(str(urdf), [f"right_arm_joint{i}" for i in range(1, 8)])
    rows = np.array([[-0.7851, 1.5306, 1.7221, 1.6628, 1.8454, 1.6954, 0.6838],
                     [0.2568, 1.4423, 1.9269, -1.6797, -1.6028, -1.5931, -0.176]])
    timed = time_path(rows, vmax)
    times, pos, vel = timed.samples(0.01)
    a, b = rows
    f = (pos - a) @ (b - a) / float((b - a) @ (b - a))
    assert np.max(np.abs(pos - (a + np.outer(f, b - a)))) < 1e-9  # on the line
    assert np.all(np.abs(vel) <= np.asarray(vmax) + 1e-9)
    assert np.max(np.abs(vel[:, 3])) == pytest.approx(vmax[3])  # joint 4 is the one at its limit
    assert timed.duration > 3.34 / 2.2  # longer than joint 5 alone would need (2.63 s): joint 4 paces it
