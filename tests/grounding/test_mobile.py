"""Mobile bases: described in Turtle, placed by sampling around the target, driven in physics.

One physics run per mobile robot (the mobile PR2 and the mobile justin fetching a block from one
table and placing it on a plate on a table 3 m away, seed 0); the failure case grounds without
executing, and the description tests only read the processed files.
"""

from __future__ import annotations

import dataclasses
import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from grounding.animate import following
from grounding.base import StanceSettings, reach, shoulder, stances
from grounding.render import VIEWS, Camera
from grounding.reasons import Reason
from grounding.replay import final_poses, final_robot_mismatch, replay
from grounding.sim import RobotModel
from grounding.trace import validate
from grounding.view3d import base_path
from grounding.world_scene import load_robot
from kb import KnowledgeBase, Pose, RobotError, load_kb, load_scene
from kb.typedform import new_turtle
from reasoner.run import RunResult, run_task

ROOT = Path(__file__).resolve().parents[2]
SCENE = ROOT / "scenes" / "two_tables.yaml"
GOAL = "(on b1 plate)"
BASE = ("pragmata_base_x", "pragmata_base_y", "pragmata_base_yaw")

TETHERED = """\
@prefix pc:   <https://w3id.org/pragmata/core#> .
@prefix p:    <https://w3id.org/pragmata/object#> .
@prefix owl:  <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .

p:pr2_tethered a owl:Class ; rdfs:subClassOf p:pr2 ; rdfs:label "pr2_tethered" ;
    pc:mobileBase [ a pc:MobileBase ; pc:baseBounds {bounds} ; pc:baseSpeed [ a pc:Speed ; pc:linear 1.0 ; pc:angular 1.0 ] ] .
"""


def tethered(tmp_path: Path, bounds: str, on: dict[str, str], *, far: float = 3.0) -> KnowledgeBase:
    """A kb with the PR2 on a short tether (``bounds``: its pc:baseBounds) and two tables, the second ``far``
    metres away; ``on``: the block's and the plate's ``"table: at"``."""
    (tmp_path / "tethered.ttl").write_text(TETHERED.format(bounds=new_turtle("baseBounds", bounds)))
    classes = {"b1": "tamp_block", "plate": "plate"}
    scene = tmp_path / "tethered.yaml"
    scene.write_text("robot: pr2_mobile\ngoal: (on b1 plate)\nobjects:\n"
                     "  table1: {class: tamp_table, pose: {x: 0.78, y: 0, z: 0}}\n"
                     f"  table2: {{class: tamp_table, pose: {{x: 0.78, y: {far}, z: 0}}}}\n"
                     + "".join(f"  {name}: {{class: {classes[name]}, on: {where.split(':')[0]}, at: "
                               f"{where.split(':', 1)[1].strip()}}}\n" for name, where in on.items()))
    kb = load_kb([tmp_path], use_env=False)
    load_scene(kb, scene, robot="pr2_tethered")
    return kb


@pytest.fixture(scope="module")
def mobile() -> RobotModel:
    return load_robot(load_kb(use_env=False), "pr2_mobile")


@pytest.fixture(scope="module", params=[("pr2_mobile", "r_arm"), ("justin_mobile", "right_arm")],
                ids=["pr2_mobile", "justin_mobile"])
def fetched(request: pytest.FixtureRequest) -> tuple[object, RunResult, str]:
    robot, arm = request.param
    kb = load_kb(use_env=False)
    load_scene(kb, SCENE, robot=robot)
    return kb, run_task(kb, GOAL, seed=0, scene="two_tables"), arm


def test_the_description_adds_planar_joints_to_the_urdf(mobile: RobotModel) -> None:
    assert mobile.base_joints == BASE and mobile.mobile
    root = ET.parse(mobile.urdf).getroot()
    joints = {j.get("name"): j for j in root.findall("joint")}
    kinds = [joints[n].get("type") for n in BASE]
    assert kinds == ["prismatic", "prismatic", "revolute"]
    x = joints["pragmata_base_x"].find("limit")
    assert x is not None and (float(x.get("lower", 0)), float(x.get("upper", 0))) == (-5.0, 5.0)
    assert float(x.get("velocity", 0)) == 1.0  # pc:baseSpeed
    assert joints["pragmata_base_yaw"].find("child").get("link") == "base_footprint"  # type: ignore[union-attr]
    # it starts at the PR2's pc:basePose, and the arms' kinematics follow the base
    start = dict(zip(BASE, mobile.arm("base").home))
    assert start == pytest.approx({"pragmata_base_x": 0.05, "pragmata_base_y": 0.0, "pragmata_base_yaw": 0.0})
    q = mobile.arm("r_arm").home
    here = mobile.fk("r_arm", q)
    moved = mobile.fk("r_arm", q, base={"pragmata_base_x": 1.05, "pragmata_base_y": 2.0,
                                        "pragmata_base_yaw": math.pi / 2})
    # turned by 90 degrees about the base origin and shifted: (x, y) -> (1.05 - y, 2 + x - 0.05)
    assert moved.p == pytest.approx((1.05 - here.p[1], 2.0 + here.p[0] - 0.05, here.p[2]), abs=1e-6)
    fixed = load_robot(load_kb(use_env=False), "pr2")
    assert fixed.base_joints == () and "base" not in fixed.manipulators
    assert fixed.fk("r_arm", q).distance(here)[0] < 1e-6  # the fixed PR2 is the same robot standing still


