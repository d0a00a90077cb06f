"""Robot files and models: reproducible generation, loading, naming by name, conventions."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from grounding.robots import ROBOT_DIR, build
from grounding.sim import ROBOTS, CollisionWorld, RobotDescription, RobotModel
from kb.errors import GroundingError


@pytest.mark.parametrize("name", sorted(build.ROBOT_SPECS))
def test_generated_files_are_reproducible(name: str, tmp_path: Path) -> None:
    urdf, srdf = build.build(name, tmp_path)
    assert urdf.read_text() == (ROBOT_DIR / f"{name}.urdf").read_text()
    assert srdf.read_text() == (ROBOT_DIR / f"{name}.srdf").read_text()
    assert "<visual" not in urdf.read_text()


def test_registry_names_match_generator() -> None:
    assert set(ROBOTS) == set(build.ROBOT_SPECS) == {"justin", "single_arm"}


def test_unknown_robot_lists_valid_names() -> None:
    with pytest.raises(GroundingError, match=r"unknown robot 'r2d2'; valid robots: justin, single_arm"):
        RobotModel("r2d2")


def test_broken_urdf_names_the_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    bad = tmp_path / "broken.urdf"
    bad.write_text("<robot name='broken'><link name='a'/><joint name='j' type='revolute'>")
    monkeypatch.setitem(ROBOTS, "broken", RobotDescription("broken", bad, tmp_path / "broken.srdf", (), {}))
    with pytest.raises(GroundingError, match="broken.urdf"):
        RobotModel("broken")


def test_missing_urdf_names_the_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    gone = tmp_path / "gone.urdf"
    monkeypatch.setitem(ROBOTS, "gone", RobotDescription("gone", gone, tmp_path / "gone.srdf", (), {}))
    with pytest.raises(GroundingError, match="gone.urdf: robot file not found"):
        RobotModel("gone")


def test_manipulators_by_name(justin: RobotModel, single_arm: RobotModel) -> None:
    assert justin.arms == ("right_arm", "left_arm")
    assert single_arm.arms == ("arm",)
    right = justin.arm("right_arm")
    assert right.joints == tuple(f"right_arm_joint{i}" for i in range(1, 8))
    assert right.tcp_link == "right_arm_tcp"
    assert right.finger_joints == ("right_arm_finger_joint1", "right_arm_finger_joint2")
    assert right.max_opening >= 0.10
    with pytest.raises(GroundingError, match="has no manipulator 'arm'; it has right_arm, left_arm"):
        justin.arm("arm")


def test_joint_order_differs_between_libraries_but_names_map(justin: RobotModel) -> None:
    # SAPIEN interleaves the two arms (breadth-first), mplib does not: only names are shared
    assert justin.joint_names[:2] == ("right_arm_joint1", "left_arm_joint1")
    world = CollisionWorld(justin)
    assert list(world.robot_values())[:2] == ["left_arm_joint1", "left_arm_joint2"]
    values = {j: 0.1 * k for k, j in enumerate(justin.arm("left_arm").joints)}
    world.set_robot_values(values)
    got = world.robot_values()
    assert all(got[j] == pytest.approx(v) for j, v in values.items())
    q = justin.full_qpos(values)
    assert justin.values_of(q)["left_arm_joint3"] == pytest.approx(0.2)


def test_arms_sit_on_their_sides(justin: RobotModel) -> None:
    for arm, sign in (("right_arm", -1), ("left_arm", 1)):
        shoulder = justin.link_pose(f"{arm}_link2", {})
        assert sign * shoulder.p[1] == pytest.approx(0.22)
        assert 1.05 <= shoulder.p[2] <= 1.15
        assert sign * justin.fk(arm, justin.arm(arm).home).p[1] > 0.2


def test_tool_frame_axes(justin: RobotModel) -> None:
    arm = justin.arm("right_arm")
    values = dict(zip(arm.joints, arm.home))
    values.update(zip(arm.finger_joints, (0.04, 0.04)))
    tcp = justin.link_pose(arm.tcp_link, values)
    palm = tcp.inv() * justin.link_pose(arm.hand_links[0], values)
    finger1 = tcp.inv() * justin.link_pose(arm.finger_links[0], values)
    finger2 = tcp.inv() * justin.link_pose(arm.finger_links[1], values)
    assert palm.p[2] < -0.05  # +z points out of the palm
    assert finger1.p[1] == pytest.approx(0.04, abs=1e-6)  # +y is the opening direction
    assert finger2.p[1] == pytest.approx(-0.04, abs=1e-6)


@pytest.mark.parametrize("name", ["justin", "single_arm"])
def test_home_is_within_limits_and_collision_free(name: str) -> None:
    robot = RobotModel(name)
    for m in robot.manipulators.values():
        assert m.within_limits(m.home)
    world = CollisionWorld(robot)
    assert world.check(robot.home_values()).ok


def test_wrap_into_limits(justin: RobotModel) -> None:
    m = justin.arm("right_arm")
    q = np.array(m.home) + np.array([2 * np.pi, 0, -2 * np.pi, 0, 0, 4 * np.pi, 0])
    wrapped = m.wrap(q)
    assert wrapped is not None and np.allclose(wrapped, m.home)
    assert m.wrap([0, 0, 0, 3.0, 0, 0, 0]) is None  # joint 4 cannot reach 3 rad however wrapped
