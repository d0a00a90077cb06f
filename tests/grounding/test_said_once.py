"""Each fact about a robot is said once: what the URDF holds is derived from it, the rest is stated once in
the ontology, and these tests fail where two places disagree (no physics; the hand is measured by
forward kinematics of the URDF)."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from grounding.robot import OPERATIONS
from grounding.robots import build
from grounding.robots.check import hand_problems
from grounding.robots.measure import measure_hand
from kb import KnowledgeBase, RobotError, load_kb
from reasoner.cli import app

ROOT = Path(__file__).resolve().parents[2]
ROBOT_FILES = [ROOT / "ontology" / "robots.ttl", *sorted((ROOT / "ontology" / "robots").glob("*.ttl"))]


def test_the_operations_the_robot_code_implements_are_the_ontologys(kb: KnowledgeBase) -> None:
    assert sorted(OPERATIONS) == sorted(str(o) for o in kb.get_prop("_robot", "operation"))
    for robot in kb.robots():  # stated once, on p:_robot: no robot repeats the list
        assert kb.get_prop_with_source(robot, "operation")[1].cls == "_robot", robot
        assert set(kb.robot(robot).operations) <= set(OPERATIONS)


def test_no_robot_file_states_what_its_urdf_holds() -> None:
    for path in ROBOT_FILES:
        text = path.read_text(encoding="utf-8")
        assert "pc:shoulder" not in text, path
        assert "pc:operation" not in text, path


def test_shoulders_are_derived_from_the_urdf(kb: KnowledgeBase) -> None:
    """The generated robots' shoulders are where build.py mounts the arms; the Panda's is its joint 1."""
    sx, sy, sz = build.SHOULDER_X, build.SHOULDER_Y, build.SHOULDER_Z
    justin = kb.robot("justin")
    assert justin.arm("right_arm").shoulder == pytest.approx((sx, -sy, sz))
    assert justin.arm("left_arm").shoulder == pytest.approx((sx, sy, sz))
    assert kb.robot("single_arm").arm("arm").shoulder == pytest.approx((sx, 0.0, sz))
    assert kb.robot("panda").arm("arm").shoulder == pytest.approx((0.0, 0.0, 0.333))


def test_a_stated_shoulder_is_refused_at_its_line(tmp_path: Path) -> None:
    text = (ROOT / "ontology" / "robots.ttl").read_text(encoding="utf-8")
    start = text.index("p:single_arm a owl:Class")
    block = text[start:text.index(" .\n", start) + 3].replace("p:single_arm", "p:lab_arm") \
        .replace('"single_arm"', '"lab_arm"').replace('pc:rank 0 ;', 'pc:rank 0 ;\n    pc:shoulder "0 0 1" ;')
    path = tmp_path / "lab.ttl"
    path.write_text(text[:text.index("p:lwr_arm a")] + block, encoding="utf-8")
    line = next(i for i, t in enumerate(path.read_text(encoding="utf-8").splitlines(), 1) if "pc:shoulder" in t)
    with pytest.raises(RobotError) as err:
        load_kb([tmp_path], use_env=False).robot("lab_arm")
    assert (err.value.kind, err.value.line) == ("derived", line) and "derived from the URDF" in err.value.message


@pytest.mark.parametrize("robot", sorted(build.ROBOT_SPECS))
def test_the_generated_hand_measures_as_its_hand_type_says(robot: str, kb: KnowledgeBase) -> None:
    """build.py makes the fingers from hands.ttl; the description's tool frame and the measured URDF agree
    with it (lint's check, and the values one by one)."""
    desc = kb.robot(robot)
    assert hand_problems(kb, desc) == []
    for arm in desc.arms:
        spec, m = kb.hand_spec(arm.hand), measure_hand(desc, arm.name)
        assert arm.hand == "two_finger" and all(g.open is None for g in arm.gripper)  # the URDF's limits
        assert (m.opening, m.closed_gap, m.finger_depth, m.tcp_inset) == pytest.approx(
            (spec.max_opening, spec.closed_gap, spec.finger_depth, spec.tcp_inset), abs=1e-6)
        assert m.tcp_between


def test_every_shipped_hand_agrees_with_its_hand_type(kb: KnowledgeBase) -> None:
    for robot in kb.robots():
        desc = kb.robot(robot)
        if desc.urdf.is_file():
            assert hand_problems(kb, desc) == [], robot


def test_show_prints_the_measured_hand() -> None:
    res = CliRunner().invoke(app, ["show", "single_arm"])
    assert res.exit_code == 0, res.stderr
    assert "hands (measured on the URDF):" in res.stdout
    assert "arm (two_finger): opening 0.0 .. 120.0 mm, closed gap 0.0 mm, finger depth 65.0 mm" in res.stdout
    assert "tool frame: 0 0 0.095 in arm_palm, between the finger pads, fingertips 20.0 mm beyond it" in res.stdout
    assert "shoulder (from the URDF): 0.12 0 1.1" in res.stdout
