"""The paper's experiments end to end (section V): plan, ground with backtracking, execute in SAPIEN.

One seeded run per scene and robot (module-scoped fixtures), real physics, no
time limits. Each test checks an outcome of the paper: the plan's steps, the
backtracking of the dispenser run from ``_dispenser.serve`` into the bowl's
``pick`` until a grasp from the side is chosen, the facts in the world graph
afterwards, the joints of the dispenser's pump and the shear really moving in
the physics, final object poses that do not interpenetrate in SAPIEN, and the
plans or "no plan" messages of the single-arm robot.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterator

import pytest

from grounding.sim import SimScene
from grounding.world_scene import load_robot, object_specs, robot_of
from kb import KnowledgeBase
from paper_runs import Run, run_scene

#: deepest interpenetration (m) accepted between two objects at their final poses
PENETRATION = 0.002


def overlaps(kb: KnowledgeBase) -> list[tuple[str, str, float]]:
    """Pairs of bodies (objects, and objects with the robot at home) interpenetrating at the world's poses."""
    sim = SimScene(load_robot(kb, robot_of(kb)), object_specs(kb))
    sim.step()
    robot = set(sim.robot.link_names)
    out = []
    for c in sim.scene.get_contacts():
        a, b = c.bodies[0].entity.name, c.bodies[1].entity.name
        if a in robot and b in robot:
            continue
        depth = min(p.separation for p in c.points)
        if depth < -PENETRATION:
            out.append((a, b, depth))
    return out


def approach(kb: KnowledgeBase, obj: str, grasp: str) -> str:
    """``above`` or ``side``: the direction a grasp approaches ``obj`` from (its tool ``z`` in the object frame)."""
    g = next(g for g in kb.get_prop(obj, "graspSet", key="two_finger") if g.name == grasp)
    z = float(g.grasp_frame.rotation()[2, 2])
    return "above" if z < -0.9 else "side" if abs(z) < 0.1 else "oblique"


def scene_fixture(scene: str, robot: str | None = None) -> Any:
    @pytest.fixture(scope="module")
    def fixture() -> Iterator[Run]:
        yield run_scene(scene, robot)

    return fixture


bottle = scene_fixture("serve_ketchup_bottle")
dispenser = scene_fixture("serve_ketchup_dispenser")
ribbon = scene_fixture("cut_ribbon")
both = scene_fixture("serve_ketchup_both")
both_one_arm = scene_fixture("serve_ketchup_both", "single_arm")


@pytest.fixture(scope="module")
def pick_place(pick_and_place_run: Run) -> Run:
    """The session's run of the pick-and-place scene (tests/conftest.py; tests/reasoner/test_run.py reads it too)."""
    return pick_and_place_run


# -- serve ketchup with a squeeze bottle --------------------------------------------------------
def test_bottle_plan_and_facts(bottle: Run) -> None:
    assert bottle.result.success, bottle.result.message
    assert bottle.steps() == ["_object.pick ketchup_bottle right_arm table",
                              "_squeeze_bottle.serve ketchup_bottle bowl ketchup right_arm"]
    assert bottle.holds("filled", "bowl", "ketchup")
    assert not bottle.holds("filled", "ketchup_bottle", "ketchup")
    assert bottle.result.execution is not None and bottle.result.execution.ok
    assert overlaps(bottle.kb) == []


# -- serve ketchup with a dispenser: backtracking into the bowl's pick ----------------------------
def test_dispenser_plan_and_facts(dispenser: Run) -> None:
    assert dispenser.result.success, dispenser.result.message
    assert dispenser.steps() == ["_object.pick bowl right_arm table",
                                 "_dispenser.serve ketchup_dispenser bowl ketchup right_arm left_arm"]
    assert dispenser.holds("filled", "bowl", "ketchup")
    assert not dispenser.holds("filled", "ketchup_dispenser", "ketchup")
    assert overlaps(dispenser.kb) == []


def test_dispenser_backtracks_into_pick_until_a_side_grasp(dispenser: Run) -> None:
    assert dispenser.result.success, dispenser.result.message
    trace = dispenser.result.trace
    attempts = trace.plans[-1].attempts
    templates = [a.template for a in attempts]
    failed_serves = [i for i, a in enumerate(attempts) if a.template == "_dispenser.serve" and not a.ok]
    assert failed_serves, "no serve attempt failed"
    assert any(t == "_object.pick" for t in templates[failed_serves[0] + 1:]), "no backtrack from serve to pick"
    assert trace.backtracks >= 1
    tried = [a.params["grasp"] for a in attempts if a.template == "_object.pick"]
    style = [approach(dispenser.kb, "bowl", g) for g in tried]
    assert style[0] == "above" and "side" in style  # the grasps from above come first ...
    assert style.index("side") > max(i for i, s in enumerate(style) if s == "above")
    chosen = {item["template"]: item["params"] for item in trace.learned}
    assert approach(dispenser.kb, "bowl", chosen["_object.pick"]["grasp"]) == "side"  # ... the last from the side
    assert chosen["_object.pick"]["grasp"] == tried[-1]
    for i in failed_serves:  # every failed serve: the hand holding the bowl hit the dispenser
        assert "ketchup_dispenser" in attempts[i].reason and "right_arm" in attempts[i].reason


