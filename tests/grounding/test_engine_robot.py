"""The robot's operations in a planning state: values with reasons, held objects, filter-first, scene building."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from sim_fixtures import TABLE_TOP, bottle_geometry, box_geometry, side_grasp, table_geometry

from grounding.ops import Target, bind, move_hand, plan_to, release, retreat
from grounding.robot import OPERATIONS, OpContext, Robot
from grounding.sim import ObjectSpec, RobotModel
from grounding.simstate import Settings, Stats
from grounding.world_scene import load_robot, object_specs
from kb import GroundingError, OntologyError, Pose, load_kb, load_scene
from kb.values import SupportArea

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "tests" / "fixtures"
SCENES = ROOT / "scenes"

ARM = "right_arm"
BOTTLE = Pose((0.62, -0.25, TABLE_TOP))
AT_BOTTLE = Pose((0.0, 0.0, 0.1)) * Pose.from_xyz_rpy((0, 0, 0), (0, 90, 0))  # side grasp along +x, in its frame
BEFORE = Pose((-0.12, 0.0, 0.1)) * Pose.from_xyz_rpy((0, 0, 0), (0, 90, 0))


@pytest.fixture(scope="module")
def robot(justin: RobotModel) -> Robot:
    specs = [ObjectSpec("table", table_geometry(), Pose((0.8, 0, 0)), static=True),
             ObjectSpec("bottle", bottle_geometry(0.03, 0.2), BOTTLE, mass=0.3),
             ObjectSpec("wall", box_geometry((0.3, 0.03, 0.35)), Pose((0.65, 0.1, TABLE_TOP)), static=True)]
    return Robot(justin, specs, supports={"table": SupportArea((0.6, 1.2), Pose((0, 0, TABLE_TOP)))},
                 settings=Settings(), stats=Stats())


def ctx(seed: int = 0, dry: bool = False) -> OpContext:
    return OpContext(np.random.default_rng(seed), dry)


def test_one_table_names_every_operation() -> None:
    assert set(OPERATIONS) == {"move_hand", "plan_to", "bind", "release", "squeeze", "follow", "retreat"}


def test_pick_carries_the_bottle_and_release_sets_it_down(robot: Robot) -> None:
    ops = (move_hand(ARM, 0.10), plan_to(ARM, Target(BEFORE, ref="bottle")), plan_to(ARM, Target(AT_BOTTLE, ref="bottle")),
           bind(ARM, "bottle"), move_hand(ARM, 0.05), retreat(ARM, (0.0, 0.0, 0.08)))
    start = robot.initial_state()
    sim = robot.simulate(start, ops, rng=np.random.default_rng(0), grasp="side")
    assert sim.ok, sim.reason
    assert [s.kind for s in sim.segments] == ["hand", "path", "path", "bind", "hand", "path"]
    lifted = sim.state.pose("bottle")
    assert lifted.p[2] == pytest.approx(TABLE_TOP + 0.08, abs=0.002)  # carried by the hand
    assert sim.state.holding(ARM) == ("bottle", "side")
    assert start.pose("bottle") == BOTTLE and not start.held  # states are values: the start is untouched
    goal = Pose((0.55, -0.35, TABLE_TOP + 0.004))
    down = robot.simulate(sim.state, (plan_to(ARM, Target(goal, moving="bottle")), release(ARM, "bottle")),
                          rng=np.random.default_rng(1))
    assert down.ok, down.reason
    placed = down.state.pose("bottle")
    assert placed.p == pytest.approx((0.55, -0.35, TABLE_TOP), abs=0.003)  # set down on the table's top
    assert not down.state.held


def test_a_pre_grasp_must_leave_the_fingers_clear(robot: Robot) -> None:
    grasp = (move_hand(ARM, 0.10), plan_to(ARM, Target(BEFORE, ref="bottle")),
             plan_to(ARM, Target(AT_BOTTLE, ref="bottle")), bind(ARM, "bottle"))
    wide = robot.simulate(robot.initial_state(), (*grasp, move_hand(ARM, 0.072), move_hand(ARM, 0.05)),
                          rng=np.random.default_rng(0))
    assert wide.ok, wide.reason  # closing on the 6 cm bottle from 7.2 cm: the last width may cut into it
    narrow = robot.simulate(robot.initial_state(), (*grasp, move_hand(ARM, 0.04), move_hand(ARM, 0.0)),
                            rng=np.random.default_rng(0))
    assert not narrow.ok and narrow.op_index == 4
    assert narrow.reason.startswith("pre-grasp opening 0.040 m: collision between right_arm_finger")
    assert narrow.reason.endswith(" and bottle")


def test_failures_are_values_that_say_why(robot: Robot) -> None:
    s = robot.initial_state()
    far = robot.run(s, plan_to(ARM, Target(Pose((1.6, -0.2, 0.9)))), ctx())
    assert not far.ok and far.reason.startswith("no IK for right_arm at (1.600, -0.200, 0.900)")
    inside = Pose((0.65, 0.1, TABLE_TOP + 0.15)) * Pose.from_xyz_rpy((0, 0, 0), (0, 90, 0))
    hit = robot.run(s, plan_to(ARM, Target(inside)), ctx())
    assert not hit.ok and "collision between right_arm" in hit.reason and "wall" in hit.reason
    assert robot.run(s, release(ARM, "bottle"), ctx()).reason == "right_arm does not hold bottle"
    assert robot.run(s, bind(ARM, "table"), ctx()).reason == "table is static; it cannot be held"
    assert "too far to hold it" in robot.run(s, bind(ARM, "bottle"), ctx()).reason
    held = robot.run(s, plan_to(ARM, Target(Pose((0.6, 0, 1.0)), moving="bottle")), ctx())
    assert held.reason == "right_arm does not hold bottle" and held.obj == "bottle"


def test_filter_first_rejects_before_any_motion_planning(robot: Robot) -> None:
    ops = (plan_to(ARM, Target(BEFORE, ref="bottle")), plan_to(ARM, Target(Pose((1.6, -0.2, 0.9)))))
    before = robot.stats.counts.get("motion", 0)
    sim = robot.simulate(robot.initial_state(), ops, rng=np.random.default_rng(0))
    assert not sim.ok and sim.phase == "filter" and sim.op_index == 1 and sim.reason.startswith("no IK")
    assert robot.stats.counts.get("motion", 0) == before  # the reachable first goal was not planned to


def test_opening_the_hand_into_an_obstacle_is_a_collision(robot: Robot) -> None:
    beside = side_grasp(0.62, BOTTLE.p[1] + 0.045, TABLE_TOP + 0.1)  # closed fingers just left of the bottle
    moved = robot.run(robot.initial_state(), move_hand(ARM, 0.0), ctx())
    there = robot.run(moved.state, plan_to(ARM, Target(beside)), ctx())
    assert there.ok, there.reason
    opened = robot.run(there.state, move_hand(ARM, 0.12), ctx())
    assert not opened.ok
    assert opened.reason == "opening the hand: collision between right_arm_finger2 and bottle"


def test_world_objects_without_geometry_are_an_error() -> None:
    kb = load_kb([FIXTURES / "grounding" / "ghost"], use_env=False)
    load_scene(kb, FIXTURES / "grounding" / "ghost.yaml")
    with pytest.raises(GroundingError, match=r"object 'ghost' \(a hologram\) has no geometry"):
        object_specs(kb)


def test_scene_specs_follow_the_world() -> None:
    kb = load_kb(use_env=False)
    load_scene(kb, SCENES / "pick_and_place.yaml")
    specs = {s.name: s for s in object_specs(kb)}
    assert set(specs) == {"table", "tray", "big_bottle", "small_bottle"}  # manipulators have no geometry
    assert specs["table"].static and not specs["tray"].static
    assert specs["small_bottle"].pose == kb.world.pose("small_bottle") and specs["big_bottle"].mass == 0.9


def test_a_robot_whose_urdf_does_not_load_names_the_file(tmp_path: Path) -> None:
    bad = tmp_path / "broken.urdf"
    bad.write_text("<robot name='broken'><link name='a'/><joint name='j' type='revolute'>")
    onto = tmp_path / "onto"
    onto.mkdir()
    (onto / "broken.ttl").write_text(f"""
@prefix pc: <https://w3id.org/pragmata/core#> .
@prefix p: <https://w3id.org/pragmata/object#> .
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
p:broken_bot a owl:Class ; rdfs:subClassOf p:_robot ; rdfs:label "broken_bot" ;
    pc:urdf "{bad}" ; pc:srdf "{tmp_path / 'broken.srdf'}" ;
    pc:manipulator [ a pc:Manipulator ; pc:name "arm" ; pc:class p:lwr_arm ; pc:rank 0 ;
                     pc:root "arm_link0" ; pc:tip "arm_palm" ; pc:gripperJoint [ a pc:GripperJoint ; pc:joint "f1" ; pc:open 0.06 ; pc:closed 0.0 ] ;
                     pc:fingerLink "f1", "f2" ;
                     pc:home [ a pc:JointValue ; pc:joint "arm_joint1" ; pc:value 0.0 ] ] ;
    pc:operation "move_hand", "plan_to" .
""")
    kb = load_kb([onto], use_env=False)
    with pytest.raises(OntologyError, match=r"broken\.urdf"):
        load_robot(kb, "broken_bot")
    with pytest.raises(GroundingError, match=r"robot 'r2d2'"):
        load_robot(kb, "r2d2")
