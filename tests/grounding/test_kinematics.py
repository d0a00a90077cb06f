"""FK and IK through SAPIEN's pinocchio model: round trips, reach limits, joint limits, determinism."""

from __future__ import annotations

import numpy as np
import pytest
from sim_fixtures import side_grasp, top_grasp

from grounding.sim import RobotModel
from grounding.sim.motion import linear_poses
from kb.errors import GroundingError
from kb.pose import Pose

# (arm, target) pairs the table scenes need: top and side grasps over x 0.5-0.8, |y| < 0.45
REACHABLE = [
    ("right_arm", top_grasp(0.5, -0.3, 0.9)),
    ("right_arm", top_grasp(0.7, 0.0, 0.9)),
    ("right_arm", top_grasp(0.6, 0.3, 0.9)),
    ("right_arm", side_grasp(0.7, -0.2, 0.85)),
    ("right_arm", side_grasp(0.6, 0.3, 0.85, yaw_deg=90)),
    ("left_arm", top_grasp(0.5, 0.3, 0.9)),
    ("left_arm", top_grasp(0.8, 0.0, 0.9)),
    ("left_arm", side_grasp(0.7, 0.2, 0.85)),
    ("left_arm", side_grasp(0.6, -0.3, 0.85, yaw_deg=-90)),
]


@pytest.mark.parametrize("arm,target", REACHABLE, ids=[f"{a}-{t}" for a, t in REACHABLE])
def test_fk_of_ik_is_the_target(justin: RobotModel, arm: str, target: Pose) -> None:
    q = justin.ik(arm, target, rng=np.random.default_rng(1))
    assert q is not None
    d, ang = justin.fk(arm, q).distance(target)
    assert d < 0.005 and ang < np.radians(2)
    assert justin.arm(arm).within_limits(q)


@pytest.mark.parametrize("target", [top_grasp(0.6, 0.9, 0.9), side_grasp(0.6, 0.9, 0.85), top_grasp(1.4, 0, 0.9)])
def test_right_arm_cannot_reach_far_left(justin: RobotModel, target: Pose) -> None:
    assert justin.ik("right_arm", target, rng=np.random.default_rng(0), attempts=40) is None


def test_single_arm_reaches_both_sides(single_arm: RobotModel) -> None:
    for y in (-0.4, 0.0, 0.4):
        assert single_arm.ik("arm", top_grasp(0.65, y, 0.9), rng=np.random.default_rng(0)) is not None


def test_solutions_respect_joint_limits(justin: RobotModel) -> None:
    rng = np.random.default_rng(7)
    m = justin.arm("left_arm")
    found = 0
    for _ in range(40):
        target = justin.fk("left_arm", justin.random_q("left_arm", rng))
        q = justin.ik("left_arm", target, rng=rng, attempts=10)
        if q is not None:
            found += 1
            assert m.within_limits(q)
    assert found >= 30  # every target is reachable by construction; restarts find most


def test_same_seed_same_solution(justin: RobotModel) -> None:
    target = top_grasp(0.62, 0.12, 0.93, yaw_deg=30)
    start = np.zeros(7)  # a poor seed, so random restarts are used
    a = justin.ik("right_arm", target, seed_q=start, rng=np.random.default_rng(42), best_of=3)
    b = justin.ik("right_arm", target, seed_q=start, rng=np.random.default_rng(42), best_of=3)
    assert a is not None and b is not None and np.array_equal(a, b)


def test_accept_hook_filters_solutions(justin: RobotModel) -> None:
    target = top_grasp(0.6, -0.2, 0.9)
    calls = []

    def only_negative_j1(q: np.ndarray) -> bool:
        calls.append(q)
        return bool(q[0] < 0)

    q = justin.ik("right_arm", target, rng=np.random.default_rng(3), attempts=60, accept=only_negative_j1)
    assert q is not None and q[0] < 0 and len(calls) >= 1


def test_track_follows_a_straight_line(justin: RobotModel) -> None:
    q = justin.ik("right_arm", side_grasp(0.65, -0.2, 0.85), rng=np.random.default_rng(0), best_of=8)
    assert q is not None
    start = justin.fk("right_arm", q)
    for pose in linear_poses(start, Pose((0.65, -0.2, 1.0), start.q)):
        nxt = justin.track("right_arm", pose, q)
        assert nxt is not None and np.max(np.abs(nxt - q)) < 0.25
        assert justin.fk("right_arm", nxt).distance(pose)[0] < 0.002
        q = nxt


def test_fk_rejects_wrong_length(justin: RobotModel) -> None:
    with pytest.raises(GroundingError, match="needs 7 joint values, got 3"):
        justin.fk("right_arm", [0, 0, 0])


def test_reach_grid(justin: RobotModel) -> None:
    from grounding.sim.reach import ORIENTATIONS, reach_grid

    grid = reach_grid(justin, "right_arm", ORIENTATIONS["top"], [0.6], [-0.3, 0.3, 0.75], 0.9)
    assert grid.tolist() == [[True, True, False]]
