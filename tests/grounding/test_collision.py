"""Collision checks: the colliding bodies are named, allowed contacts are excluded, the world is untouched."""

from __future__ import annotations

import numpy as np
import pytest
from sim_fixtures import TABLE_TOP, bottle_geometry, box_geometry, dispenser_geometry, side_grasp, table_geometry, top_grasp

from grounding.sim import CollisionStatus, CollisionWorld, Executor, ObjectSpec, SimScene, check_scene
from kb.errors import GroundingError
from kb.pose import Pose


@pytest.fixture()
def sim() -> SimScene:
    return SimScene("justin", [
        ObjectSpec("table", table_geometry(), Pose((0.8, 0, 0)), static=True),
        ObjectSpec("bottle", bottle_geometry(), Pose((0.65, -0.2, TABLE_TOP)), mass=0.3),
        ObjectSpec("dispenser", dispenser_geometry(), Pose((0.65, 0.25, TABLE_TOP)), static=True),
    ])


def ik(sim: SimScene, arm: str, pose: Pose, world: CollisionWorld | None = None,
       allow: tuple = ()) -> np.ndarray:
    """An IK solution; with ``world``, one free of collisions other than those allowed."""
    accept = None if world is None else (lambda q: world.check_arm(arm, q, allow=allow).ok)
    q = sim.robot.ik(arm, pose, rng=np.random.default_rng(0), attempts=60, best_of=8, accept=accept)
    assert q is not None
    return q


def test_home_is_free(sim: SimScene) -> None:
    res = check_scene(sim)
    assert res.ok and res.status is CollisionStatus.FREE and res.pairs == ()


def test_reports_the_colliding_object(sim: SimScene) -> None:
    q = ik(sim, "right_arm", top_grasp(0.65, -0.2, 0.9))  # palm inside the bottle's top
    world = CollisionWorld(sim.robot)
    world.sync(sim)
    res = world.check_arm("right_arm", q)
    assert res.status is CollisionStatus.COLLISION
    assert res.involves("bottle")
    assert "bottle collides with right_arm_palm" in res.reason or res.pair == ("bottle", "right_arm_palm")


def test_allow_excludes_contacts_by_design(sim: SimScene) -> None:
    q = ik(sim, "right_arm", top_grasp(0.65, -0.2, 0.9))
    world = CollisionWorld(sim.robot)
    world.sync(sim)
    assert world.check_arm("right_arm", q, allow=[("bottle", "right_arm/hand")]).ok
    assert world.check_arm("right_arm", q, allow=["bottle"]).ok
    assert not world.check_arm("right_arm", q).ok  # the allowance ended with the check
    with pytest.raises(GroundingError, match="cannot allow collisions of 'cup'"):
        world.check_arm("right_arm", q, allow=["cup"])


def test_articulated_parts_are_named_and_excludable(sim: SimScene) -> None:
    q = ik(sim, "left_arm", top_grasp(0.65, 0.25, 0.97))  # fingers around the pump, palm on it
    world = CollisionWorld(sim.robot)
    world.sync(sim)
    res = world.check_arm("left_arm", q)
    assert any("dispenser/pump" in p for p in res.pairs)
    assert world.check_arm("left_arm", q, allow=[("dispenser/pump", "left_arm/hand"),
                                                 ("dispenser", "left_arm/hand")]).ok


def test_other_arm_is_an_obstacle(sim: SimScene) -> None:
    world = CollisionWorld(sim.robot)
    world.sync(sim)
    right = ik(sim, "right_arm", side_grasp(0.6, 0.0, 1.05), world)
    world.set_arm_q("right_arm", right)
    assert world.check().ok
    left = ik(sim, "left_arm", side_grasp(0.6, 0.02, 1.05))  # the same spot
    res = world.check_arm("left_arm", left)
    assert any({a.split("_")[0], b.split("_")[0]} == {"left", "right"} for a, b in res.pairs)


