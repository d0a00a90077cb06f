"""The field's task-and-motion-planning problems as pragmata scenes, end to end (seed 0; docs/tamp.md).

* ``packed``: five blocks onto a plate that barely holds them (placements on a
  lattice in packing order), executed in SAPIEN;
* ``tower``: three blocks stacked in a given order with the ``_block`` family's
  templates by the PR2, executed in SAPIEN (the stacked blocks stand);
* ``kitchen``: clean then cook with templates written only in the ontology
  whose body is the existing place body, executed in SAPIEN;
* ``sorting``: coloured blocks to their regions among distractors, grounded;
* ``nonmonotonic``: the blocker leaves its goal spot so the target can be taken
  out, and comes back once the target is down, executed in SAPIEN;
* the kitchen's task script, run as a user runs it.
"""

from __future__ import annotations

import itertools
import runpy
import sys
from pathlib import Path

import pytest

from grounding.bodies.manipulation import APPROACH_MARGIN, LIFT, PACKING_GAP, _lattice, approach_height
from grounding.bodies.registry import BODIES, registered
from kb import KnowledgeBase, Pose, load_kb, load_scene
from reasoner.run import RunResult, run_task
from reasoner.templates import load_templates

SCENES = Path(__file__).resolve().parent.parent.parent / "scenes"


def run(scene: str, robot: str | None = None, seed: int = 0, **kwargs: object) -> tuple[KnowledgeBase, RunResult]:
    kb = load_kb(use_env=False)
    sc = load_scene(kb, SCENES / f"{scene}.yaml", robot=robot)
    assert sc.goal
    return kb, run_task(kb, sc.goal, robot=robot, seed=seed, scene=scene, **kwargs)  # type: ignore[arg-type]


def local_xy(kb: KnowledgeBase, obj: str, on: str) -> tuple[float, float, float]:
    """``obj``'s pose in the frame of ``on``'s support area."""
    top = kb.world.pose(on) * kb.get_prop(on, "supportArea").offset
    p = (top.inv() * kb.world.pose(obj)).p
    return float(p[0]), float(p[1]), float(p[2])


def test_packing_lattice_leaves_room_for_every_later_block() -> None:
    # PDDLStream's plate (0.27 m) and block (0.07 m): the free area of the block's centre is 0.20 m square
    spots = _lattice(0.10, 0.10, ("rect", 0.0, 0.0, 0.035, 0.035), PACKING_GAP)
    assert len(spots) == 9
    for (ax, ay), (bx, by) in itertools.combinations(spots, 2):
        assert max(abs(ax - bx), abs(ay - by)) >= 0.07 + PACKING_GAP - 1e-9
    assert all(abs(x) <= 0.10 + 1e-9 and abs(y) <= 0.10 + 1e-9 for x, y in spots)
    assert spots[0] == pytest.approx((0.10, 0.10))  # the far corner first
    # too small for two: one spot in the middle
    assert _lattice(0.01, 0.0, ("rect", 0.0, 0.0, 0.035, 0.035), PACKING_GAP) == [(0.0, 0.0)]


def test_packed_five_blocks_fit_on_the_plate() -> None:
    kb, result = run("packed", settings={"placement": "packing"})
    assert result.success, result.message
    blocks = [f"b{i}" for i in range(1, 6)]
    assert all(kb.world.holds("on", b, "plate") for b in blocks)
    assert result.execution is not None and result.execution.ok
    xy = {b: local_xy(kb, b, "plate") for b in blocks}
    for b, (x, y, z) in xy.items():  # inside the plate, standing on it
        assert abs(x) <= 0.135 - 0.035 + 1e-3 and abs(y) <= 0.135 - 0.035 + 1e-3 and z == pytest.approx(0.0, abs=0.005), b
    for a, b in itertools.combinations(blocks, 2):  # footprints apart
        assert max(abs(xy[a][0] - xy[b][0]), abs(xy[a][1] - xy[b][1])) >= 0.07, (a, b)