@pytest.mark.parametrize("statement, kind", [('pc:baseBounds [ a pc:Bounds ; pc:xmin 1.0 ; pc:ymin -1.0 ; pc:xmax -1.0 ; pc:ymax 2.0 ]', "malformed"),
                                             ('pc:baseBounds [ a pc:Bounds ; pc:xmin -1.0 ; pc:ymin -1.0 ; pc:xmax 1.0 ; pc:ymax 2.0 ] ; pc:baseSpeed [ a pc:Speed ; pc:linear 0.0 ; pc:angular 1.0 ]', "malformed"),
                                             ('pc:baseSpeed [ a pc:Speed ; pc:linear 1.0 ; pc:angular 1.0 ]', "missing_statement")])
def test_a_malformed_mobile_base_is_refused_at_its_line(statement: str, kind: str, tmp_path: Path) -> None:
    ttl = tmp_path / "bad.ttl"
    ttl.write_text(TETHERED.replace('pc:baseBounds {bounds} ; pc:baseSpeed [ a pc:Speed ; pc:linear 1.0 ; pc:angular 1.0 ]', statement))
    kb = load_kb([tmp_path], use_env=False)
    with pytest.raises(RobotError) as err:
        kb.robot("pr2_tethered")
    assert err.value.kind == kind and Path(err.value.path) == ttl and err.value.line == 7


def test_stances_ring_the_target_within_bounds_nearest_first(mobile: RobotModel) -> None:
    goal = Pose((0.65, 2.94, 0.87))
    here = (0.05, 0.0, 0.0)
    a = stances(mobile, "r_arm", goal, here, np.random.default_rng(0))
    assert a == stances(mobile, "r_arm", goal, here, np.random.default_rng(0))  # seeded
    assert a != stances(mobile, "r_arm", goal, here, np.random.default_rng(1))
    assert 0 < len(a) <= 8
    length, (sx, sy, sz) = reach(mobile, "r_arm"), shoulder(mobile, "r_arm")
    assert 0.9 < length < 1.2  # the PR2 arm's chain, shoulder to tool frame
    drive = [math.hypot(x - here[0], y - here[1]) for x, y, _ in a]
    assert drive == sorted(drive) or all(d1 <= d2 + 0.3 * 2 * math.pi for d1, d2 in zip(drive, drive[1:]))
    for x, y, yaw in a:
        c, s = math.cos(yaw), math.sin(yaw)
        px, py = x + c * sx - s * sy, y + s * sx + c * sy  # the shoulder, in the world
        d = math.dist((px, py, sz), goal.p)
        assert any(abs(d - f * length) < 1e-6 for f in (0.55, 0.7))
        ahead = (goal.p[0] - px) * c + (goal.p[1] - py) * s
        assert ahead == pytest.approx(math.hypot(goal.p[0] - px, goal.p[1] - py), abs=1e-6)  # facing it