def test_dispenser_pump_is_pressed_in_the_physics(dispenser: Run) -> None:
    stroke = float(dispenser.kb.get_prop("ketchup_dispenser", "pumpStroke"))
    rest = dispenser.kb.get_prop("ketchup_dispenser", "joint", key="pump_joint").rest
    low, high = dispenser.joint_range("ketchup_dispenser", "pump_joint")
    assert high == pytest.approx(rest + stroke, abs=0.005)  # pressed down by the stroke ...
    last = dispenser.joints[-1]["ketchup_dispenser"]["pump_joint"]
    assert last == pytest.approx(rest, abs=0.005)  # ... and back up (the spring; it sags 3 mm)


# -- cut a ribbon with a hedge shear ----------------------------------------------------------
def test_ribbon_plan_and_facts(ribbon: Run) -> None:
    assert ribbon.result.success, ribbon.result.message
    steps = ribbon.steps()
    assert len(steps) == 2 and steps[0].startswith("_object.pick hedge_shear ")
    assert steps[1].startswith("_shear.cut hedge_shear ribbon ")
    assert ribbon.holds("cut", "ribbon")
    assert not ribbon.kb.world.has_pose("ribbon")  # the cut took it out of the world geometrically
    assert overlaps(ribbon.kb) == []


def test_ribbon_shear_opens_and_closes_in_the_physics(ribbon: Run) -> None:
    art = ribbon.kb.get_prop("hedge_shear", "articulation")
    low, high = ribbon.joint_range("hedge_shear", art.joint)
    assert low == pytest.approx(art.open, abs=0.08)  # both hands opened the blades ...
    last = ribbon.joints[-1]["hedge_shear"][art.joint]
    assert last == pytest.approx(art.closed, abs=0.03)  # ... and closed them on the ribbon
    cut = next(item for item in ribbon.result.trace.learned if item["template"] == "_shear.cut")
    assert cut["params"]["handle_grasp"] == "handle2_under"  # the cut-tagged grasp of the other handle


# -- both containers: a dual-arm robot may use either, a single-arm one only the bottle -------------
def test_both_containers_dual_arm(both: Run) -> None:
    assert both.result.success, both.result.message
    serve = both.steps()[-1]
    assert serve.startswith(("_squeeze_bottle.serve ketchup_bottle bowl", "_dispenser.serve ketchup_dispenser bowl"))
    assert both.holds("filled", "bowl", "ketchup")
    assert overlaps(both.kb) == []


def test_both_containers_single_arm_uses_the_bottle(both_one_arm: Run) -> None:
    assert both_one_arm.result.success, both_one_arm.result.message
    assert both_one_arm.steps() == ["_object.pick ketchup_bottle arm table",
                                    "_squeeze_bottle.serve ketchup_bottle bowl ketchup arm"]
    assert both_one_arm.holds("filled", "bowl", "ketchup")
    assert both_one_arm.holds("filled", "ketchup_dispenser", "ketchup")
    assert overlaps(both_one_arm.kb) == []


@pytest.mark.parametrize("scene, template", [("cut_ribbon", "_shear.cut"),
                                             ("serve_ketchup_dispenser", "_dispenser.serve")])
def test_single_arm_no_plan(scene: str, template: str) -> None:
    run = run_scene(scene, "single_arm")
    assert not run.result.success
    assert run.result.message.startswith("no plan") and run.result.ending == "no_plan"
    assert f"{template} needs 2 manipulators; single_arm has 1 (arm)" in run.result.message


# -- pick and place (paper Fig. 4) ----------------------------------------------------------------
def test_pick_and_place(pick_place: Run) -> None:
    assert pick_place.result.success, pick_place.result.message
    assert pick_place.steps()[-1].startswith("_object.place small_bottle tray ")
    assert pick_place.holds("on", "small_bottle", "tray")
    assert pick_place.holds("on", "big_bottle", "tray")
    assert overlaps(pick_place.kb) == []


