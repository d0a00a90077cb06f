"""Links rigid with an arm's tool frame (grounding/rigid.py): derived from the kinematic model, and the goal
collisions that another IK solution cannot undo."""

from __future__ import annotations

from pathlib import Path

import pytest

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


def test_justin_draws_no_other_solution_when_its_palm_ends_in_the_walls(monkeypatch: pytest.MonkeyPatch) -> None:
    # blocked, justin: grasp ring_270 of the target comes in from the side, over the side wall; the approach
    # from the pre-grasp's IK solution ends with link 7 or the palm in the walls. Another solution of the
    # pre-grasp cannot move them (they ride with the tool frame): no retry is drawn, the same failure.
    import numpy as np

    from grounding import Grounding
    from grounding.bodies.manipulation import pick
    from grounding.bodies.registry import BodyContext
    from kb import load_kb, load_scene

    kb = load_kb(use_env=False)
    load_scene(kb, Path(__file__).resolve().parents[2] / "scenes" / "blocked.yaml")
    g = Grounding(kb, None, seed=0, settings={"execute": False})
    start = g.start
    names = [x.name for x in kb.get_prop("target", "graspSet", key="right_arm")]
    ctx = BodyContext(kb, "_object.pick", "_object.pick", names[:names.index("ring_270")], np.random.default_rng(0),
                      start.pose, lambda o: {}, lambda m: None)
    alt = pick(ctx, "target", "right_arm", "table")
    assert alt is not None and alt.params["grasp"] == "ring_270"
    from dataclasses import replace

    def ik_calls(**settings: int) -> tuple[int, object]:
        monkeypatch.setattr(g.robot, "settings", replace(g.robot.settings, **settings))
        n = g.robot.stats.counts.get("ik", 0)
        out = g.robot.check_goals(start, alt.ops, rng=np.random.default_rng(0))
        return g.robot.stats.counts["ik"] - n, out

    n, out = ik_calls(ik_retries=3)
    assert not out.ok and out.why is not None and (out.why.kind, out.why.at) == ("collision", "goal")
    assert set(out.why.pair or ()) & tcp_rigid_links(g.robot.model, "right_arm") and "walls" in (out.why.pair or ())
    # no other solution drawn: the IK calls of a simulation that may draw none, and the same failure
    none, alone = ik_calls(ik_retries=0)
    assert n == none and alone.why == out.why
    # with no link known to ride with the tool frame, other solutions are drawn, to the same end
    monkeypatch.setattr(g.robot, "_rigid", {"right_arm": frozenset()})
    more, again = ik_calls(ik_retries=3)
    assert more > n and not again.ok
