"""The physics scene: objects, articulated objects whose joints really move, robot state by name."""

from __future__ import annotations

import numpy as np
import pytest
from sim_fixtures import TABLE_TOP, bottle_geometry, dispenser_geometry, shear_geometry, table_geometry

from grounding.sim import ObjectSpec, SimScene
from kb.errors import GroundingError
from kb.pose import Pose


@pytest.fixture()
def sim() -> SimScene:
    return SimScene("justin", [
        ObjectSpec("table", table_geometry(), Pose((0.75, 0, 0)), static=True),
        ObjectSpec("bottle", bottle_geometry(), Pose((0.6, -0.2, TABLE_TOP)), mass=0.3),
        ObjectSpec("dispenser", dispenser_geometry(), Pose((0.6, 0.2, TABLE_TOP)), static=True),
    ])


def test_objects_rest_where_placed(sim: SimScene) -> None:
    sim.step(240)
    d, ang = sim.get_pose("bottle").distance(Pose((0.6, -0.2, TABLE_TOP)))
    assert d < 0.002 and ang < 0.01
    assert sim.contacts("bottle") == {"table"}
    assert sim.link_pose("dispenser", "pump").p[2] == pytest.approx(TABLE_TOP + 0.2, abs=1e-3)  # spring sag


def test_prismatic_pump_moves_when_pushed_and_springs_back(sim: SimScene) -> None:
    pump = sim.body("dispenser/pump")
    for _ in range(240):
        pump.add_force_torque([0, 0, -30.0], [0, 0, 0])
        sim.step()
    assert sim.joint_values("dispenser")["pump_joint"] == pytest.approx(-0.03, abs=2e-3)  # at its lower limit
    sim.step(480)
    assert sim.joint_values("dispenser")["pump_joint"] == pytest.approx(0.0, abs=2e-3)  # the spring returned it


def test_driven_joint_reaches_target(sim: SimScene) -> None:
    sim.drive_joints("dispenser", {"pump_joint": -0.02})
    sim.step(480)
    assert sim.joint_values("dispenser")["pump_joint"] == pytest.approx(-0.02, abs=1e-3)


def test_revolute_blade_moves() -> None:
    sim = SimScene("justin", [ObjectSpec("table", table_geometry(), Pose((0.75, 0, 0)), static=True),
                              ObjectSpec("shear", shear_geometry(), Pose((0.6, 0, TABLE_TOP)), mass=0.5)])
    assert sim.joint_values("shear")["hinge"] == pytest.approx(-0.4)
    sim.drive_joints("shear", {"hinge": -0.05}, stiffness=50.0, damping=5.0)
    sim.step(480)
    assert sim.joint_values("shear")["hinge"] == pytest.approx(-0.05, abs=0.02)
    blade = sim.link_pose("shear", "blade")
    assert blade.rpy_deg()[2] == pytest.approx(np.degrees(-0.05) + sim.get_pose("shear").rpy_deg()[2], abs=1.5)


def test_set_and_get_poses_and_joint_values(sim: SimScene) -> None:
    sim.set_pose("bottle", Pose((0.7, -0.1, TABLE_TOP)))
    assert sim.get_pose("bottle").p == pytest.approx((0.7, -0.1, TABLE_TOP))
    sim.set_joint_values("dispenser", {"pump_joint": -0.01})
    assert sim.joint_values("dispenser")["pump_joint"] == pytest.approx(-0.01)
    with pytest.raises(GroundingError, match="has no joint 'lid'"):
        sim.set_joint_values("dispenser", {"lid": 0.1})
    with pytest.raises(GroundingError, match="no object 'cup' in the scene"):
        sim.get_pose("cup")


def test_robot_state_by_name(sim: SimScene) -> None:
    home = sim.robot.arm("left_arm").home
    assert np.allclose(sim.arm_q("left_arm"), home, atol=1e-5)
    q = np.array(home) + 0.1
    sim.set_arm_q("left_arm", q)
    assert np.allclose(sim.arm_q("left_arm"), q, atol=1e-5)
    assert np.allclose(sim.arm_q("right_arm"), sim.robot.arm("right_arm").home, atol=1e-5)
    assert sim.robot_values()["left_arm_joint4"] == pytest.approx(q[3], abs=1e-5)
    sim.set_opening("right_arm", 0.08)
    assert sim.opening("right_arm") == pytest.approx(0.08, abs=1e-6)
    assert sim.tcp_pose("left_arm").distance(sim.robot.fk("left_arm", q))[0] < 1e-4


def test_snapshot_restore(sim: SimScene) -> None:
    snap = sim.snapshot()
    sim.set_pose("bottle", Pose((0.7, 0.0, TABLE_TOP + 0.1)))
    sim.step(100)
    sim.restore(snap)
    assert sim.get_pose("bottle").distance(Pose((0.6, -0.2, TABLE_TOP)))[0] < 1e-3


def test_bad_specs_are_rejected() -> None:
    with pytest.raises(GroundingError, match="has no joint 'lid'"):
        ObjectSpec("d", dispenser_geometry(), Pose(), joint_values={"lid": 0.0})
    with pytest.raises(GroundingError, match="must be non-empty, without '/'"):
        ObjectSpec("a/b", bottle_geometry(), Pose())
    with pytest.raises(GroundingError, match="mass 0 must be positive"):
        ObjectSpec("b", bottle_geometry(), Pose(), mass=0)