# -- the trace of every paper scene: valid against the schema, and replayable without planning -----
@pytest.mark.parametrize("name", ["bottle", "dispenser", "ribbon", "both", "pick_place"])
def test_trace_validates_and_replays_to_the_same_final_poses(name: str, request: pytest.FixtureRequest) -> None:
    import json

    from grounding.replay import final_poses, replay
    from grounding.trace import validate

    run: Run = request.getfixturevalue(name)
    assert run.result.success, run.result.message
    data = json.loads(json.dumps(run.result.trace.to_json()))  # as a file holds it
    validate(data)
    failed = [a for p in data["plans"] for a in p["attempts"] if a["outcome"] == "failed"]
    assert all(a["reason"]["kind"] and a["reason"]["text"] for a in failed)
    frames = replay(data)
    ends = final_poses(frames)
    world = {n for n in run.kb.world.instances() if run.kb.world.has_pose(n)}
    assert set(ends) == world  # a cut ribbon is gone in both
    for obj in sorted(world):
        d, ang = ends[obj].distance(run.kb.world.pose(obj))
        assert d < 1e-4 and ang < 1e-3, f"{obj}: the replay ends {d * 1000:.2f} mm / {ang:.4f} rad from the run"
    moved = [n for n in world if ends[n].distance(frames[0].poses[n])[0] > 0.01]
    assert moved, "nothing moved in the replay"


# -- timed commanded trajectories and measured joint states, in the trace of every paper scene -----
@pytest.mark.parametrize("name", ["bottle", "dispenser", "ribbon", "both", "pick_place"])
def test_trace_paths_are_timed_within_the_urdf_limits_and_measured(name: str, request: pytest.FixtureRequest) -> None:
    import numpy as np

    from grounding.sim.robot import RobotModel
    from grounding.timing import velocity_limits

    run: Run = request.getfixturevalue(name)
    motion = run.result.trace.to_json()["motion"]
    model = RobotModel(motion["robot"])
    paths = [s for s in motion["segments"] if s["kind"] == "path"]
    assert paths
    for seg in paths:
        traj, measured = seg["trajectory"], seg["measured"]
        times = np.asarray(traj["times"])
        assert times[0] == 0.0 and np.all(np.diff(times) > 0)
        assert np.allclose(np.asarray(traj["row_times"]), [t for t in traj["row_times"] if t in set(traj["times"])])
        for arm in seg["arms"]:
            limit = np.asarray(velocity_limits(model.urdf, model.arm(arm).joints))
            vel = np.abs(np.asarray(traj["velocities"][arm]))
            assert np.all(vel <= limit + 1e-6), f"{arm}: {vel.max(axis=0)} above {limit}"
            pos = np.asarray(traj["positions"][arm])
            at_rows = pos[np.searchsorted(times, traj["row_times"])]
            assert np.allclose(at_rows, seg["rows"][arm], atol=1e-6)  # the trajectory passes every waypoint
            q = np.asarray(measured["positions"][arm])
            assert q.shape == (len(measured["times"]), len(model.arm(arm).joints))
            assert np.allclose(q[-1], seg["rows"][arm][-1], atol=0.02)  # the arm arrived
        assert np.all(np.diff(measured["times"]) > 0)
        assert measured["times"][-1] >= traj["row_times"][-1] - 0.06  # sampled over the whole motion
        assert 0 <= measured["mean_error"] <= measured["max_error"] < 0.2
    moving = max(p["trajectory"]["row_times"][-1] for p in paths)
    assert moving > 0.5


def test_a_version_1_trace_is_still_read(pick_place: Run) -> None:
    import json

    from grounding.replay import final_poses, replay
    from grounding.report import html_report
    from grounding.trace import validate
    from kb.errors import GroundingError

    v2 = json.loads(json.dumps(pick_place.result.trace.to_json()))
    v1 = json.loads(json.dumps(v2))
    v1["version"] = 1
    for a in (a for p in v1["plans"] for a in p["attempts"]):
        a.pop("motion", None)  # added within version 2
    for seg in v1["motion"]["segments"]:
        seg.pop("trajectory", None)
        seg.pop("measured", None)
    validate(v1)
    with pytest.raises(GroundingError, match="not a valid pragmata trace v2 at motion"):
        validate({**v1, "version": 2})  # version 2 requires the trajectories
    old, new = replay(v1), replay(v2)
    for obj, pose in final_poses(new).items():
        assert final_poses(old)[obj].distance(pose)[0] < 1e-4
    assert old[-1].time != new[-1].time  # v1 plays at the old fixed speed, v2 at the trajectories' times
    path = next(s for s in v2["motion"]["segments"] if s["kind"] == "path")
    first = next(f for f in new if f.step == path["step"] and f.caption != "start")
    assert 'id="tracking"' in html_report(v2) and 'id="tracking"' not in html_report(v1)
    assert first.time > 0


