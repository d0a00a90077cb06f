"""Robot descriptions read from Turtle (kb/robots.py): fields, file resolution, located errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from kb import OntologyError, load_kb
from kb.robots import resolve_file

PREFIXES = """@prefix pc: <https://w3id.org/pragmata/core#> .
@prefix p: <https://w3id.org/pragmata/object#> .
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
"""


def test_the_panda_as_described() -> None:
    desc = load_kb(use_env=False).robot("panda")
    arm = desc.arm("arm")
    assert (arm.root, arm.tip, arm.hand, arm.cls) == ("panda_link0", "panda_hand", "panda_hand", "panda_arm")
    assert arm.tcp.p == (0.0, 0.0, 0.1034) and desc.base.p == (0.2, -0.15, 0.75)
    # named alone: open and closed are the URDF's limits, the second finger follows (kb/hands.py)
    assert [(g.name, g.open, g.closed) for g in arm.gripper] == [("panda_finger_joint1", None, None)]
    assert len(arm.home) == 7 and arm.finger_links == ("panda_leftfinger", "panda_rightfinger")
    assert desc.urdf.is_file() and desc.srdf is not None and desc.srdf.is_file()  # package://example-robot-data/...
    assert arm.at("home").file is not None and arm.at("home").file.name == "panda.ttl"


def test_files_resolve_relative_to_the_turtle_file_or_a_package(tmp_path: Path) -> None:
    ttl = tmp_path / "onto" / "bot.ttl"
    assert resolve_file("../urdf/bot.urdf", ttl) == tmp_path / "urdf" / "bot.urdf"
    assert resolve_file("package://grounding/robots/justin.urdf", ttl).is_file()
    assert str(resolve_file("package://no_such_package/x.urdf", ttl)) == "package:/no_such_package/x.urdf"


@pytest.mark.parametrize("statement, line, message", [
    ('pc:gripperJoint [ a pc:GripperJoint ; pc:joint "f1" ; pc:open 0.06 ]', 8,
     r"pc:gripperJoint of 'f1' states pc:open or pc:closed alone: give both, or neither"),
    ('pc:gripperJoint [ a pc:GripperJoint ; pc:joint "f1" ; pc:open "wide" ; pc:closed 0.0 ]', 8,
     r"pc:gripperJoint: pc:open 'wide' is not a number"),
    ('pc:tcp [ a pc:Extent ; pc:x 0.0 ; pc:y 0.0 ]', 8, r"pc:tcp takes a pc:Pose, not a pc:Extent"),
])
def test_malformed_statements_name_their_line(tmp_path: Path, statement: str, line: int, message: str) -> None:
    (tmp_path / "bot.ttl").write_text(PREFIXES + f"""p:bot a owl:Class ; rdfs:subClassOf p:_robot ; rdfs:label "bot" ;
    pc:urdf "bot.urdf" ;
    pc:manipulator [ a pc:Manipulator ; pc:name "arm" ; pc:class p:lwr_arm ; pc:root "a" ; pc:tip "b" ;
                     {statement} ;
                     pc:fingerLink "f1" , "f2" ; pc:home [ a pc:JointValue ; pc:joint "j1" ; pc:value 0.0 ] ] .
""")
    kb = load_kb([tmp_path], use_env=False)
    with pytest.raises(OntologyError, match=message) as err:
        kb.robot("bot")
    assert (Path(err.value.path or "").name, err.value.line) == ("bot.ttl", line)
