"""Motion planning: collision-free around obstacles (post-checked), deterministic, bounded by work,
failures as values."""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
import typing
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest
from sim_fixtures import TABLE_TOP, bottle_geometry, box_geometry, side_grasp, table_geometry, top_grasp

from grounding.ops import Target, plan_to
from grounding.robot import OpContext, Robot
from grounding.sim import (CollisionWorld, MotionPlanner, MotionSafetyTimeout, MotionStatus, ObjectSpec, SimScene,
                           densify, linear_poses)
from grounding.simstate import SETTING_RANGES, Settings, Stats
from kb import GroundingError, load_kb, load_scene
from kb.pose import Pose
from reasoner.run import run_task

ROOT = Path(__file__).resolve().parents[2]


def wall_scene() -> SimScene:
    return SimScene("justin", [
        ObjectSpec("table", table_geometry(), Pose((0.8, 0, 0)), static=True),
        ObjectSpec("wall", box_geometry((0.25, 0.03, 0.3)), Pose((0.62, -0.1, TABLE_TOP)), static=True),
        ObjectSpec("bottle", bottle_geometry(), Pose((0.7, 0.2, TABLE_TOP)), mass=0.3),
    ])


@pytest.fixture()
def sim() -> SimScene:
    return wall_scene()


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


# -- bounded by work, not by the clock ---------------------------------------------------------

def around_the_wall(sim: SimScene) -> np.ndarray:
    """Put the right arm on one side of the wall; the goal on the other side."""
    start = free_ik(sim, "right_arm", top_grasp(0.6, -0.22, 0.9))
    sim.set_arm_q("right_arm", start)
    return free_ik(sim, "right_arm", top_grasp(0.6, 0.05, 0.9))


QUERY = """
import json, sys
sys.path.insert(0, {tests!r})
from test_motion import around_the_wall, wall_scene
from grounding.sim import MotionPlanner
sim = wall_scene()
goal = around_the_wall(sim)
res = MotionPlanner(sim.robot).plan(sim, "right_arm", goal, seed=5)
print(json.dumps({{"status": res.status.value, "checks": res.checks, "path": res.path.tolist()}}))
"""