#: seconds between two joint states measured along a path (480 Hz physics, sampled every 24 steps)
SAMPLE_PERIOD = 24 / 480


@pytest.mark.parametrize("name", ["bottle", "dispenser", "ribbon", "both", "pick_place"])
def test_the_run_exported_as_a_ros2_bag_reads_back(name: str, request: pytest.FixtureRequest, tmp_path: Path) -> None:
    """Each paper scene's executed run as a ROS 2 bag, read back with rosbags: joint states at the measured rate,
    one commanded trajectory per path, every object's pose as tf at the start and where the run left it."""
    import json

    import numpy as np
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    from grounding.bag import write_bag

    run: Run = request.getfixturevalue(name)
    data = json.loads(json.dumps(run.result.trace.to_json()))
    motion = data["motion"]
    paths = [s for s in motion["segments"] if s["kind"] == "path"]
    hands = [s for s in motion["segments"] if s["kind"] == "hand"]
    out = write_bag(data, tmp_path / "run_bag")
    assert out.joint_states == "measured"
    ts = get_typestore(Stores.ROS2_HUMBLE)
    msgs: dict[str, list[Any]] = {}
    stamps: dict[str, list[int]] = {}
    with Reader(out.path) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == {
            "/joint_states": "sensor_msgs/msg/JointState", "/joint_trajectory": "trajectory_msgs/msg/JointTrajectory",
            "/tf": "tf2_msgs/msg/TFMessage"}
        for conn, stamp, raw in reader.messages():
            msgs.setdefault(conn.topic, []).append(ts.deserialize_cdr(raw, conn.msgtype))
            stamps.setdefault(conn.topic, []).append(stamp)
    assert all(v == sorted(v) for v in stamps.values())
    assert {k: len(v) for k, v in msgs.items()} == dict(out.counts)
    # one commanded trajectory per path, stamped when the path starts, its points the trace's samples
    assert len(msgs["/joint_trajectory"]) == len(paths)
    for seg, traj in zip(paths, msgs["/joint_trajectory"]):
        arms = seg["arms"]
        assert list(traj.joint_names) == [j for a in arms for j in motion["arms"][a]["joints"]]
        assert len(traj.points) == len(seg["trajectory"]["times"])
        assert np.allclose(traj.points[-1].positions, [x for a in arms for x in seg["rows"][a][-1]], atol=1e-6)
        assert traj.points[-1].time_from_start.sec + traj.points[-1].time_from_start.nanosec * 1e-9 == \
            pytest.approx(seg["trajectory"]["times"][-1], abs=1e-9)
    # joint states: the start, one per hand command, every measured sample; along a path at the measured rate
    states = msgs["/joint_states"]
    assert len(states) == 1 + len(hands) + sum(len(s["measured"]["times"]) for s in paths)
    assert all(list(s.name) == sorted(motion["start"]["robot"]) for s in states)
    state_ns = np.asarray(stamps["/joint_states"])
    k = 1
    for seg in motion["segments"]:
        if seg["kind"] == "hand":
            k += 1
        elif seg["kind"] == "path":
            n = len(seg["measured"]["times"])
            gaps = np.diff(state_ns[k:k + n]) * 1e-9
            assert np.allclose(gaps, SAMPLE_PERIOD, atol=1e-6), f"{seg['attempt']}: {gaps}"
            arm = seg["arms"][0]
            got = dict(zip(states[k + n - 1].name, states[k + n - 1].position))
            assert np.allclose([got[j] for j in motion["arms"][arm]["joints"]], seg["measured"]["positions"][arm][-1])
            k += n
    assert k == len(states)
    # tf: every object at the start, in frame world; the last pose of each object is where the run left it
    first = {t.child_frame_id: t for t in msgs["/tf"][0].transforms}
    assert set(first) == set(motion["start"]["objects"])
    last: dict[str, Any] = {}
    for m in msgs["/tf"]:
        last.update({t.child_frame_id: t for t in m.transforms})
    for obj, pose in motion["final"]["objects"].items():
        tr = last[obj].transform
        assert last[obj].header.frame_id == "world"
        assert np.allclose([tr.translation.x, tr.translation.y, tr.translation.z], pose["p"], atol=1e-6), obj
        assert np.allclose([tr.rotation.w, tr.rotation.x, tr.rotation.y, tr.rotation.z], pose["q"], atol=1e-6), obj
    moved = [o for o in motion["final"]["objects"] if not np.allclose(motion["start"]["objects"][o]["p"],
                                                                       motion["final"]["objects"][o]["p"], atol=1e-3)]
    assert moved and len(msgs["/tf"]) > 1
