"""Substitutes in SAPIEN physics (seed 0): a stone knocks a nail when no hammer is present, and a coffee mug
is held under the dispenser's nozzle when no bowl is; one run per scene, shared by its tests.

The planning-level choice and refusal are tested in ``tests/reasoner/test_substitution.py``; here the
substitute's own grasp and geometry are grounded and executed.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from kb import KnowledgeBase, load_kb, load_scene
from reasoner.run import RunResult, run_task
from reasoner.why import explain_attempt, explain_substitutions

SCENES = Path(__file__).resolve().parent.parent / "scenes"
SCENE = SCENES / "knock_nail_stone.yaml"


@pytest.fixture(scope="module")
def knock() -> tuple[KnowledgeBase, RunResult]:
    k = load_kb(use_env=False)
    sc = load_scene(k, SCENE)
    return k, run_task(k, sc.goal or "", seed=0, scene=sc.name)


def test_the_stone_knocks_the_nail_in_physics(knock: tuple[KnowledgeBase, RunResult]) -> None:
    k, result = knock
    assert result.success and result.ending == "solved", result.message
    assert [str(s) for s in result.steps] == ["_object.pick stone right_arm table",
                                              "_hammer.knock stone nail right_arm"]
    assert k.world.holds("knocked", "nail") and k.world.holds("bound", "stone", "right_arm")
    assert result.execution is not None and result.execution.ok
    assert result.execution.deviations["nail"][0] < 1e-4  # the nail is struck, never pushed


def test_the_strike_uses_the_stones_own_bottom_face(knock: tuple[KnowledgeBase, RunResult]) -> None:
    k, result = knock
    nail = k.world.pose("nail")
    head_z = nail.p[2] + k.get_prop("nail", "taskFrame", key="head").pose.p[2]
    knocking = [f for f, label in zip(result.motion, result.motion_labels) if label.startswith("2 knock")]
    assert knocking
    lowest = min(knocking, key=lambda f: f[1]["stone"].p[2])[1]["stone"]
    # the stone's frame is the centre of its bottom face: it stops 2 mm above the head, right over it
    assert lowest.p[2] == pytest.approx(head_z + 0.002, abs=5e-4)
    assert math.hypot(lowest.p[0] - nail.p[0], lowest.p[1] - nail.p[1]) < 1e-3


def test_the_trace_and_why_carry_the_substitutes_reason(knock: tuple[KnowledgeBase, RunResult]) -> None:
    _, result = knock
    data = result.trace.to_json()
    (att,) = [a for p in data["plans"] for a in p["attempts"] if a["template"] == "_hammer.knock"]
    assert att["params"]["substitute_for"] == "_hammer"
    assert att["params"]["substitution"] == ("stone (stone) stands in for _hammer: pc:elasticModulus 50000 MPa >= "
                                             "1000 MPa, pc:flatFaceWidth 0.06 m >= 0.02 m, pc:mass 0.73 kg >= 0.3 kg")
    text = explain_attempt(data, att["id"])
    assert "a substitute (no _hammer in the world): stone (stone) stands in for _hammer" in text


def test_a_coffee_mug_stands_in_for_the_dispensers_bowl_in_physics() -> None:
    k = load_kb(use_env=False)
    sc = load_scene(k, SCENES / "serve_mug_dispenser.yaml")
    why = explain_substitutions(k, "coffee_mug")
    assert "_dispenser.serve ?g: the world has no _bowl" in why
    assert "coffee_mug (coffee_mug): substitutes for _bowl\n    ok   pc:mass 0.3 kg <= 1 kg [substitution.ttl:" in why
    result = run_task(k, sc.goal or "", seed=0, scene=sc.name)
    assert result.success and result.ending == "solved", result.message
    assert [str(s) for s in result.steps] == ["_object.pick coffee_mug right_arm table",
                                              "_dispenser.serve ketchup_dispenser coffee_mug ketchup right_arm left_arm"]
    assert k.world.holds("filled", "coffee_mug", "ketchup") and not k.world.holds("filled", "ketchup_dispenser", "ketchup")
    assert result.execution is not None and result.execution.ok
    data = result.trace.to_json()
    (att,) = [a for p in data["plans"] for a in p["attempts"] if a["template"] == "_dispenser.serve" and a["outcome"] == "ok"]
    assert att["params"]["substitute_for"] == "_bowl"
    assert att["params"]["substitution"] == "coffee_mug (coffee_mug) stands in for _bowl: pc:mass 0.3 kg <= 1 kg"
    assert "a substitute (no _bowl in the world): coffee_mug (coffee_mug) stands in for _bowl" in \
        explain_attempt(data, att["id"])
    # the mug's own fill frame was held DISPENSE_CLEARANCE under the outlet (its own geometry, not the bowl's)
    outlet = k.world.pose("ketchup_dispenser") * k.get_prop("ketchup_dispenser", "taskFrame", key="outlet").pose
    fill = k.get_prop("coffee_mug", "taskFrame", key="fill").pose
    serving = [f for f, label in zip(result.motion, result.motion_labels) if label.startswith("2 serve")]
    assert serving
    under = [(f[1]["coffee_mug"] * fill).p for f in serving]
    under = [p for p in under if math.hypot(p[0] - outlet.p[0], p[1] - outlet.p[1]) < 2e-3]
    assert under and all(outlet.p[2] - p[2] == pytest.approx(0.03, abs=1e-3) for p in under)