def test_same_query_same_path_whatever_ran_before(sim: SimScene) -> None:
    """OMPL seeds every generator from one process-wide seed generator: a query alone in a fresh
    process and the same query after other plans (other seeds, other arms) give the same path."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, "-c", QUERY.format(tests=str(Path(__file__).parent))], env=env,
                         capture_output=True, text=True, check=True).stdout
    alone = json.loads(out.strip().splitlines()[-1])
    goal = around_the_wall(sim)
    planner = MotionPlanner(sim.robot)
    for seed in (1, 2):  # other planning first, in this process
        assert planner.plan(sim, "right_arm", goal, seed=seed).ok
    assert MotionPlanner(sim.robot).plan(sim, "left_arm", sim.robot.arm("left_arm").home, seed=3).ok
    after = planner.plan(sim, "right_arm", goal, seed=5)
    assert alone["status"] == "ok" and after.ok
    assert after.checks == alone["checks"] > 0
    assert after.path.tolist() == alone["path"]  # exactly the same floats


def test_a_failed_plan_costs_its_budget(sim: SimScene) -> None:
    goal = around_the_wall(sim)
    tight = MotionPlanner(sim.robot, budget=30)
    res = tight.plan(sim, "right_arm", goal, seed=3)
    assert res.status is MotionStatus.NO_PATH and res.paths == {}
    assert "within 30 collision checks" in res.reason
    assert 30 <= res.checks < 30 + 200  # the last extension may overrun; deterministically
    again = tight.plan(sim, "right_arm", goal, seed=3)
    assert (again.status, again.checks) == (res.status, res.checks)
    ample = MotionPlanner(sim.robot).plan(sim, "right_arm", goal, seed=3)
    assert ample.ok and 0 < ample.checks <= Settings().motion_budget


def test_the_safety_net_is_its_own_status(sim: SimScene) -> None:
    goal = around_the_wall(sim)
    res = MotionPlanner(sim.robot, safety_time=1e-9).plan(sim, "right_arm", goal, seed=3)
    assert res.status is MotionStatus.SAFETY_TIMEOUT and not res.ok and res.paths == {}
    assert "safety limit" in res.reason


def test_the_safety_net_aborts_an_operation_instead_of_failing_it(justin) -> None:  # type: ignore[no-untyped-def]
    specs = [ObjectSpec("table", table_geometry(), Pose((0.8, 0, 0)), static=True)]
    robot = Robot(justin, specs, settings=Settings(motion_safety_time=1e-9), stats=Stats())
    far = Target(top_grasp(0.6, -0.2, 1.0))
    with pytest.raises(MotionSafetyTimeout, match="safety net") as info:
        robot.run(robot.initial_state(), plan_to("right_arm", far), OpContext(np.random.default_rng(0)))
    assert info.value.arm == "right_arm" and info.value.limit == 1e-9


def test_a_run_stopped_by_the_safety_net_is_an_error_and_writes_no_failure() -> None:
    kb = load_kb(use_env=False)
    scene = load_scene(kb, ROOT / "scenes" / "pick_and_place_unreachable.yaml")
    assert scene.goal is not None
    before = sorted(map(str, kb.world.facts()))
    with pytest.raises(MotionSafetyTimeout, match=r"step 1 \(_object.pick small_bottle .*safety net"):
        run_task(kb, scene.goal, seed=0, settings={"execute": False, "motion_safety_time": 1e-9}, scene=scene.name)
    assert sorted(map(str, kb.world.facts())) == before  # no (unreachable ...) from an unanswered query


@pytest.mark.parametrize("bad", [0, -5, 2.5, "many", True])
def test_the_budget_setting_is_checked(bad: object) -> None:
    with pytest.raises(GroundingError, match="motion_budget must be a positive whole number"):
        Settings.from_dict({"motion_budget": bad})


@pytest.mark.parametrize("bad", [0, -1.0, "soon", False])
def test_the_safety_time_setting_is_checked(bad: object) -> None:
    with pytest.raises(GroundingError, match="motion_safety_time must be a positive number of seconds"):
        Settings.from_dict({"motion_safety_time": bad})


@pytest.mark.parametrize("name, bad, message", [
    ("max_attempts", -1, "max_attempts must be a positive whole number of alternatives, at most 10000, got -1"),
    ("faults", 5, "faults must be a probability from 0 to 1, got 5"),
    ("execute", "yes", "execute must be true or false, got 'yes'"),
    ("cartesian_reach", float("nan"), "cartesian_reach must be a number of metres, 0 or more, at most 10, got nan"),
    ("ik_attempts", 0, "ik_attempts must be a positive whole number of restarts, at most 1000, got 0"),
    ("max_recoveries", 1.5, "max_recoveries must be a whole number of recoveries, 0 or more, at most 1000, got 1.5"),
    ("place_samples", 99999999999999999999999, "place_samples must be a positive whole number of samples, at most 1000, "
     "got 99999999999999999999999"),
    ("motion_budget", float("inf"), "motion_budget must be a positive whole number of collision checks, at most "
     "10000000, got inf"),
    ("packing_gap", -1.0, "packing_gap must be a number of metres from 0 to 0.1, got -1.0"),
    ("packing_gap", float("inf"), "packing_gap must be a number of metres from 0 to 0.1, got inf"),
    ("packing_gap", -0.05999, "packing_gap must be a number of metres from 0 to 0.1, got -0.05999"),
    ("placement", "pack", "placement is one of uniform, packing, got 'pack'"),
    ("use_experience", 1, "use_experience must be true or false, got 1"),
    ("max_faults", -1, "max_faults must be a whole number of faults, 0 or more, at most 10000, got -1"),
    ("slip_probability", 2.0, "slip_probability must be a probability from 0 to 1, got 2.0"),
])
def test_every_setting_is_checked_for_its_type_and_range(name: str, bad: object, message: str) -> None:
    with pytest.raises(GroundingError, match=re.escape(f"setting {message}")):
        Settings.from_dict({name: bad})


def test_every_numeric_setting_has_a_range_and_the_defaults_are_in_it() -> None:
    from grounding.bodies.registry import BODY_SETTINGS, setting_types

    numeric = {n for n, (kind, _) in setting_types().items() if kind in (int, float)}
    assert numeric == set(SETTING_RANGES)  # one table: grounding's, the run's and the bodies' settings
    assert all(math.isfinite(high) for _, high, _, _ in SETTING_RANGES.values())  # every count bounded
    assert Settings.from_dict({}) == Settings()
    assert Settings.from_dict({n: b.default for n, b in BODY_SETTINGS.items()}) == Settings()


def test_an_unknown_setting_is_refused_by_the_library_too() -> None:
    with pytest.raises(GroundingError, match=r"^unknown setting 'place_sample' \(did you mean 'place_samples'\?\)"):
        Settings.from_dict({"place_sample": 3})


def test_a_body_setting_that_is_a_number_must_declare_its_range() -> None:
    from grounding.bodies.registry import declare_setting

    with pytest.raises(ValueError, match="a number needs a finite range"):
        declare_setting("some_count", int, 3, "a count without bounds")
    with pytest.raises(ValueError, match="its default fails its own check"):
        declare_setting("some_gap", float, 5.0, "a gap", low=0.0, high=1.0, what="a number of metres from 0 to 1")


def test_a_bad_setting_ends_the_run_before_any_work_and_writes_no_failure_fact() -> None:
    kb = load_kb(use_env=False)
    scene = load_scene(kb, ROOT / "scenes" / "pick_and_place.yaml")
    before = sorted(map(str, kb.world.facts()))
    with pytest.raises(GroundingError, match="setting max_attempts must be a positive whole number"):
        run_task(kb, scene.goal, seed=0, settings={"execute": False, "max_attempts": -1}, scene=scene.name)
    assert sorted(map(str, kb.world.facts())) == before and not kb.world.failures()


def test_a_used_up_attempt_budget_ends_the_run_without_a_failure_fact() -> None:
    """A budget says nothing about the geometry: a run that uses it up writes no fact (a huge place_samples
    used to spend the whole budget on one step and write a false (obstructs ...))."""
    kb = load_kb(use_env=False)
    scene = load_scene(kb, ROOT / "scenes" / "pick_and_place.yaml")
    before = sorted(map(str, kb.world.facts()))
    res = run_task(kb, scene.goal, seed=0, settings={"execute": False, "max_attempts": 1}, scene=scene.name)
    assert not res.success and res.ending == "budget_used_up"
    assert "no failure fact is written: the attempt budget (max_attempts) ran out" in res.message
    assert res.failures == () and not kb.world.failures() and sorted(map(str, kb.world.facts())) == before
