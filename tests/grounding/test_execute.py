"""Execution in the physics: PD tracking, gripper forces, a grasped cylinder carried along, release."""

from __future__ import annotations

import numpy as np
import pytest
from sim_fixtures import TABLE_TOP, bottle_geometry, side_grasp, table_geometry

from grounding.physics import PHYSICS
from grounding.playback import segment_problem
from grounding.sim import (
    ExecutionStatus,
    Executor,
    MotionPlanner,
    ObjectSpec,
    SimScene,
    linear_poses,
)
from grounding.simstate import Segment
from kb.pose import Pose

BOTTLE = Pose((0.65, -0.2, TABLE_TOP))
GRASP = side_grasp(0.65, -0.2, TABLE_TOP + 0.1)  # at the bottle's middle, approaching along +x
PRE = side_grasp(0.53, -0.2, TABLE_TOP + 0.1)
TOUCH = [("bottle", "right_arm/hand")]


def make_scene() -> tuple[SimScene, MotionPlanner]:
    sim = SimScene("justin", [
        ObjectSpec("table", table_geometry(), Pose((0.8, 0, 0)), static=True),
        ObjectSpec("bottle", bottle_geometry(0.03, 0.2), BOTTLE, mass=0.3),
    ])
    return sim, MotionPlanner(sim.robot)


def move_line(sim: SimScene, mp: MotionPlanner, ex: Executor, goal: Pose, allow: list, speed: float = 0.5) -> None:
    res = mp.cartesian(sim, "right_arm", linear_poses(sim.tcp_pose("right_arm"), goal), allow=allow)
    assert res.ok, res.reason
    out = ex.follow(res.paths, max_speed=speed)
    assert out.ok, out.reason


def grasp_bottle(constraint: bool) -> tuple[SimScene, MotionPlanner, Executor]:
    sim, mp = make_scene()
    ex = Executor(sim, constraint=constraint)
    res = mp.plan_to_pose(sim, "right_arm", PRE, rng=np.random.default_rng(0), seed=0)
    assert res.ok, res.reason
    assert ex.follow(res.paths).ok
    assert ex.open("right_arm").ok
    move_line(sim, mp, ex, GRASP, TOUCH, speed=0.3)
    ex.bind("right_arm", "bottle")
    closed = ex.close("right_arm")
    assert closed.ok, closed.reason
    assert sim.opening("right_arm") == pytest.approx(0.06, abs=0.002)  # stopped by the 6 cm bottle
    assert {"right_arm_finger1", "right_arm_finger2"} <= sim.contacts("bottle")
    return sim, mp, ex


def test_follow_tracks_a_planned_path() -> None:
    sim, mp = make_scene()
    ex = Executor(sim)
    res = mp.plan_to_pose(sim, "right_arm", PRE, rng=np.random.default_rng(0), seed=0)
    out = ex.follow(res.paths)
    assert out.ok and out.error["right_arm"] < 0.02
    assert sim.tcp_pose("right_arm").distance(PRE)[0] < 0.01
    assert out.object_poses["bottle"].distance(BOTTLE)[0] < 1e-3  # nothing was touched


def test_grasped_cylinder_is_carried() -> None:
    sim, mp, ex = grasp_bottle(constraint=True)
    move_line(sim, mp, ex, Pose((0.65, -0.2, TABLE_TOP + 0.25), GRASP.q), [("bottle", "table")])
    assert sim.get_pose("bottle").p[2] == pytest.approx(TABLE_TOP + 0.15, abs=0.005)
    assert "table" not in sim.contacts("bottle")
    res = mp.plan_to_pose(sim, "right_arm", side_grasp(0.55, 0.15, 1.05), rng=np.random.default_rng(1), seed=2)
    assert res.ok, res.reason
    out = ex.follow(res.paths)
    assert out.ok, out.reason
    tcp = sim.tcp_pose("right_arm")
    assert tcp.distance(side_grasp(0.55, 0.15, 1.05))[0] < 0.01
    in_hand = tcp.inv() * out.object_poses["bottle"]
    assert in_hand.distance(sim.attachments["right_arm"].relative)[0] < 0.005
    assert np.linalg.norm(np.subtract(out.object_poses["bottle"].p, BOTTLE.p)) > 0.35  # it travelled with the hand


def test_pure_friction_grasp_lifts_the_cylinder() -> None:
    sim, mp, ex = grasp_bottle(constraint=False)
    move_line(sim, mp, ex, Pose((0.65, -0.2, TABLE_TOP + 0.2), GRASP.q), [("bottle", "table")], speed=0.3)
    assert sim.get_pose("bottle").p[2] > TABLE_TOP + 0.09  # of the 0.1 m lift
    assert "table" not in sim.contacts("bottle")