def test_tower_is_stacked_in_the_given_order() -> None:
    # the PR2 (justin solves it too since plans take each block just before stacking it; docs/tamp.md)
    kb, result = run("tower", robot="pr2")
    assert result.success, result.message
    # the first plan stacks b3 with l_arm past r_arm, which stacked b2: parking r_arm at the PR2's home
    # does not clear the way (its home is in front of the torso; before, 24 backtracks and a false
    # (unreachable b3 l_arm)), so r_arm swings to a rest pose away from the stack, and the first plan grounds
    trace = result.trace.to_json()
    assert result.failures == () and trace["replans"] == 0 and trace["backtracks"] == 0
    (first,) = trace["plans"]
    parked = [a for a in first["attempts"] if a["params"].get("parked")]
    assert [(a["template"], a["params"]["parked"]) for a in parked] == [("_block.stack", ["r_arm"])]
    assert all(a["reason"] is None for a in first["attempts"])
    park = [s for s in trace["motion"]["segments"] if s["op"] == "park"]
    assert park and park[0]["arms"] == ["r_arm"]
    assert kb.world.holds("on", "b2", "b1") and kb.world.holds("on", "b3", "b2")
    assert {s.template for s in result.steps} >= {"_block.stack"}
    assert result.execution is not None and result.execution.ok  # executed poses = simulated ones (2 cm)
    for upper, lower in (("b2", "b1"), ("b3", "b2")):
        x, y, z = local_xy(kb, upper, lower)
        assert abs(x) < 0.005 and abs(y) < 0.005 and z == pytest.approx(0.0, abs=0.005), upper


def test_kitchen_cooks_with_templates_written_only_in_the_ontology() -> None:
    before = set(registered())
    kb, result = run("kitchen")
    assert result.success, result.message
    actions = [s.template for s in result.steps]
    assert "_food.clean" in actions and "_food.cook" in actions
    assert actions.index("_food.clean") < actions.index("_food.cook")
    assert kb.world.holds("cooked", "cabbage") and kb.world.holds("cleaned", "cabbage")
    assert kb.world.holds("on", "cabbage", "stove")
    assert result.execution is not None and result.execution.ok
    # no new Python: the templates name the existing place body, and no body was registered for them
    templates = {t.name: t for t in load_templates(kb)}
    for name in ("_food.clean", "_food.cook"):
        assert templates[name].body == "object.place"
    assert set(registered()) == before
    place = BODIES.get("object.place")
    assert place is not None and place.__module__ == "grounding.bodies.manipulation"


def test_sorting_in_clutter_puts_each_block_on_its_colour() -> None:
    kb, result = run("sorting")
    assert result.success, result.message
    assert result.execution is not None and result.execution.ok  # executed in SAPIEN's physics, poses as simulated
    for block, mat in (("r1", "red_mat"), ("r2", "red_mat"), ("u1", "blue_mat"), ("u2", "blue_mat")):
        assert kb.world.holds("on", block, mat)
        x, y, _ = local_xy(kb, block, mat)
        assert abs(x) <= 0.08 and abs(y) <= 0.08
    for can in ("can1", "can2", "can3", "can4"):  # distractors stay
        assert kb.world.holds("on", can, "counter")


def test_place_approach_clears_a_neighbour_of_about_its_height() -> None:
    # sorting's 8 cm blocks (tops 7.8 cm above a goal 2 mm over the mat): the approach rises above them
    assert approach_height([0.078]) == pytest.approx(0.078 + APPROACH_MARGIN)
    assert approach_height([0.068, 0.078]) == pytest.approx(0.078 + APPROACH_MARGIN)  # a can, then the block
    # the paper's big bottle (26 cm) stands beside the descent: the approach stays at the lift
    assert approach_height([0.26]) == LIFT and approach_height([]) == LIFT
    assert approach_height([0.01]) == LIFT  # a flat neighbour lies far below


def test_sorting_seed_that_pushed_a_block_executes_exactly() -> None:
    """justin, seed 1: with the approach a fixed 8 cm above the goal, r1 ended 37 mm from its simulated pose
    (the held block passed 2 mm over its neighbour's top, and the physics lags)."""
    kb, result = run("sorting", seed=1)
    assert result.success, result.message
    ex = result.execution
    assert ex is not None and ex.ok, ex.message if ex else "not executed"
    assert max(d for d, _ in ex.deviations.values()) < 0.01
    raised = [a for a in result.trace.attempts if a.ok and "approach" in a.params]
    assert raised and all(a.params["approach"] > LIFT for a in raised)