def test_a_mobile_robot_drives_to_the_far_table_and_places_the_block(
        fetched: tuple[object, RunResult, str]) -> None:
    kb, res, arm = fetched
    assert res.success, res.message
    assert [str(s) for s in res.steps] == [f"_object.pick b1 {arm} table1", f"_object.place b1 plate {arm}"]
    assert ("on", "b1", "plate") in kb.world.facts()  # type: ignore[attr-defined]
    (plan,) = res.trace.plans
    pick = next(a for a in plan.attempts if a.ok and a.step == 0)
    place = next(a for a in plan.attempts if a.ok and a.step == 1)
    assert "base" not in pick.params  # the block is within reach where the robot stands
    x, y, yaw = place.params["base"]
    assert 2.0 < y < 2.9 and -0.5 < x < 0.5 and place.params["stance"] >= 1  # before the second table
    assert place.params["parked"] == [arm]
    assert res.final_robot["pragmata_base_y"] == pytest.approx(y, abs=1e-3)
    # the keyframes that films and the 3D view draw carry the base's joints: the drive is one of them
    k = next(i for i, label in enumerate(res.motion_labels) if label == "2 place: move_base")
    assert res.motion[k - 1][0]["pragmata_base_y"] < 0.5 and \
        res.motion[k][0]["pragmata_base_y"] == pytest.approx(y, abs=1e-3)
    # the film's view follows the base: after the drive it looks at the second table
    view = following("front_left", res.motion[k][0])
    assert isinstance(view, Camera) and view.target[1] == pytest.approx(VIEWS["front_left"].target[1] + y, abs=1e-3)
    assert following("front_left", {"r_shoulder_pan_joint": 0.0}) == "front_left"  # a robot that stands still
    data = json.loads(json.dumps(res.trace.to_json()))
    validate(data)
    drives = [s for s in data["motion"]["segments"] if s["op"] == "move_base"]
    (drive,) = drives
    assert drive["kind"] == "path" and drive["arms"] == ["base"] and drive["step"] == 1
    rows = drive["rows"]["base"]
    start = kb.robot(kb.world.robot()).base  # type: ignore[attr-defined]  # where pc:basePose stands it
    assert rows[0] == pytest.approx([start.p[0], start.p[1], math.radians(start.rpy_deg()[2])], abs=1e-6)
    assert rows[-1][1] == pytest.approx(y, abs=1e-3)
    # executed in physics: the measured base joints followed the path and ended where it ends
    measured = drive["measured"]["positions"]["base"]
    assert measured[-1] == pytest.approx(rows[-1], abs=0.01) and drive["measured"]["max_error"] < 0.02
    frames = replay(data)  # the trace alone rebuilds the drive: the block rides to the plate
    assert final_robot_mismatch(data, frames) == []
    # the 3D view's camera follows the base as the films' does: from where it started to before the plate
    path = base_path(frames)
    assert path is not None and path[0] == pytest.approx(rows[0][:2], abs=1e-3)
    assert path[-1] == pytest.approx([res.final_robot["pragmata_base_x"], y], abs=1e-3)
    assert base_path([dataclasses.replace(f, robot={k: v for k, v in f.robot.items() if k not in BASE})
                      for f in frames[:3]]) is None  # a robot that stands still: the camera stays put
    assert final_poses(frames)["b1"].distance(kb.world.pose("b1"))[0] < 1e-3  # type: ignore[attr-defined]
    parks = [s for s in data["motion"]["segments"] if s["op"] == "park" and s["step"] == 1]
    assert parks and parks[0]["arms"] == [arm]  # the arm holding the block goes to its travel pose first
    assert res.execution is not None and res.execution.deviations["b1"][0] < 0.02
    assert res.stats is not None and res.stats.counts["base_motion_checks"] > 0


@pytest.mark.parametrize("tries", [None, 1])
def test_no_base_pose_that_works_is_a_failure_fact_saying_what_was_tried(tmp_path: Path, tries: int | None) -> None:
    # the block on the far table, which the base cannot get near: every pick needs a base pose
    kb = tethered(tmp_path, "-1 -1 1 2.3", {"plate": "table1: {x: 0.7, y: 0}", "b1": "table2: {x: 0.62, y: 2.8}"})
    given = {} if tries is None else {"stance_tries": tries}  # --set stance_tries=N bounds the poses tried
    res = run_task(kb, GOAL, seed=0, max_replans=0, settings={"execute": False, **given})
    assert not res.success and res.failures == (("unreachable", "b1", "l_arm"),)
    (failure,) = kb.world.failures()
    assert failure.reason.kind == "out_of_reach" and failure.step == 1
    assert "no base pose lets l_arm reach b1" in failure.reason.text
    picks = res.trace.plans[0].attempts
    assert picks and all(a.step == 0 and not a.ok for a in picks)
    heads = [a for a in picks if "of" not in a.params]  # each grasp where the robot stands ...
    for head in heads:  # ... then from every base pose, each an attempt of its own with its reason
        mine = [a for a in picks if a.params.get("of") == head.id]
        assert "base" not in head.params and head.why is not None and head.why.kind != "no_stance"
        assert [a.params["stance"] for a in mine] == list(range(1, len(mine) + 1))
        for a in mine:  # within the bounds the base stands in the table (its pair), or the block is too far
            assert a.alternative == head.alternative and len(a.params["base"]) == 3 and a.why is not None
            assert a.why.kind == "no_ik" or a.why.kind == "collision" and a.why.pair is not None
        assert tries == 1 or any(a.why.kind == "collision" for a in mine if a.why is not None)
        # by default every candidate within the bounds is tried; --set stance_tries=1: one
        assert len(mine) == 1 if tries == 1 else 1 < len(mine) <= StanceSettings.tries
        record = (mine or [head])[-1].params["stances"]  # the alternative's last attempt: what it tried, as data
        assert record["tried"] == len(mine) and record["status"] in {a.why.family for a in mine if a.why is not None}
        assert [p[3:] for p in record["poses"]] == [[a.why.family, a.id] for a in mine if a.why is not None]
        why = Reason.from_json(record["failure"])  # the alternative's one failure: no base pose works
        assert why.kind == "no_stance" and why.family == "out_of_reach" and why.value == len(mine)
        assert why.status == record["status"] and why.detail.count("deg) ") == len(mine)  # each pose, how it failed
    assert len(picks) == sum(1 + len([a for a in picks if a.params.get("of") == h.id]) for h in heads)
    # the failure fact's alternatives are the grasps, each with that failure
    assert [t.reason.kind for t in failure.tried if t.reason is not None] == ["out_of_reach"] * len(heads)
    assert [t.attempt for t in failure.tried] == [h.id for h in heads]


