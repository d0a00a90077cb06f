"""Motion planning: collision-free around obstacles (post-checked), deterministic, failures as values."""

from __future__ import annotations

import numpy as np
import pytest
from sim_fixtures import TABLE_TOP, bottle_geometry, box_geometry, side_grasp, table_geometry, top_grasp

from grounding.sim import CollisionWorld, MotionPlanner, MotionStatus, ObjectSpec, SimScene, densify, linear_poses
from kb.pose import Pose


@pytest.fixture()
def sim() -> SimScene:
    return SimScene("justin", [
        ObjectSpec("table", table_geometry(), Pose((0.8, 0, 0)), static=True),
        ObjectSpec("wall", box_geometry((0.25, 0.03, 0.3)), Pose((0.62, -0.1, TABLE_TOP)), static=True),
        ObjectSpec("bottle", bottle_geometry(), Pose((0.7, 0.2, TABLE_TOP)), mass=0.3),
    ])


@pytest.fixture()
def planner(sim: SimScene) -> MotionPlanner:
    return MotionPlanner(sim.robot)


def free_ik(sim: SimScene, arm: str, pose: Pose, seed: int = 0) -> np.ndarray:
    world = CollisionWorld(sim.robot, padding=0.01)
    world.sync(sim)
    q = sim.robot.ik(arm, pose, rng=np.random.default_rng(seed), attempts=60, best_of=8,
                     accept=lambda q: world.check_arm(arm, q).ok)
    assert q is not None
    return q


def exact_collisions(sim: SimScene, arm: str, path: np.ndarray, step: float) -> list:
    world = CollisionWorld(sim.robot)
    world.sync(sim)
    return [r.pairs for r in (world.check_arm(arm, q) for q in densify(path, step)) if not r.ok]


def test_plan_around_a_wall_is_collision_free(sim: SimScene, planner: MotionPlanner) -> None:
    start = free_ik(sim, "right_arm", top_grasp(0.6, -0.22, 0.9))
    goal = free_ik(sim, "right_arm", top_grasp(0.6, 0.05, 0.9))
    sim.set_arm_q("right_arm", start)
    assert exact_collisions(sim, "right_arm", np.vstack([start, goal]), 0.01)  # the straight move hits the wall
    res = planner.plan(sim, "right_arm", goal, seed=3)
    assert res.ok, res.reason
    path = res.path
    assert np.allclose(path[0], start) and np.allclose(path[-1], goal)
    assert exact_collisions(sim, "right_arm", path, 0.002) == []  # independent, finer post-check


def test_same_seed_same_path(sim: SimScene, planner: MotionPlanner) -> None:
    goal = free_ik(sim, "right_arm", top_grasp(0.6, 0.05, 0.9))
    a = planner.plan(sim, "right_arm", goal, seed=11)
    b = MotionPlanner(sim.robot).plan(sim, "right_arm", goal, seed=11)
    c = planner.plan(sim, "right_arm", goal, seed=11)
    assert a.ok and b.ok and c.ok
    assert np.array_equal(a.path, b.path) and np.array_equal(a.path, c.path)


def test_other_arm_is_avoided(sim: SimScene, planner: MotionPlanner) -> None:
    sim.remove_object("wall")
    start = free_ik(sim, "right_arm", top_grasp(0.6, -0.3, 0.95))
    goal = free_ik(sim, "right_arm", top_grasp(0.6, 0.1, 0.95))
    sim.set_arm_q("right_arm", start)
    assert exact_collisions(sim, "right_arm", np.vstack([start, goal]), 0.01) == []
    sim.set_arm_q("left_arm", free_ik(sim, "left_arm", side_grasp(0.6, -0.1, 0.88, yaw_deg=-90)))  # in the way
    blocked = exact_collisions(sim, "right_arm", np.vstack([start, goal]), 0.01)
    assert blocked and all(any(n.startswith("left_arm") for n in pair) for pairs in blocked for pair in pairs)
    res = planner.plan(sim, "right_arm", goal, seed=0)
    assert res.ok, res.reason
    assert exact_collisions(sim, "right_arm", res.path, 0.002) == []


