"""Grasp sets follow hand-type inheritance: a hand type below ``two_finger`` takes its sets unless it has its own."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import pytest

from kb import KnowledgeBase

HEAD = ("@prefix pc: <https://w3id.org/pragmata/core#> .\n@prefix p: <https://w3id.org/pragmata/object#> .\n"
        "@prefix owl: <http://www.w3.org/2002/07/owl#> .\n@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .\n")


def test_each_gripper_has_its_own_hand_type_below_two_finger(kb: KnowledgeBase) -> None:
    assert kb.hand_types("panda_hand") == ("panda_hand", "two_finger")
    assert kb.hand_types("pr2_gripper") == ("pr2_gripper", "two_finger")
    assert kb.hand_types("two_finger") == ("two_finger",)
    assert kb.get_prop("panda_arm", "hand") == "panda_hand" and kb.get_prop("pr2_arm", "hand") == "pr2_gripper"
    panda, lwr = kb.hand_spec("panda_hand"), kb.hand_spec("two_finger")
    # measured on the Panda's URDF (pc:measuredOn): 2 x 0.04 m of travel, pads 0.02 mm proud of the fingers
    assert panda.max_opening == pytest.approx(0.08, abs=1e-4) and panda.finger_depth < lwr.finger_depth


def test_an_inherited_pattern_is_sized_for_the_asking_hand(kb: KnowledgeBase) -> None:
    """``tamp_block``'s box grasps are written for ``two_finger``; the Panda gets them for its own fingers."""
    lwr = kb.get_prop("tamp_block", "graspSet", key="two_finger")
    panda = kb.get_prop("tamp_block", "graspSet", key="panda_hand")
    assert [g.name for g in panda] == [g.name for g in lwr]
    hand = kb.hand_spec("panda_hand")
    top_lwr = next(g for g in lwr if g.name.startswith("box_top"))
    top = next(g for g in panda if g.name == top_lwr.name)
    # 0.10 m high block: the tool frame as deep as the Panda's fingers allow, shallower than the LWR hand's
    assert top.grasp_frame.p[2] == pytest.approx(0.10 - hand.reach)
    assert top.grasp_frame.p[2] > top_lwr.grasp_frame.p[2]
    assert max(g.approach_hand for g in panda) <= hand.max_opening + 1e-9
    # the source is where the set was written (the two_finger set of the block class)
    _, src = kb.get_prop_with_source("tamp_block", "graspSet", key="panda_hand")
    assert src is not None and src.cls == kb.get_prop_with_source("tamp_block", "graspSet", key="two_finger")[1].cls


def test_a_hand_types_own_set_wins_over_the_inherited_one(tmp_path: Path,
                                                          fresh_kb: Callable[..., KnowledgeBase]) -> None:
    folder = tmp_path / "o"
    folder.mkdir()
    (folder / "x.ttl").write_text(HEAD + """
p:own_block a owl:Class ; rdfs:subClassOf p:tamp_block ;
    pc:graspSet [ a pc:GraspSet ; pc:hand p:panda_hand ;
        pc:grasp [ a pc:Grasp ; pc:name "only_this" ; pc:graspFrame [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.07 ; pc:roll 180.0 ] ;
                   pc:approachFrame [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.17 ; pc:roll 180.0 ] ; pc:approachHand 0.08 ; pc:preGrasp 0.078 ;
                   pc:graspWidth 0.06 ] ] .
""")
    kb = fresh_kb(extra=[folder])
    assert [g.name for g in kb.get_prop("own_block", "graspSet", key="panda_hand")] == ["only_this"]
    # the other hands still inherit the block's two_finger set
    assert "only_this" not in [g.name for g in kb.get_prop("own_block", "graspSet", key="pr2_gripper")]
    assert kb.get_prop("own_block", "graspSet", key="pr2_gripper")
    # a hand type that is not below two_finger inherits nothing
    (folder / "y.ttl").write_text(HEAD + """
p:suction a owl:Class ; rdfs:subClassOf p:_hand ; pc:maxOpening 0.05 ; pc:fingerDepth 0.03 ; pc:tcpInset 0.01 .
""")
    kb = fresh_kb(extra=[folder])
    assert kb.hand_types("suction") == ("suction",)
    assert kb.get_prop("tamp_block", "graspSet", key="suction", default=None) is None


def test_an_inherited_pattern_that_fits_no_grasp_of_the_hand_gives_none(kb: KnowledgeBase) -> None:
    """The mug's antipodal pattern (written for two_finger) has no pair the Panda's 8 cm hand can take
    without the mug reaching its palm: no grasps for that hand, not an error."""
    assert kb.get_prop("mug", "graspSet", key="two_finger")
    assert kb.get_prop("mug", "graspSet", key="panda_hand") == []