@pytest.mark.parametrize("backtrack", [True, False], ids=["stance_backtrack", "default"])
def test_when_a_later_step_fails_the_step_before_goes_on_to_its_next_base_pose(tmp_path: Path,
                                                                               backtrack: bool) -> None:
    """Base poses are alternatives of their own: the pick works where the robot stands, the place finds no base
    pose within the bounds. With ``stance_backtrack`` going back tries the same grasp from the pick's next base
    pose before the body's next grasp; by default the body's next grasp comes next (one base pose a grasp, one
    placement sample; the budget ends the search)."""
    kb = tethered(tmp_path, "-1 -1 1 1", {"b1": "table1: {x: 0.58, y: -0.2}", "plate": "table2: {x: 0.7, y: 3.5}"},
                  far=3.5)
    res = run_task(kb, GOAL, seed=0, max_replans=0, settings={
        "execute": False, "stance_tries": 1, "place_samples": 1, "max_attempts": 3, "stance_backtrack": backtrack})
    assert not res.success
    picks = [a for a in res.trace.plans[0].attempts if a.step == 0]
    places = [a for a in res.trace.plans[0].attempts if a.step == 1]
    assert [a.ok for a in picks] == [True, True]  # where it stands, then the same grasp from a base pose
    here, then = picks
    assert "base" not in here.params  # each place from its pick (the budget stops the default's second place)
    assert [a.parent for a in places] == ([here.id, then.id] if backtrack else [here.id])
    for a in places:  # no base pose near the plate lies within the bounds
        why = Reason.from_json(a.params["stances"]["failure"])
        assert not a.ok and why.kind == "no_stance" and why.value == 0
    if backtrack:  # the same grasp, from its first base pose
        assert then.params["of"] == here.id and then.params["stance"] == 1 and then.alternative == here.alternative
        assert "base pose 1 at (" in res.trace.plans[0].tree()  # the tree shows where the base stood
    else:  # the body's next grasp, where the robot stands
        assert "base" not in then.params and then.alternative != here.alternative


def test_blocked_with_the_tables_apart_names_the_blocker_seen_from_where_the_arm_reaches() -> None:
    """PDDLStream's ``blocked`` in its own layout (scenes/blocked_mobile.yaml, the target 2 m from where the robot
    starts): out of reach where it stands, and at the base poses before the table the target's grasps hit the
    walls or the blocker. That collision, not "no base pose", is the failure: the planner moves the blocker."""
    kb = load_kb(use_env=False)
    load_scene(kb, ROOT / "scenes" / "blocked_mobile.yaml", robot="justin_mobile")
    assert kb.world.base_pose().p == pytest.approx((2.5, 0.0, 0.0))  # the layout's start, 2 m before the table
    res = run_task(kb, "(on target wide_plate)", seed=0, max_replans=1, settings={"execute": False})
    assert res.success and res.failures == (("obstructs", "blocker", "target", "counter"),)
    assert [str(s) for s in res.steps][:2] == ["_object.pick blocker left_arm counter",
                                              "_object.place blocker wide_plate left_arm"]
    first, second = res.trace.plans
    heads = [a for a in first.attempts if "of" not in a.params]
    assert heads and all(not a.ok for a in first.attempts)
    for head in heads:  # each grasp failed where it stands and at every base pose; the one failure: a collision
        last = [a for a in first.attempts if a.id == head.id or a.params.get("of") == head.id][-1]
        assert Reason.from_json(last.params["stances"]["failure"]).kind == "collision"  # the base poses, as data
    pick = next(a for a in second.attempts if a.ok)
    x, y, yaw = pick.params["base"]  # it drove to the first table (x = 4.5 m; its near edge at 4.2 m)
    assert 3.0 < x < 4.2 and abs(y) < 1.0