def test_held_object_is_planned_with(sim: SimScene, planner: MotionPlanner) -> None:
    from grounding.sim import Executor

    grasp = side_grasp(0.7, 0.2, 0.85)
    world = CollisionWorld(sim.robot)
    world.sync(sim)
    q = sim.robot.ik("right_arm", grasp, rng=np.random.default_rng(0), attempts=60, best_of=8,
                     accept=lambda q: world.check_arm("right_arm", q, allow=[("bottle", "right_arm/hand")]).ok)
    assert q is not None
    sim.set_arm_q("right_arm", q)
    sim.set_opening("right_arm", 0.06)
    Executor(sim).bind("right_arm", "bottle")
    goal = free_ik(sim, "right_arm", side_grasp(0.6, -0.25, 1.0))
    res = planner.plan(sim, "right_arm", goal, seed=1, allow=[("bottle", "table")])
    assert res.ok, res.reason
    assert planner.check_path({"right_arm": res.path}, step=0.002, allow=[("bottle", "table")]) is None


def test_failures_are_values(sim: SimScene, planner: MotionPlanner) -> None:
    inside = sim.robot.ik("right_arm", top_grasp(0.62, -0.1, 0.95), rng=np.random.default_rng(0))
    assert inside is not None
    res = planner.plan(sim, "right_arm", inside)
    assert res.status is MotionStatus.GOAL_IN_COLLISION and res.collision is not None
    assert res.collision.involves("wall") and "wall" in res.reason
    sim.set_arm_q("right_arm", inside)
    res = planner.plan(sim, "right_arm", sim.robot.arm("right_arm").home)
    assert res.status is MotionStatus.START_IN_COLLISION and "wall" in res.reason
    sim.set_arm_q("right_arm", sim.robot.arm("right_arm").home)
    res = planner.plan_to_pose(sim, "right_arm", top_grasp(0.6, 0.9, 0.9), rng=np.random.default_rng(0))
    assert res.status is MotionStatus.NO_IK and not res.ok and res.paths == {}


def test_cartesian_line(sim: SimScene, planner: MotionPlanner) -> None:
    q = free_ik(sim, "right_arm", side_grasp(0.55, -0.3, 0.85))
    sim.set_arm_q("right_arm", q)
    start = sim.robot.fk("right_arm", q)
    up = linear_poses(start, Pose((0.55, -0.3, 1.0), start.q))
    res = planner.cartesian(sim, "right_arm", up)
    assert res.ok, res.reason
    assert len(res.path) == len(up) + 1
    for row, pose in zip(res.path[1:], up):
        assert sim.robot.fk("right_arm", row).distance(pose)[0] < 0.002
    down = linear_poses(start, Pose((0.55, -0.3, 0.7), start.q))
    res = planner.cartesian(sim, "right_arm", down)
    assert res.status is MotionStatus.COLLISION and res.collision is not None and res.collision.involves("table")


def test_two_arms_follow_together(sim: SimScene, planner: MotionPlanner) -> None:
    poses = {}
    for arm, y in (("right_arm", -0.3), ("left_arm", 0.35)):
        q = free_ik(sim, arm, top_grasp(0.55, y, 1.0))
        sim.set_arm_q(arm, q)
        start = sim.robot.fk(arm, q)
        poses[arm] = linear_poses(start, Pose((start.p[0] + 0.1, start.p[1], start.p[2]), start.q), step=0.01)
    res = planner.follow(sim, poses)
    assert res.ok, res.reason
    assert set(res.paths) == {"right_arm", "left_arm"}
    assert len(res.paths["right_arm"]) == len(res.paths["left_arm"]) == len(poses["right_arm"]) + 1
    for arm in poses:
        assert sim.robot.fk(arm, res.paths[arm][-1]).distance(poses[arm][-1])[0] < 0.002