def test_held_object_collides_and_check_leaves_scene_untouched(sim: SimScene) -> None:
    grasp = side_grasp(0.65, -0.2, 0.85)
    free = CollisionWorld(sim.robot)
    free.sync(sim)
    q = ik(sim, "right_arm", grasp, free, allow=(("bottle", "right_arm/hand"),))
    sim.set_arm_q("right_arm", q)
    sim.set_opening("right_arm", 0.06)
    Executor(sim).bind("right_arm", "bottle")
    before = {n: sim.get_pose(n) for n in sim.objects}, sim.robot_values()
    world = CollisionWorld(sim.robot)
    world.sync(sim)
    assert set(world.held) == {"bottle"}
    res = world.check()
    assert res.pairs == (("bottle", "table"),)  # held, standing on the table; its own hand is exempt
    assert world.check(allow=[("bottle", "table")]).ok
    into = ik(sim, "right_arm", side_grasp(0.65, 0.25, 0.85))  # carry the bottle into the dispenser
    assert ("bottle", "dispenser") in world.check_arm("right_arm", into, allow=[("bottle", "table")]).pairs
    assert {n: sim.get_pose(n) for n in sim.objects} == before[0]
    assert sim.robot_values() == before[1]


def test_padding_grows_objects(sim: SimScene) -> None:
    sim.add_object(ObjectSpec("post", box_geometry((0.05, 0.3, 0.3)), Pose((0.45, -0.4, TABLE_TOP)), static=True))
    exact, padded = CollisionWorld(sim.robot), CollisionWorld(sim.robot, padding=0.01)
    exact.sync(sim)
    padded.sync(sim)
    q = ik(sim, "right_arm", side_grasp(0.45 - 0.025 - 0.02 - 0.005, -0.4, 0.85), exact)  # fingertips 5 mm short
    assert exact.check_arm("right_arm", q).ok
    assert padded.check_arm("right_arm", q).involves("post")


def test_a_second_sync_keeps_what_did_not_move_and_rebuilds_what_did(sim: SimScene) -> None:
    q = ik(sim, "right_arm", top_grasp(0.65, -0.2, 0.9))  # palm inside the bottle's top
    world = CollisionWorld(sim.robot)
    world.sync(sim)
    assert world.rebuilt == 3 and not world.check_arm("right_arm", q).ok
    world.sync(sim)
    assert (world.syncs, world.rebuilt) == (2, 3) and not world.check_arm("right_arm", q).ok
    sim.set_pose("bottle", Pose((0.65, 0.0, TABLE_TOP)))
    world.sync(sim)
    assert world.rebuilt == 4 and world.check_arm("right_arm", q).ok  # the moved bottle was built again
    Executor(sim).bind("right_arm", "bottle", constraint=False)  # held: rides with the hand
    world.sync(sim)
    assert world.rebuilt == 5 and world.held.keys() == {"bottle"}
    sim.remove_object("bottle")
    world.sync(sim)
    assert world.rebuilt == 5 and not world.held and world.check_arm("right_arm", q).ok


def test_only_what_the_arm_moves_is_checked_within_only_moving_and_everything_again_after(sim: SimScene) -> None:
    world = CollisionWorld(sim.robot)
    world.sync(sim)
    bottle = ik(sim, "right_arm", top_grasp(0.65, -0.2, 0.9), world, allow=(("bottle", "right_arm"),))  # palm in it
    into = ik(sim, "left_arm", side_grasp(0.65, 0.25, 0.95))  # the left hand inside the dispenser
    world.set_arm_q("left_arm", into)
    assert world.check().involves("dispenser")
    with world.only_moving(["right_arm"]) as narrowed:
        assert narrowed and {"right_arm_link7", "right_arm_link3"} <= world.moving_names(["right_arm"])
        assert world.check().ok  # the left arm does not move with the right: its pairs are not checked
        assert world.check_arm("right_arm", bottle).pairs[0][0] == "bottle"  # what the right arm moves is
    assert world.check().involves("dispenser")  # every pair again, as before
    assert world.moving_names(["no_such_arm"]) is None


def test_a_path_check_names_the_first_collision_as_a_check_of_every_row_does(sim: SimScene) -> None:
    from grounding.sim import MotionPlanner
    from grounding.sim.motion import densify

    planner = MotionPlanner(sim.robot, check_step=0.02)
    planner.sync(sim)
    start = np.asarray(sim.arm_q("right_arm"))
    through = ik(sim, "right_arm", top_grasp(0.65, -0.2, 0.9), planner.exact, allow=(("bottle", "right_arm"),))
    beyond = ik(sim, "right_arm", side_grasp(0.45, -0.45, 0.95))
    for path in (np.vstack([start, beyond]), np.vstack([start, through, beyond])):
        rows = densify(path, planner.check_step)
        first = next((r for r in (planner.exact.check_arm("right_arm", row) for row in rows) if not r.ok), None)
        assert planner.check_path({"right_arm": path}) == first
    assert first is not None  # the second path collides (the arm meets the torso before the bottle)