def test_release_puts_it_down() -> None:
    sim, mp, ex = grasp_bottle(constraint=True)
    move_line(sim, mp, ex, Pose((0.65, -0.2, TABLE_TOP + 0.15), GRASP.q), [("bottle", "table")])
    move_line(sim, mp, ex, Pose((0.65, -0.1, TABLE_TOP + 0.105), GRASP.q), [("bottle", "table")])
    assert ex.release("right_arm") is not None and "right_arm" not in sim.attachments
    assert ex.open("right_arm").ok
    move_line(sim, mp, ex, side_grasp(0.5, -0.1, TABLE_TOP + 0.1), TOUCH)
    sim.step(240)
    placed = sim.get_pose("bottle")
    assert placed.p[:2] == pytest.approx((0.65, -0.1), abs=0.01)
    assert placed.p[2] == pytest.approx(TABLE_TOP, abs=0.003)
    assert abs(placed.rpy_deg()[0]) < 3 and abs(placed.rpy_deg()[1]) < 3  # upright
    assert sim.contacts("bottle") == {"table"}


def test_squeeze_presses_harder_than_close() -> None:
    sim, mp, ex = grasp_bottle(constraint=True)

    def finger_force() -> float:
        total = 0.0
        for c in sim.scene.get_contacts():
            names = {c.bodies[0].entity.name, c.bodies[1].entity.name}
            if names == {"bottle", "right_arm_finger1"}:
                total += sum(float(np.linalg.norm(p.impulse)) for p in c.points) / sim.timestep
        return total

    sim.step(2)
    gripping = finger_force()
    assert ex.squeeze("right_arm").ok
    sim.step(2)
    squeezing = finger_force()
    assert gripping == pytest.approx(20.0, rel=0.2)
    assert squeezing == pytest.approx(60.0, rel=0.2)


def test_closing_on_nothing_is_reported() -> None:
    sim, mp = make_scene()
    ex = Executor(sim)
    ex.bind("right_arm", "bottle")  # bound, but the hand is far away
    res = ex.close("right_arm")
    assert res.status is ExecutionStatus.MISSED and "do not both touch bottle" in res.reason
    assert sim.opening("right_arm") < 0.002
    # a miss is a problem of the plan's execution only if the hand goes on holding: not before a second
    # close, nor before letting go (the PR2's packed runs: opening to the pre-grasp before a release)
    hand, arm = Segment("hand", ("right_arm",), value=0.0), ("right_arm",)
    assert segment_problem(res, [hand, Segment("hand", arm, value=0.0)], 0) == ""
    assert segment_problem(res, [hand, Segment("release", arm, obj="bottle")], 0) == ""
    assert segment_problem(res, [hand, Segment("release", ("left_arm",), obj="cup")], 0) == res.reason
    assert segment_problem(res, [hand, Segment("path", arm)], 0) == res.reason
    assert ex.open("right_arm").ok and sim.opening("right_arm") == pytest.approx(0.12, abs=0.002)


#: justin's right arm at its grasp of the non-monotonic problem's can on its spot (seed 5) and where the 8 cm
#: lift after it ends, as that run planned them
CAN_GRASP = (-1.1256, -0.0785, 0.279, 2.1575, 1.9941, 0.965, -1.8585)
CAN_LIFTED = (-1.028, 0.0075, 0.2531, 2.2976, 2.1695, 1.01, -2.1336)


@pytest.mark.parametrize("preset", ["quick", "fast"])
def test_an_arm_holding_a_can_reaches_its_target(preset: str) -> None:
    """The non-monotonic problem on justin, seed 5: with SAPIEN's 10 solver iterations for the robot the lifted
    can kept the shoulder 0.016 rad (``quick``; ``fast`` 0.008) off its target, the can went down 13 mm from its
    planned spot, and the hand that came back for it pushed it over."""
    sim = SimScene("justin", [ObjectSpec("table", table_geometry(), Pose((0.7, 0, 0)), static=True),
                              ObjectSpec("can", bottle_geometry(0.035, 0.14), Pose((0.51, -0.06, TABLE_TOP)), mass=0.3)],
                   physics=PHYSICS[preset])
    ex = Executor(sim)
    sim.set_opening("right_arm", 0.11)
    sim.set_arm_q("right_arm", CAN_GRASP)
    sim.settle(30)
    ex.bind("right_arm", "can")
    for opening in (0.082, 0.06):  # as the pick body closes
        ex.close("right_arm", opening)
    assert {"right_arm_finger1", "right_arm_finger2"} <= sim.contacts("can")
    lifted = ex.follow({"right_arm": np.array([CAN_GRASP, CAN_LIFTED])})
    assert lifted.ok, lifted.reason
    assert lifted.error["right_arm"] < 0.005
