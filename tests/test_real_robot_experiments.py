"""The paper's experiments on real robots (section V): the Franka Panda and the PR2, seed 0, physics on.

The same object ontology as for justin; the scene files give each robot its
objects' places (``scenes/*_panda.yaml``, ``scenes/*_pr2.yaml``). Each run
plans, grounds with backtracking and executes in SAPIEN; the checks are the
paper's outcomes (backtracking in pick and place and in the dispenser serve,
the facts afterwards, objects that do not interpenetrate), and the Panda's
"no plan" for the two-handed tasks with the reason.
"""

from __future__ import annotations

import pytest

from test_experiments import overlaps, run_scene


@pytest.mark.parametrize("scene, arm", [("pick_and_place_panda", "arm"), ("pick_and_place_pr2", "r_arm")])
def test_pick_and_place_backtracks_on_real_robots(scene: str, arm: str) -> None:
    run = run_scene(scene)
    assert run.result.success, run.result.message
    assert run.steps() == [f"_object.pick small_bottle {arm} table", f"_object.place small_bottle tray {arm}"]
    assert run.result.trace.backtracks >= 1  # the first grasp that reaches the bottle leaves no placement
    assert run.holds("on", "small_bottle", "tray") and run.holds("on", "big_bottle", "tray")
    assert run.result.execution is not None and run.result.execution.ok
    assert overlaps(run.kb) == []


def test_squeeze_bottle_on_the_panda() -> None:
    run = run_scene("serve_ketchup_bottle_panda")
    assert run.result.success, run.result.message
    assert run.steps() == ["_object.pick ketchup_bottle arm table",
                           "_squeeze_bottle.serve ketchup_bottle bowl ketchup arm"]
    assert run.holds("filled", "bowl", "ketchup")
    assert run.result.execution is not None and run.result.execution.ok
    assert overlaps(run.kb) == []


def test_dispenser_serve_on_the_pr2_backtracks_into_the_bowls_pick() -> None:
    run = run_scene("serve_ketchup_dispenser_pr2")
    assert run.result.success, run.result.message
    steps = run.steps()
    assert len(steps) == 2 and steps[0].startswith("_object.pick bowl ")
    assert steps[1].startswith("_dispenser.serve ketchup_dispenser bowl ketchup ")
    attempts = run.result.trace.plans[-1].attempts
    failed_serves = [i for i, a in enumerate(attempts) if a.template == "_dispenser.serve" and not a.ok]
    assert failed_serves and any(a.template == "_object.pick" for a in attempts[failed_serves[0] + 1:])
    assert run.result.trace.backtracks >= 1
    assert run.holds("filled", "bowl", "ketchup") and not run.holds("filled", "ketchup_dispenser", "ketchup")
    stroke = float(run.kb.get_prop("ketchup_dispenser", "pumpStroke"))
    rest = run.kb.get_prop("ketchup_dispenser", "joint", key="pump_joint").rest
    assert run.joint_range("ketchup_dispenser", "pump_joint")[1] == pytest.approx(rest + stroke, abs=0.005)
    assert run.result.execution is not None and run.result.execution.ok
    assert overlaps(run.kb) == []


def test_ribbon_cut_on_the_pr2() -> None:
    run = run_scene("cut_ribbon_pr2")
    assert run.result.success, run.result.message
    steps = run.steps()
    assert len(steps) == 2 and steps[0].startswith("_object.pick hedge_shear ")
    assert steps[1].startswith("_shear.cut hedge_shear ribbon ")
    assert run.holds("cut", "ribbon")
    art = run.kb.get_prop("hedge_shear", "articulation")
    low, _ = run.joint_range("hedge_shear", art.joint)
    assert low == pytest.approx(art.open, abs=0.08)  # both PR2 grippers opened the blades ...
    assert run.joints[-1]["hedge_shear"][art.joint] == pytest.approx(art.closed, abs=0.03)  # ... and closed them
    assert run.result.execution is not None and run.result.execution.ok
    assert overlaps(run.kb) == []


@pytest.mark.parametrize("scene, template", [("cut_ribbon", "_shear.cut"),
                                             ("serve_ketchup_dispenser", "_dispenser.serve")])
def test_two_handed_tasks_have_no_plan_on_the_panda(scene: str, template: str) -> None:
    run = run_scene(scene, "panda")
    assert not run.result.success
    assert run.result.message.startswith("no plan") and run.result.ending == "no_plan"
    assert f"{template} needs 2 manipulators; panda has 1 (arm)" in run.result.message
