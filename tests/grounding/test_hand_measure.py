"""Hands measured from their URDFs by forward kinematics (:mod:`grounding.robots.measure`).

Expected values come from the URDF files themselves (numbers quoted beside
each), not from the measuring code; robots the tests write themselves cover a
hand that stops apart when closed, a gripper named by its driving joint only
(its mimic follower and limits from the URDF), and a gripper without a
movable joint.
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import pytest

from grounding.robots.measure import measure_hand
from grounding.robots.prepare import prepare
from kb import KnowledgeBase, load_kb
from kb.errors import HandError, OntologyError
from kb.robots import resolve_file
from kb.typedform import new_turtle

PANDA_URDF = "package://example-robot-data/robots/panda_description/urdf/panda.urdf"
PANDA_SRDF = "package://example-robot-data/robots/panda_description/srdf/panda.srdf"
PREFIXES = "\n".join(f"@prefix {p}: <{iri}> ." for p, iri in (
    ("pc", "https://w3id.org/pragmata/core#"), ("p", "https://w3id.org/pragmata/object#"),
    ("owl", "http://www.w3.org/2002/07/owl#"), ("rdfs", "http://www.w3.org/2000/01/rdf-schema#"))) + "\n"


def test_generated_hands_are_what_hands_ttl_says(kb: KnowledgeBase) -> None:
    spec = kb.hand_spec("two_finger")  # the generator builds justin's and single_arm's hand from these
    for robot in ("justin", "single_arm"):
        for arm in kb.robot(robot).arms:
            m = measure_hand(kb.robot(robot), arm.name)
            assert m.opening == pytest.approx(spec.max_opening, abs=1e-7) and m.closed_gap == pytest.approx(0.0)
            assert m.finger_depth == pytest.approx(spec.finger_depth, abs=1e-7)
            assert m.tcp_inset == pytest.approx(spec.tcp_inset, abs=1e-7)
            assert m.finger_width == pytest.approx(spec.finger_width, abs=1e-7)
            assert m.tcp_between and m.joints == tuple(g.name for g in arm.gripper)


def test_panda_hand_from_its_urdf(kb: KnowledgeBase) -> None:
    m = measure_hand(kb.robot("panda"))
    # panda.urdf: each finger's pad box (17.5 x 15.2 x 18.5 mm) is centred 7.58 mm off the finger frame, so its
    # face stands 0.02 mm beyond it; the fingers travel 0 .. 0.04 m each
    assert m.opening == pytest.approx(2 * (0.04 - (0.0076 - 0.00758)), abs=1e-7)
    assert m.closed_gap == pytest.approx(-2 * (0.0076 - 0.00758), abs=1e-7)
    # the pad ends 58.4 + 45.25 + 9.25 = 112.9 mm out of panda_hand, the tool frame is at 103.4 mm
    assert m.tcp_inset == pytest.approx(0.0584 + 0.04525 + 0.00925 - 0.1034, abs=1e-7)
    assert m.finger_width == pytest.approx(0.0175, abs=1e-7)
    # meshes/collision/hand.stl reaches 66.0 mm out of panda_hand: 37.4 mm behind the tool frame
    assert m.finger_depth == pytest.approx(m.tcp_inset + 0.1034 - 0.066, abs=2e-4)
    assert m.tcp_between and m.joints == ("panda_finger_joint1", "panda_finger_joint2")


def test_pr2_revolute_jaws_from_its_urdf(kb: KnowledgeBase) -> None:
    desc = kb.robot("pr2")
    m = measure_hand(desc, "r_arm")
    assert measure_hand(desc, "l_arm").opening == pytest.approx(m.opening, abs=1e-7)
    # pr2.urdf: the finger turns about z at (0.07691, ±0.01) of the palm, its tip joint sits at
    # (0.09137, ±0.00495) of the finger and turns back by the same angle, so the tip pads stay parallel and
    # the gap grows by 2 (0.09137 sin q + 0.00495 (cos q - 1)) from closed (q = 0)
    for q in (0.1, 0.3, 0.548):
        rise = 2 * (0.09137 * math.sin(q) + 0.00495 * (math.cos(q) - 1))
        got = m.gap_of((q, q, q, q))
        assert got - m.closed_gap == pytest.approx(rise, abs=1e-5)
    assert m.stroke == pytest.approx(2 * (0.09137 * math.sin(0.548) + 0.00495 * (math.cos(0.548) - 1)), abs=1e-6)
    # not linear: half the joint travel opens more than half the stroke (sin is concave)
    assert m.gap_of((0.274,) * 4) - m.closed_gap > 0.52 * m.stroke
    # inverted numerically: the joint values for a gap give that gap back
    for gap in (0.0, 0.03, 0.06, 0.09):
        assert m.gap_of(m.joints_for(gap)) == pytest.approx(gap, abs=2e-5)
        q = m.joints_for(gap)[0]
        assert q == pytest.approx(m.joints_for(gap)[1]) and 0.0 <= q <= 0.548
    assert m.joints_for(1.0) == pytest.approx((0.548,) * 4) and m.joints_for(-1.0) == pytest.approx((0.0,) * 4)
    assert m.tcp_between and 0.05 < m.finger_depth < 0.065 and 0.02 < m.finger_width < 0.025


def test_measuring_is_cached_and_imports_no_simulator(kb: KnowledgeBase) -> None:
    assert measure_hand(kb.robot("panda")) is measure_hand(kb.robot("panda"))
    code = ("import sys, kb, grounding.robots.measure as m; k = kb.load_kb(use_env=False); "
            "m.measure_hand(k.robot('pr2')); print(sorted({'sapien', 'mplib', 'scipy', 'trimesh'} & set(sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def _panda_copy(tmp_path: Path, lower: float) -> Path:
    """The Panda's URDF with its finger joints' lower limit raised to ``lower`` (meshes by package:// still)."""
    text = resolve_file(PANDA_URDF, None).read_text()
    text, n = re.subn(r'<limit effort="100" lower="0.0" upper="0.04"', f'<limit effort="100" lower="{lower}" '
                      'upper="0.04"', text)
    assert n == 2
    out = tmp_path / "narrow_panda.urdf"
    out.write_text(text)
    return out


def _robot_ttl(name: str, urdf: Path, gripper: str, fingers: str, *, arm_class: str = "panda_arm",
               root: str = "panda_link0", tip: str = "panda_hand", tcp: str = "0 0 0.1034",
               home: str = "0 -0.785 0 -2.356 0 1.571 0.785", srdf: str = PANDA_SRDF, joint: str = "panda_joint") -> str:
    home = new_turtle("home", home, joints=[f"{joint}{i}" for i in range(1, 8)])
    return (f'p:{name} a owl:Class ; rdfs:subClassOf p:_robot ; rdfs:label "{name}" ;\n'
            f'    pc:urdf "{urdf}" ; pc:srdf "{srdf}" ; pc:basePose [ a pc:Pose ; pc:x 0.2 ; pc:y -0.15 ; pc:z 0.75 ] ;\n'
            f'    pc:manipulator [ a pc:Manipulator ; pc:name "arm" ; pc:class p:{arm_class} ; pc:rank 0 ;\n'
            f'                     pc:root "{root}" ; pc:tip "{tip}" ; pc:tcp {new_turtle("tcp", tcp)} ;\n'
            f'                     pc:gripperJoint {gripper} ;\n'
            f'                     pc:fingerLink {fingers} ;\n'
            f'                     pc:home {home} ] ;\n'
            '    pc:operation "move_hand", "plan_to", "bind", "release", "squeeze", "follow", "retreat" .\n')


@pytest.fixture(scope="module")
def own_robots(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, KnowledgeBase]:
    tmp = tmp_path_factory.mktemp("own_hands")
    narrow = _panda_copy(tmp, 0.008)
    fixed = tmp / "fixed_fingers.urdf"
    single = resolve_file("package://grounding/robots/single_arm.urdf", None).read_text()
    fixed.write_text(re.sub(r'name="(arm_finger_joint\d)" type="prismatic"', r'name="\1" type="fixed"', single))
    fingers = '"panda_leftfinger" , "panda_rightfinger"'
    ttl = tmp / "own.ttl"
    ttl.write_text(PREFIXES
                   + 'p:narrow_hand a owl:Class ; rdfs:subClassOf p:two_finger ; pc:measuredOn p:narrow_panda .\n'
                   + 'p:narrow_arm a owl:Class ; rdfs:subClassOf p:_manipulator ; pc:hand p:narrow_hand .\n'
                   + 'p:twice_hand a owl:Class ; rdfs:subClassOf p:two_finger ; pc:measuredOn p:panda ;\n'
                   + '    pc:maxOpening 0.08 .\n'
                   + 'p:lost_hand a owl:Class ; rdfs:subClassOf p:two_finger ; pc:measuredOn p:pandaa .\n'
                   + _robot_ttl("narrow_panda", narrow, '[ a pc:GripperJoint ; pc:joint "panda_finger_joint1" ; pc:open 0.04 ; pc:closed 0.008 ] , '
                                '[ a pc:GripperJoint ; pc:joint "panda_finger_joint2" ; pc:open 0.04 ; pc:closed 0.008 ]',
                                fingers, arm_class="narrow_arm")
                   + _robot_ttl("driver_only_panda", narrow, '[ a pc:GripperJoint ; pc:joint "panda_finger_joint1" ]', fingers)
                   + _robot_ttl("fixed_gripper", fixed, '[ a pc:GripperJoint ; pc:joint "arm_finger_joint1" ; pc:open 0.06 ; pc:closed 0.0 ] , '
                                '[ a pc:GripperJoint ; pc:joint "arm_finger_joint2" ; pc:open 0.06 ; pc:closed 0.0 ]',
                                '"arm_finger1" , "arm_finger2"', arm_class="lwr_arm", root="arm_link0",
                                tip="arm_palm", tcp="0 0 0.095", home="0 0 0 0 0 0 0", joint="arm_joint",
                                srdf="package://grounding/robots/single_arm.srdf"))
    return ttl, load_kb([tmp], use_env=False)


def test_a_gripper_that_stops_apart_when_closed(own_robots: tuple[Path, KnowledgeBase]) -> None:
    _, kb = own_robots
    m = measure_hand(kb.robot("narrow_panda"))
    panda = measure_hand(load_kb(use_env=False).robot("panda"))
    assert m.closed_gap == pytest.approx(panda.closed_gap + 2 * 0.008, abs=1e-7)  # 16 mm apart when closed
    assert m.opening == pytest.approx(panda.opening, abs=1e-7) and m.stroke == pytest.approx(0.064 - 0.0, abs=1e-4)
    assert m.joints_for(0.05) == pytest.approx((0.025 + 0.00002,) * 2, abs=1e-6)  # each finger half the gap out
    assert m.joints_for(0.0) == pytest.approx((0.008, 0.008))  # it cannot close further


def test_a_gripper_named_by_its_driving_joint(own_robots: tuple[Path, KnowledgeBase]) -> None:
    _, kb = own_robots
    m = measure_hand(kb.robot("driver_only_panda"))
    # panda_finger_joint2 <mimic>s panda_finger_joint1; open and closed are the URDF's limits 0.04 and 0.008
    assert m.joints == ("panda_finger_joint1", "panda_finger_joint2")
    assert m.open_values == (0.04, 0.04) and m.closed_values == (0.008, 0.008)
    narrow = measure_hand(kb.robot("narrow_panda"))
    assert (m.opening, m.closed_gap, m.curve) == (narrow.opening, narrow.closed_gap, narrow.curve)


def test_a_gripper_without_a_movable_joint_says_what_is_supported(own_robots: tuple[Path, KnowledgeBase]) -> None:
    ttl, kb = own_robots
    with pytest.raises(HandError, match=r"gripper joint 'arm_finger_joint1' is a fixed joint\. Supported: a hand "
                       r"whose fingers are moved by prismatic, revolute or continuous joints") as err:
        measure_hand(kb.robot("fixed_gripper"))
    lines = ttl.read_text().splitlines()
    assert err.value.kind == "no_movable_gripper_joint" and err.value.subject == "fixed_gripper.arm"
    assert Path(err.value.path or "").name == ttl.name
    assert 'pc:joint "arm_finger_joint1" ; pc:open 0.06' in lines[(err.value.line or 0) - 1]
    with pytest.raises(HandError, match=r"is a fixed joint\. Supported: ") as again:  # loading says the same
        prepare(kb.robot("fixed_gripper"))
    assert (again.value.kind, again.value.line) == (err.value.kind, err.value.line)


def test_a_hand_type_measured_on_its_robot(kb: KnowledgeBase, own_robots: tuple[Path, KnowledgeBase]) -> None:
    for hand, robot in (("panda_hand", "panda"), ("pr2_gripper", "pr2")):
        spec, m = kb.hand_spec(hand), measure_hand(kb.robot(robot))
        assert (spec.max_opening, spec.finger_depth, spec.tcp_inset, spec.finger_width, spec.closed_gap) == (
            m.opening, m.finger_depth, m.tcp_inset, m.finger_width, max(m.closed_gap, 0.0))
    ttl, own = own_robots
    narrow = own.hand_spec("narrow_hand")  # the grasp generator's hand: it cannot close below 16 mm
    assert narrow.closed_gap == pytest.approx(0.016 - 0.00004, abs=1e-7)
    with pytest.raises(OntologyError, match=r"hand type twice_hand: states pc:maxOpening and pc:measuredOn p:panda; "
                       r"its geometry is measured on that robot's URDF, so say it once") as err:
        own.hand_spec("twice_hand")
    line = next(i for i, t in enumerate(ttl.read_text().splitlines(), 1) if t.startswith("p:twice_hand "))
    assert (Path(err.value.path or "").name, err.value.line) == (ttl.name, line)
    with pytest.raises(OntologyError, match=r"hand type lost_hand: pc:measuredOn 'pandaa' is no robot.*panda"):
        own.hand_spec("lost_hand")


def test_grounding_commands_the_measured_opening(own_robots: tuple[Path, KnowledgeBase]) -> None:
    """SAPIEN's own kinematics (pinocchio) agree: the pads stand as far apart as commanded, never below 16 mm."""
    from grounding.sim import RobotModel

    _, kb = own_robots
    model = RobotModel(kb.robot("narrow_panda"))
    arm = model.arm("arm")
    assert arm.closed_gap == pytest.approx(0.016 - 0.00004, abs=1e-7) and arm.max_opening == pytest.approx(0.07996)
    for gap in (0.02, 0.05, 0.07):
        values = {**model.home_values(), **dict(zip(arm.finger_joints, arm.fingers_for(gap)))}
        tcp = model.link_pose(arm.tcp_link, values).inv()
        left, right = (tcp * model.link_pose(f, values) for f in ("panda_leftfinger", "panda_rightfinger"))
        assert left.p[1] - right.p[1] - 2 * 0.00002 == pytest.approx(gap, abs=1e-6)  # pads 0.02 mm proud
        assert arm.opening_of(arm.fingers_for(gap)) == pytest.approx(gap, abs=1e-6)
    assert arm.fingers_for(0.0) == pytest.approx((0.008, 0.008)) and arm.opening_of((0.008, 0.008)) == arm.closed_gap



@pytest.mark.parametrize("tcp, between", [("0 0 0.1034", True), ("0 0 0.2", False), ("0 0.05 0.1034", False),
                                          ("0 0 0.1034 0 0 90", False)])
def test_whether_the_tool_frame_lies_between_the_pads(kb: KnowledgeBase, tcp: str, between: bool) -> None:
    from dataclasses import replace

    from kb import Pose

    desc = kb.robot("panda")
    arm = replace(desc.arm("arm"), tcp=Pose.parse(tcp))
    if tcp.endswith(" 90"):  # turned about z: the opening axis is no longer y, the fingers stand on x
        with pytest.raises(HandError, match=r"the finger pads do not move apart along the tool frame's y axis") as err:
            measure_hand(replace(desc, arms=(arm,)))
        assert err.value.kind == "gap_constant" and Path(err.value.path or "").name == "panda.ttl"
        return
    m = measure_hand(replace(desc, arms=(arm,)))
    assert m.tcp_between is between
    assert m.opening == pytest.approx(0.07996, abs=1e-7)  # the pads do not care where the tool frame is
