"""Real robots from their published descriptions (PyPI ``example-robot-data``): the Franka Panda and the PR2.

Both are described only in Turtle (``ontology/robots/*.ttl``) and loaded
through the same path as the generated robots. The checks: the processed
files land in the cache folder, not in site-packages, carry no visuals,
transmissions or mimic tags, and point at meshes that exist; the joint
chains, limits (continuous joints as ±π), fixed torso, gripper opening and
tool frame are what the description says; home is collision-free; IK
solutions respect the joint limits; planning and physics collide the same
(convex) link shapes.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from grounding.sim import CollisionWorld, RobotModel, SimScene
from grounding.world_scene import load_robot, object_specs
from kb import Pose, load_kb, load_scene


@pytest.fixture(scope="module")
def panda() -> RobotModel:
    return load_robot(load_kb(use_env=False), "panda")


@pytest.fixture(scope="module")
def pr2() -> RobotModel:
    return load_robot(load_kb(use_env=False), "pr2")


def _processed(model: RobotModel) -> ET.Element:
    root = ET.parse(model.urdf).getroot()
    assert not root.findall(".//visual") and not root.findall("transmission") and not root.findall(".//mimic")
    for mesh in root.iter("mesh"):
        fn = mesh.get("filename", "")
        assert not fn.startswith(("package://", "/")) and (model.urdf.parent / fn).is_file(), fn
    assert "site-packages" not in str(model.urdf)
    return root


def test_panda_from_its_description(panda: RobotModel) -> None:
    desc = panda.description
    assert desc.urdf.name == "panda.urdf" and "example-robot-data" in str(desc.urdf)
    _processed(panda)
    arm = panda.arm("arm")
    assert arm.joints == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert arm.upper[3] == pytest.approx(-0.0698) and arm.lower[5] == pytest.approx(-0.0175)  # the URDF's limits
    assert arm.max_opening == pytest.approx(0.08, abs=1e-4)  # 2 × 0.04 m, measured by FK between the pads
    assert set(arm.finger_links) <= set(arm.hand_links) and arm.hand_links[0] == "panda_hand"
    # the tool frame: 10.34 cm out of the hand, its +y the opening direction of the left finger
    values = panda.home_values()
    tcp = panda.link_pose(arm.tcp_link, values)
    hand = tcp.inv() * panda.link_pose("panda_hand", values)
    left = tcp.inv() * panda.link_pose("panda_leftfinger", values)
    assert hand.p == pytest.approx((0, 0, -0.1034), abs=1e-6) and left.p[1] == pytest.approx(0.04, abs=1e-6)
    # the base stands where pc:basePose says
    assert panda.link_pose("panda_link0", values).p == pytest.approx(desc.base.p)
    assert CollisionWorld(panda).check(values).ok


def test_panda_ik_respects_the_joint_limits(panda: RobotModel) -> None:
    arm = panda.arm("arm")
    rng = np.random.default_rng(0)
    down = Pose.from_xyz_rpy((0, 0, 0), (180, 0, 0))
    for x, y, z in ((0.55, -0.15, 0.95), (0.5, 0.1, 0.85), (0.6, -0.4, 0.9)):
        target = Pose((x, y, z), down.q)
        q = panda.ik("arm", target, rng=rng)
        assert q is not None and arm.within_limits(q)
        d, ang = panda.fk("arm", q).distance(target)
        assert d < 0.005 and ang < math.radians(2)


def test_pr2_from_its_description(pr2: RobotModel) -> None:
    _processed(pr2)
    assert pr2.arms == ("r_arm", "l_arm")
    for side in ("r", "l"):
        arm = pr2.arm(f"{side}_arm")
        assert len(arm.joints) == 7 and arm.joints[0] == f"{side}_shoulder_pan_joint"
        roll = arm.joints.index(f"{side}_forearm_roll_joint")  # continuous in the URDF
        assert (arm.lower[roll], arm.upper[roll]) == pytest.approx((-math.pi, math.pi))
        assert len(arm.finger_joints) == 4 and 0.08 < arm.max_opening < 0.1
    # only the arms and grippers move: torso (held at 0.2 m), head and laser are fixed
    assert len(pr2.joint_names) == 2 * (7 + 4)
    shoulder = pr2.link_pose("r_shoulder_pan_link", pr2.home_values())
    assert shoulder.p[2] == pytest.approx(0.051 + 0.739675 + 0.2, abs=1e-6)
    assert CollisionWorld(pr2).check(pr2.home_values()).ok


def test_a_processed_robot_is_cached_by_content(panda: RobotModel, tmp_path: Path,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PRAGMATA_CACHE", str(tmp_path))
    again = RobotModel(panda.description)
    assert again.urdf.is_relative_to(tmp_path) and again.joint_names == panda.joint_names
    _processed(again)  # mesh paths rewritten for this folder
    assert RobotModel(panda.description).urdf == again.urdf  # same inputs, same folder


def test_pr2_rest_pose_swings_the_idle_arm_away_from_the_other_arms_goal(pr2: RobotModel) -> None:
    # the PR2's tower, seed 0: l_arm stacks b3 at about (0.6, -0.22, 0.95), over r_arm's home (in front of
    # the torso, its links 13 cm from there); the rest poses are derived from the URDF (the shoulder's limits)
    arm = pr2.arm("r_arm")
    away = (0.6, -0.22, 0.95)

    def clearance(q: np.ndarray) -> float:
        values = {**pr2.home_values(), **dict(zip(arm.joints, q))}
        return min(float(np.linalg.norm(np.subtract(pr2.link_pose(lk, values).p, away))) for lk in arm.links)

    rests = pr2.rest_poses("r_arm", away)
    home = np.asarray(arm.home)
    assert clearance(home) < 0.15
    assert rests and all(np.count_nonzero(np.abs(q - home) > 1e-9) == 1 for q in rests)  # one shoulder joint
    assert all(clearance(q) > clearance(home) for q in rests)
    assert [clearance(q) for q in rests] == sorted((clearance(q) for q in rests), reverse=True)
    first = rests[0]  # the shoulder pan at its outer limit: 0.6 m from the goal, free of self-collision
    assert first[0] == pytest.approx(arm.lower[0]) and clearance(first) > 0.5
    assert CollisionWorld(pr2).check({**pr2.home_values(), **dict(zip(arm.joints, first))}).ok
    assert all(np.array_equal(a, b) for a, b in zip(rests, pr2.rest_poses("r_arm", away)))  # deterministic


def test_pr2_planning_collides_its_links_as_the_physics_does(pr2: RobotModel) -> None:
    # the PR2's blocked problem, seed 2: r_arm puts the blocker down beside the tray's near rim; at the end
    # of that descent its forearm touched the tray in the physics (which collides a mesh as its convex
    # hull) while planning (FCL on the concave mesh) called it free, and execution pushed the tray 21 mm
    import trimesh

    for mesh in _processed(pr2).iter("mesh"):  # every collision mesh is convex: one shape for both
        assert trimesh.load(pr2.urdf.parent / mesh.get("filename", ""), force="mesh").is_convex
    kb = load_kb(use_env=False)
    load_scene(kb, Path(__file__).parents[2] / "scenes" / "blocked.yaml", robot="pr2")
    sim = SimScene(pr2, [s for s in object_specs(kb) if s.name in ("table", "tray")])
    world = CollisionWorld(pr2)
    world.sync(sim)
    q = [0.5987, 0.8677, -0.1615, -1.3263, -2.9952, -0.4497, -0.0274]
    assert ("r_forearm_link", "tray") in world.check_arm("r_arm", q).pairs
    sim.set_arm_q("r_arm", q)
    sim.step()
    assert "r_forearm_link" in sim.contacts("tray")
