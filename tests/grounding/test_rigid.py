"""Links rigid with an arm's tool frame (grounding/rigid.py): derived from the kinematic model, and the goal
collisions that another IK solution cannot undo."""

from __future__ import annotations

from grounding.rigid import repeats_at_goal, tcp_rigid_links
from grounding.sim import RobotModel


def test_the_links_past_the_last_joint_ride_with_the_tool_frame(justin: RobotModel, single_arm: RobotModel) -> None:
    for arm in ("right_arm", "left_arm"):
        links = justin.arm(arm).links
        rigid = tcp_rigid_links(justin, arm)
        assert f"{arm}_link7" in rigid and f"{arm}_palm" in rigid and f"{arm}_tcp" in rigid
        assert set(justin.arm(arm).finger_links) <= rigid
        assert not rigid & {f"{arm}_link{i}" for i in range(1, 7)}  # joint 7 turns link 7 against link 6
        assert rigid <= set(links)
    arm = single_arm.arms[0]
    assert set(single_arm.arm(arm).hand_links) <= tcp_rigid_links(single_arm, arm) < set(single_arm.arm(arm).links)


LINKS = {"right_arm_link6", "right_arm_link7", "right_arm_palm", "left_arm_palm"}
RIGID = {"right_arm_link7", "right_arm_palm"}


def test_a_goal_collision_repeats_when_a_rigid_link_or_the_load_hits_the_world() -> None:
    world = {"walls", "blocker", "table"}
    assert repeats_at_goal([("right_arm_palm", "walls/back")], RIGID, (), world, LINKS)
    assert repeats_at_goal([("right_arm_link6", "walls"), ("blocker", "right_arm_link7")], RIGID, (), world, LINKS)
    assert repeats_at_goal([("target", "walls")], RIGID, {"target"}, world, LINKS)  # what the hand holds
    # the forearm (another solution moves it), the other arm, the load against the arm: not a repeat
    assert not repeats_at_goal([("right_arm_link6", "walls")], RIGID, (), world, LINKS)
    assert not repeats_at_goal([("right_arm_palm", "left_arm_palm")], RIGID, (), world, LINKS)
    assert not repeats_at_goal([("target", "right_arm_link6")], RIGID, {"target"}, world, LINKS)
