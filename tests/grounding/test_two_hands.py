"""Two hands on one articulated tool: both follow their handle's trajectory and the blade really closes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sim_fixtures import TABLE_TOP, shear_geometry, table_geometry, top_grasp

from grounding.sim import Allow, CollisionWorld, Executor, MotionPlanner, ObjectSpec, SimScene, linear_poses
from kb.pose import Pose

HINGE = Pose.from_xyz_rpy((0.45, 0.0, TABLE_TOP), (0, 0, math.degrees(0.45)))  # base handle 0.45 rad left
OPEN = -0.9  # blade handle 0.45 rad right of straight ahead
ALONG = 0.35  # grasp point along each handle
GEOM = shear_geometry()


def handle_grasp(link: str, hinge: float, shear: Pose = HINGE) -> Pose:
    """Top grasp across the handle ``link`` at ``ALONG``, fingers opening across it."""
    link_pose = shear * GEOM.link_pose(link, {"hinge": hinge})
    yaw = math.degrees(math.atan2(link_pose.rotation()[1, 0], link_pose.rotation()[0, 0]))
    point = link_pose.apply((ALONG, 0, 0.025))
    return top_grasp(point[0], point[1], point[2], yaw_deg=yaw)  # opening direction across the handle


@pytest.fixture()
def held() -> tuple[SimScene, MotionPlanner, Executor]:
    sim = SimScene("justin", [
        ObjectSpec("table", table_geometry(), Pose((0.8, 0, 0)), static=True),
        ObjectSpec("shear", GEOM, HINGE, mass=0.6, joint_values={"hinge": OPEN}),
    ])
    sim.step(50)
    world = CollisionWorld(sim.robot)
    world.sync(sim)
    allow: list[Allow] = []
    for arm, link in (("left_arm", "base"), ("right_arm", "blade")):
        allow += [("shear", f"{arm}/hand"), (f"{arm}/hand", "table")]  # both hands touch by design

        def free(q: np.ndarray, arm: str = arm) -> bool:
            return world.check_arm(arm, q, allow=allow).ok

        q = sim.robot.ik(arm, handle_grasp(link, OPEN), rng=np.random.default_rng(0), attempts=60, best_of=8,
                         accept=free)
        assert q is not None, f"{arm} cannot reach its handle"
        sim.set_arm_q(arm, q)
        world.set_arm_q(arm, q)
        sim.set_opening(arm, 0.05)
    ex = Executor(sim)
    ex.bind("left_arm", "shear")
    ex.bind("right_arm", "shear", link="blade")
    for arm in ("left_arm", "right_arm"):
        assert ex.close(arm).ok
    return sim, MotionPlanner(sim.robot), ex


def test_both_hands_lift_and_close_the_shear(held: tuple[SimScene, MotionPlanner, Executor]) -> None:
    sim, mp, ex = held
    world = CollisionWorld(sim.robot)
    world.sync(sim)
    assert set(world.held) == {"shear"} and world.held["shear"].arm == "left_arm"  # rides with the base hand
    assert world.check(allow=[("shear", "table")]).ok  # the right hand may touch the blade it holds

    lift = {}
    for arm in ("left_arm", "right_arm"):  # 8 cm up in 1 cm steps, both hands together
        start = sim.tcp_pose(arm)
        lift[arm] = linear_poses(start, Pose((start.p[0], start.p[1], start.p[2] + 0.08), start.q))
    res = mp.follow(sim, lift, allow=[("shear", "table")])
    assert res.ok, res.reason
    assert len(res.paths["left_arm"]) == len(res.paths["right_arm"])
    out = ex.follow(res.paths, max_speed=0.3)
    assert out.ok, out.reason
    assert sim.get_pose("shear").p[2] == pytest.approx(TABLE_TOP + 0.08, abs=0.01)
    assert sim.joint_values("shear")["hinge"] == pytest.approx(OPEN, abs=0.03)

    # close the blade: the right hand follows its handle's arc while the left hand holds still
    shear_now = sim.get_pose("shear")
    angles = np.linspace(OPEN, -0.55, 15)[1:]
    paths = {
        "left_arm": [sim.tcp_pose("left_arm")] * len(angles),
        "right_arm": [handle_grasp("blade", a, shear_now) for a in angles],
    }
    res = mp.follow(sim, paths)
    assert res.ok, res.reason
    out = ex.follow(res.paths, max_speed=0.3)
    assert out.ok, out.reason
    assert sim.joint_values("shear")["hinge"] == pytest.approx(-0.55, abs=0.05)
    assert sim.get_pose("shear").distance(shear_now)[0] < 0.01  # the base stayed in the left hand
