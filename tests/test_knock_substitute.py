"""Knock a nail with a stone when no hammer is present: one run in SAPIEN physics (seed 0), shared by the tests.

The planning-level choice and refusal are tested in ``tests/reasoner/test_substitution.py``; here the
stone's own grasp and geometry are grounded and executed.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from kb import KnowledgeBase, load_kb, load_scene
from reasoner.run import RunResult, run_task
from reasoner.why import explain_attempt

SCENE = Path(__file__).resolve().parent.parent / "scenes" / "knock_nail_stone.yaml"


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