def test_kitchen_task_script_solves_and_reports(monkeypatch: pytest.MonkeyPatch,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    """The script as a user runs it (``python scenes/kitchen.py 0``), here in this process: its own code from its
    first line, with its arguments, in the repository's folder."""
    monkeypatch.chdir(SCENES.parent)
    monkeypatch.setenv("PRAGMATA_QUIET", "1")
    monkeypatch.setattr(sys, "argv", [str(SCENES / "kitchen.py"), "0"])
    monkeypatch.setattr(sys, "path", list(sys.path))  # the script puts the repository first
    with pytest.raises(SystemExit) as ended:
        runpy.run_path(str(SCENES / "kitchen.py"), run_name="__main__")
    out = capsys.readouterr()
    assert ended.value.code == 0, out.err[-2000:]
    assert "_food.clean cabbage sink right_arm" in out.out and "_food.cook cabbage stove right_arm" in out.out
    assert "(cooked cabbage)" in out.out.split("final facts:")[1]


def test_nonmonotonic_blocker_leaves_its_goal_and_comes_back() -> None:
    kb, result = run("nonmonotonic")
    assert result.success, result.message
    # the target, put on the plate with the hand's room to the blocker, is put down at once: no pick re-entered
    assert result.trace.backtracks == 0 and not any("repeats" in a.params for p in result.trace.plans
                                                     for a in p.attempts)
    # the first plan fails on the blocker, which is blamed: its obstacle fact makes the second plan move it
    assert result.failures == (("obstructs", "blocker", "target", "table"),) and result.trace.replans == 1
    steps = [str(s) for s in result.steps]
    away = next(i for i, s in enumerate(steps) if s.startswith("_object.place blocker"))
    take = next(i for i, s in enumerate(steps) if s.startswith("_object.pick target"))
    down = next(i for i, s in enumerate(steps) if s.startswith("_object.place target plate"))
    back = next(i for i, s in enumerate(steps) if s.startswith("_object.place blocker spot"))
    assert steps[away].split()[2] == "plate" and away < take < down < back  # moved away, put back last
    assert kb.world.holds("on", "blocker", "spot") and kb.world.holds("on", "target", "plate")
    assert not kb.world.holds("on", "target", "table")
    assert result.execution is not None and result.execution.ok
    x, y, z = local_xy(kb, "blocker", "spot")  # back on its goal position, the spot's centre
    assert abs(x) < 0.002 and abs(y) < 0.002 and z == pytest.approx(0.0, abs=0.005)
    # the obstacle fact expired by its fingerprint: the target it was about has moved
    (fact,) = kb.world.failures()
    assert fact.fact == ("obstructs", "blocker", "target", "table") and fact.expired and "target" in fact.changed
    assert not kb.world.facts("obstructs")


def test_nonmonotonic_re_entered_picks_take_over_what_failed_before_on_unchanged_geometry() -> None:
    # the Panda, seed 18, grounded only: the pick of the blocker from the plate, re-entered after another
    # placement of the target, takes over the alternatives that failed before on geometry that is unchanged for
    # them (grounding/repeats.py): same alternative, same reason, not simulated again
    _, result = run("nonmonotonic", robot="panda", seed=18, settings={"execute": False})
    assert result.success, result.message
    attempts = {a.id: a for p in result.trace.plans for a in p.attempts}
    repeated = [a for a in attempts.values() if "repeats" in a.params]
    assert len(repeated) >= 4
    for a in repeated:
        was = attempts[a.params["repeats"]]
        assert not a.ok and not was.ok and a.alternative == was.alternative and a.why == was.why


def test_justin_parks_the_idle_arm_above_the_tower() -> None:
    """Seed 1 on justin: the hand that stacked b2 stays above the tower, and the other arm's IK for
    stacking b3 hits it. Before the idle arm was parked every stack of b3 failed on it, both arms
    ended up blamed with ``(unreachable b3 ...)`` and there was no plan; now the idle arm is moved
    home (a planned motion, executed) and the first plan grounds."""
    kb, result = run("tower", robot="justin", seed=1)
    assert result.success, result.message
    assert kb.world.holds("on", "b2", "b1") and kb.world.holds("on", "b3", "b2")
    trace = result.trace.to_json()
    assert trace["replans"] == 0 and not result.failures
    parked = [a for p in trace["plans"] for a in p["attempts"] if a["params"].get("parked")]
    assert parked and all(a["template"] == "_block.stack" for a in parked)
    park = [s for s in trace["motion"]["segments"] if s["op"] == "park"]
    assert park and park[0]["kind"] == "path"
    stacking = trace["plans"][-1]["steps"][park[0]["step"]].split()[-1]
    assert park[0]["arms"] == [({"left_arm", "right_arm"} - {stacking}).pop()]  # the other arm, not the stacking one
    assert result.execution is not None and result.execution.ok


def test_panda_stacks_the_tower_with_its_own_hand_type() -> None:
    """The Panda's hand (8 cm opening, 4.7 cm deep fingers) grasps the 7 cm blocks from the top: the box
    grasps written for ``two_finger`` are sized for ``panda_hand`` (before, the deeper two_finger grasps
    put ``panda_hand`` into the box)."""
    kb, result = run("tower", robot="panda")
    assert result.success, result.message
    assert kb.world.holds("on", "b2", "b1") and kb.world.holds("on", "b3", "b2")
    assert result.execution is not None and result.execution.ok
    for upper, lower in (("b2", "b1"), ("b3", "b2")):
        x, y, z = local_xy(kb, upper, lower)
        assert abs(x) < 0.005 and abs(y) < 0.005 and z == pytest.approx(0.0, abs=0.005), upper


@pytest.fixture(scope="module")
def pr2_nonmonotonic():  # noqa: ANN201 - tuple[KnowledgeBase, Grounding]
    """The non-monotonic problem's world on the PR2 and its grounding (no execution), for geometric checks."""
    from grounding.session import Grounding

    kb = load_kb(use_env=False)
    load_scene(kb, SCENES / "nonmonotonic.yaml", robot="pr2")
    return kb, Grounding(kb, "pr2", settings={"execute": False})


def test_pr2_pre_grasp_backs_off_along_the_approach_axis_when_every_ik_solution_collides(pr2_nonmonotonic) -> None:
    # the non-monotonic problem on the PR2, seed 0: r_arm's pre-grasp ring_135 of the target, in its U of
    # walls, has IK solutions that all hit the walls; 2 or 4 cm farther back along the approach axis it has
    # a free one (IK and collision checks only, no motion planning)
    import numpy as np

    from grounding.bodies.manipulation import BACKOFFS, backoffs
    from grounding.ops import Target, plan_to
    from grounding.simstate import OpContext

    kb, g = pr2_nonmonotonic
    (grasp,) = [x for x in kb.get_prop("target", "graspSet", key="r_arm") if x.name == "ring_135"]
    plain = Target(grasp.approach_frame, ref="target", link=grasp.link)
    out = g.robot.run(g.start, plan_to("r_arm", plain), OpContext(np.random.default_rng(0), True))
    assert not out.ok and out.why is not None and (out.why.kind, out.why.at) == ("collision", "ik")
    poses = backoffs(grasp.grasp_frame, grasp.approach_frame)
    assert [round(p.distance(grasp.approach_frame)[0], 6) for p in poses] == list(BACKOFFS)
    ctx = OpContext(np.random.default_rng(0), True)
    out = g.robot.run(g.start, plan_to("r_arm", Target(grasp.approach_frame, ref="target", link=grasp.link,
                                                       backoff=poses)), ctx)
    assert out.ok and int(ctx.memo["backoff"][0]) in (1, 2)
    reached = g.robot.tcp(out.state, "r_arm")
    goal = g.start.pose("target") * poses[int(ctx.memo["backoff"][0]) - 1]
    assert reached.distance(goal)[0] < 0.006


def test_pr2_takes_another_ik_solution_when_the_approach_from_the_first_ends_in_a_collision(
        pr2_nonmonotonic, monkeypatch: pytest.MonkeyPatch) -> None:
    # the non-monotonic problem on the PR2, seed 0, once the blocker is on the plate: r_arm takes the target
    # through the opening (grasp ring_180). The most comfortable IK solution of the pre-grasp drawn from this
    # generator is free, but the straight approach from it ends with the forearm on the spot; before, the
    # grasp failed there (and the run with it, out of replans). Now the pre-grasp draws another solution,
    # unlike the first, and the approach from it is free (the filter pass only: IK and collision checks).
    from dataclasses import replace

    import numpy as np

    from grounding.bodies.registry import BodyContext
    from grounding.bodies.manipulation import pick

    kb, g = pr2_nonmonotonic
    b = g.start.pose("blocker")
    start = g.start.replace(poses={**g.start.poses, "blocker": Pose((0.62, -0.38, b.p[2] + 0.01), b.q)})  # on the plate
    names = [x.name for x in kb.get_prop("target", "graspSet", key="r_arm")]
    ctx = BodyContext(kb, "_object.pick", "_object.pick", names[:names.index("ring_180")], np.random.default_rng(0),
                      start.pose, lambda o: {}, lambda m: None)
    alt = pick(ctx, "target", "r_arm", "table")  # the body's own operations for the grasp
    assert alt is not None and alt.params["grasp"] == "ring_180"
    ops = alt.ops
    monkeypatch.setattr(g.robot, "settings", replace(g.robot.settings, ik_retries=0))
    before = g.robot.check_goals(start, ops, rng=np.random.default_rng(2))
    assert not before.ok and before.op_index == 2 and before.why is not None  # the approach, not the pre-grasp
    assert (before.why.kind, before.why.at, before.why.pair) == ("collision", "goal", ("r_forearm_link", "spot"))
    monkeypatch.setattr(g.robot, "settings", replace(g.robot.settings, ik_retries=3))
    after = g.robot.check_goals(start, ops, rng=np.random.default_rng(2))
    assert after.ok, after.reason
    assert kb.world.pose("blocker").p[0] == pytest.approx(0.51)  # the world itself is as loaded


def test_panda_takes_a_block_near_its_base_with_halved_line_steps(monkeypatch: pytest.MonkeyPatch) -> None:
    # the Panda's packed_peer, seed 9: block b5 stands 0.12 m ahead of the base, where the arm folds with its
    # first and third joint axes nearly in line. Every straight descent from the pre-grasp to the grasp had a
    # 1 cm step that swung those joints by more than the 0.25 rad a step may move (up to 1.3 rad, the tool
    # within 3.4 mm of the line), so every grasp of b5 failed and the run used up its 60 attempts. A step that
    # jumps is now halved and tracked again (the filter pass only: IK, straight lines, collision checks).
    import numpy as np

    import grounding.planning
    from grounding.bodies.manipulation import pick
    from grounding.bodies.registry import BodyContext
    from grounding.session import Grounding

    kb = load_kb(use_env=False)
    load_scene(kb, SCENES / "packed_peer.yaml", robot="panda", seed=9)
    g = Grounding(kb, "panda", seed=9, settings={"execute": False})
    names = [x.name for x in kb.get_prop("b5", "graspSet", key="arm")]
    ctx = BodyContext(kb, "_object.pick", "_object.pick", names[:names.index("box_top_1b")],
                      np.random.default_rng(0), g.start.pose, lambda o: {}, lambda m: None)
    alt = pick(ctx, "b5", "arm", "counter")
    assert alt is not None and alt.params["grasp"] == "box_top_1b"
    monkeypatch.setattr(grounding.planning, "LINE_BISECTIONS", 0)  # steps as before: one row per 1 cm pose
    before = g.robot.check_goals(g.start, alt.ops, rng=np.random.default_rng(2))
    assert not before.ok and before.why is not None and before.why.kind == "no_ik"
    monkeypatch.undo()
    after = g.robot.check_goals(g.start, alt.ops, rng=np.random.default_rng(2))
    assert after.ok, after.reason


def test_pr2_approach_that_failed_from_one_ik_draw_is_not_taken_over_as_a_fact_of_the_geometry(
        pr2_nonmonotonic) -> None:
    # the non-monotonic problem on the PR2, seed 3: with the blocker on the plate where that run put it, r_arm's
    # straight approach to the target through the opening (ring_180) ended with the forearm on the spot, from
    # the IK solutions that attempt drew; the failure was taken over for every later placement of the blocker,
    # and the run used up its budget. Other draws find a free approach, so such a failure (one that follows
    # from the IK solution drawn before it) is no longer taken over: it is simulated again (filter pass only).
    import numpy as np

    from grounding.bodies.manipulation import pick
    from grounding.bodies.registry import BodyContext
    from grounding.repeats import RepeatedFailures

    kb, g = pr2_nonmonotonic
    b = g.start.pose("blocker")
    top = kb.world.pose("plate") * kb.get_prop("plate", "supportArea").offset
    start = g.start.replace(poses={**g.start.poses, "blocker": Pose((0.693, -0.325, top.p[2] + 0.002), b.q)})
    names = [x.name for x in kb.get_prop("target", "graspSet", key="r_arm")]
    ctx = BodyContext(kb, "_object.pick", "_object.pick", names[:names.index("ring_180")], np.random.default_rng(0),
                      start.pose, lambda o: {}, lambda m: None)
    alt = pick(ctx, "target", "r_arm", "table")
    assert alt is not None and alt.params["grasp"] == "ring_180"
    sims = [g.robot.check_goals(start, alt.ops, rng=np.random.default_rng(k)) for k in range(10)]
    failed = [s for s in sims if not s.ok]
    assert failed and any(s.ok for s in sims)  # it depends on the draw, not on the geometry alone
    why = failed[0].why
    assert why is not None and (why.kind, why.at, why.pair[0]) == ("collision", "goal", "r_forearm_link")
    repeats = RepeatedFailures({a: g.robot.model.arm(a).joints for a in g.robot.model.arms})
    args = ("target", "r_arm", "table")
    assert failed[0].phase == "filter" and failed[0].drawn  # the robot would draw another solution for it
    repeats.note("_object.pick", args, alt, start, failed[0], set(), {}, "pick_11")
    assert repeats.find("_object.pick", args, alt, start) is None
    # a grasp with no IK solution at all (ring_0, beyond the walls' back) is still taken over
    ctx = BodyContext(kb, "_object.pick", "_object.pick", names[:names.index("ring_0")], np.random.default_rng(0),
                      start.pose, lambda o: {}, lambda m: None)
    far = pick(ctx, "target", "r_arm", "table")
    assert far is not None and far.params["grasp"] == "ring_0"
    none = g.robot.check_goals(start, far.ops, rng=np.random.default_rng(0))
    assert not none.ok and none.why is not None and none.why.kind == "no_ik" and none.phase == "filter"
    assert not none.drawn
    repeats.note("_object.pick", args, far, start, none, set(), {}, "pick_15")
    assert repeats.find("_object.pick", args, far, start) == ("pick_15", none)


def test_a_block_reached_only_within_the_ik_tolerance_is_refused_before_planning() -> None:
    # justin's packed_peer, seed 3: block b3, drawn at the table's far corner, has IK solutions for the left
    # arm within the IK's 5 mm and none closer (3.7 mm); every straight approach to it failed along the line,
    # and the run used up its budget. The reach check now asks for what the approach needs, before planning.
    kb = load_kb(use_env=False)
    sc = load_scene(kb, SCENES / "packed_peer.yaml", robot="justin", seed=3)
    result = run_task(kb, sc.goal or "", robot="justin", seed=3, settings={"execute": False, "placement": "packing"})
    assert not result.success and result.ending == "out_of_reach" and not result.trace.plans
    assert result.message.startswith("b3 is out of reach") and "left_arm 0.004 m short" in result.message
    assert result.failures == ()


def test_an_object_out_of_every_arms_reach_is_refused_before_planning() -> None:
    # the Panda's blocked problem with the target 1.5 m farther away: no grasp of it has an IK solution
    # within the joint limits; the run says so before the planner runs (no attempt, no failure fact)
    kb = load_kb(use_env=False)
    sc = load_scene(kb, SCENES / "blocked.yaml", robot="panda")
    p = kb.world.pose("target")
    kb.world.set_pose("target", Pose((p.p[0] + 1.5, p.p[1], p.p[2]), p.q))
    result = run_task(kb, sc.goal or "", robot="panda", seed=0, settings={"execute": False})
    assert not result.success and result.ending == "out_of_reach"
    assert not result.trace.plans
    assert result.failures == () and "target is out of reach" in result.message and "arm" in result.message


def test_panda_puts_the_round_blocker_back_on_its_spot_turned() -> None:
    # the non-monotonic problem on the Panda, seed 1, where its run used up the 60 alternatives: the target
    # and the blocker on the plate where that run put them; the only grasp of the blocker the plate leaves free
    # (ring_180) brings the hand to the spot, one footprint wide and 0.31 m ahead of the base, from where its
    # links hit each other for every IK solution. The spot is one point, but the can is round: it may go down
    # turned (0, +45, -45 degrees), and turned it goes down (ground only).
    kb = load_kb(use_env=False)
    load_scene(kb, SCENES / "nonmonotonic.yaml", robot="panda")
    for obj, (x, y) in (("target", (0.541, -0.468)), ("blocker", (0.627, -0.319))):
        p = kb.world.pose(obj)
        top = kb.world.pose("plate") * kb.get_prop("plate", "supportArea").offset
        kb.world.set_pose(obj, Pose((x, y, top.p[2] + 0.002), p.q))
    kb.world.retract_fact("on", "target", "table")
    kb.world.retract_fact("on", "blocker", "spot")
    kb.world.assert_fact("on", "target", "plate")
    kb.world.assert_fact("on", "blocker", "plate")
    result = run_task(kb, "(on blocker spot)", robot="panda", seed=1, settings={"execute": False})
    assert result.success, result.message
    places = [a for p in result.trace.plans for a in p.attempts if a.template == "_object.place"]
    assert places[0].outcome == "failed" and places[0].why is not None and places[0].why.kind == "collision"
    assert "turn" not in places[0].params
    assert places[-1].outcome == "ok" and places[-1].params["turn"] in (45.0, -45.0)
    assert [a.params.get("turn", 0.0) for a in places] == [0.0, 45.0, -45.0][:len(places)]
    assert kb.world.holds("on", "blocker", "spot")


def test_a_one_point_spot_gives_a_round_object_each_turn_once() -> None:
    # the body alone (no robot): on the non-monotonic spot, the size of the can, the samples are the one point
    # with the can turned 0, +45, -45, 90, ... degrees, at most one per distinct turn whatever place_samples says
    import numpy as np

    from grounding.bodies.manipulation import place
    from grounding.bodies.registry import BodyContext

    kb = load_kb(use_env=False)
    load_scene(kb, SCENES / "nonmonotonic.yaml", robot="panda")
    ctx = BodyContext(kb, "_object.place", "_object.place", [], np.random.default_rng(0), kb.world.pose,
                      lambda o: {}, lambda m: None, settings={"place_samples": 20})
    yaw = kb.world.pose("blocker").rpy_deg()[2]
    turns = []
    while (alt := place(ctx, "blocker", "spot", "arm")) is not None:
        assert alt.params["placement"] == pytest.approx((0.51, -0.06), abs=1e-4)
        turn = alt.params.get("turn", 0.0)
        goal = alt.ops[1].args[0].pose  # where the object goes down
        assert (goal.rpy_deg()[2] - yaw - turn + 180.0) % 360.0 - 180.0 == pytest.approx(0.0, abs=1e-6)
        turns.append(turn)
    assert turns == [0.0, 45.0, -45.0, 90.0, -90.0, 135.0, -135.0, 180.0]


def test_blocked_tries_the_blockers_next_spot_when_every_placement_of_the_target_hits_it() -> None:
    # justin, seed 10 (ran out of its 60 attempts trying the target's other grasps while the blocker, put on
    # the tray's near middle, stood in the way of every placement behind it): after the third such placement
    # the next attempt is the blocker's next spot (with culprit_jump; off by default). Grounding only, 8 attempts
    # per plan; without the setting the next attempt is the target's next grasp.
    _, res = run("blocked", "justin", seed=10, max_replans=1,
                 settings={"execute": False, "max_attempts": 8, "culprit_jump": True})
    plan = res.trace.plans[1]
    steps = [a.step for a in plan.attempts]
    assert steps[:6] == [0, 1, 2, 3, 3, 3], steps
    assert all(a.why is not None and a.why.pair is not None and "blocker" in a.why.pair for a in plan.attempts[3:6])
    assert steps[6] == 1 and plan.attempts[6].alternative.startswith("sample 2")


def test_blocked_writes_no_fact_when_every_placement_hit_the_blocker_the_plan_put_there() -> None:
    # the PR2, seed 1 (ended without a plan: (unreachable target r_arm), then (unreachable target l_arm), each
    # written because every placement of the target on the tray collided with the blocker the plan had put
    # there, which the world still has on the table; both facts were false). No fact is written for such a
    # failure: the same plan is grounded again with the next plan's draws, and solves. Grounding only.
    _, res = run("blocked", "pr2", seed=1, settings={"execute": False})
    assert res.success, res.message
    one, two = res.trace.plans[1:3]
    assert one.steps == two.steps and (one.failure or {}).get("fact") == "" and two.result == "success"
    assert [f[0] for f in res.failures] == ["obstructs"]
