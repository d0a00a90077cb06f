"""Any object with a shape gets grasps: the default of ``p:_object``, its overrides, and the fit to the hand.

The objects and hands are written by the tests into a temporary ontology folder.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Callable

import pytest

from kb import KnowledgeBase
from kb.graspsets import explain
from reasoner.templates import lint

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "cli"))
from cli_run import run as cli  # noqa: E402

HEAD = ("@prefix pc: <https://w3id.org/pragmata/core#> .\n@prefix p: <https://w3id.org/pragmata/object#> .\n"
        "@prefix owl: <http://www.w3.org/2002/07/owl#> .\n@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .\n")

OBJECTS = """
p:plain_box a owl:Class ; rdfs:subClassOf p:_object ; pc:mass 0.2 ;
    pc:shape [ a pc:Box ; pc:size [ a pc:Extent ; pc:x 0.04 ; pc:y 0.07 ; pc:z 0.12 ] ; pc:offset [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.06 ] ] .
p:plain_can a owl:Class ; rdfs:subClassOf p:_object ; pc:mass 0.2 ;
    pc:shape [ a pc:Cylinder ; pc:radius 0.03 ; pc:height 0.12 ; pc:offset [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.06 ] ] .
p:scanned_squeeze a owl:Class ; rdfs:subClassOf p:_squeeze_bottle ; pc:mass 0.3 ;
    pc:shape [ a pc:Mesh ; pc:mesh "squeeze.stl" ; pc:anchor "bottom" ] ;
    pc:taskFrame [ pc:name "outlet" ; pc:pose [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.15 ] ] .
p:top_only_box a owl:Class ; rdfs:subClassOf p:plain_box ;
    pc:graspSet [ a pc:GraspSet ; pc:hand p:two_finger ; pc:pattern [ a pc:BoxGrasps ; pc:faces "top" ] ] .
p:untouchable_box a owl:Class ; rdfs:subClassOf p:plain_box ;
    pc:graspSet [ a pc:GraspSet ; pc:hand p:two_finger ] .
p:tiny_gripper a owl:Class ; rdfs:subClassOf p:two_finger ;
    pc:maxOpening 0.0577 ; pc:fingerDepth 0.05 ; pc:fingerWidth 0.02 ; pc:tcpInset 0.01 .
"""


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    import trimesh

    path = tmp_path_factory.mktemp("user") / "ontology"
    path.mkdir()
    trimesh.creation.cylinder(radius=0.025, height=0.15, sections=24).export(path / "squeeze.stl")
    (path / "objects.ttl").write_text(HEAD + OBJECTS)
    return path


@pytest.fixture(scope="module")
def user_kb(folder: Path) -> KnowledgeBase:
    from kb import load_kb

    return load_kb([folder], use_env=False)


def test_a_box_with_only_a_shape_gets_box_grasps_from_the_default(user_kb: KnowledgeBase) -> None:
    grasps = user_kb.get_prop("plain_box", "graspSet", key="two_finger")
    assert grasps and {g.name.split("_")[1] for g in grasps} == {"top", "side"}
    found = explain(user_kb, "plain_box", "two_finger")
    assert found is not None and found.source.cls == "_object" and found.source.file.name == "families.ttl"
    assert all(c.pattern == "BoxGrasps" and c.cls == "_object" for c in found.items)
    # the Panda asks: the same default, sized for its own fingers
    assert user_kb.get_prop("plain_box", "graspSet", key="panda_hand")


def test_a_cylinder_with_only_a_shape_gets_ring_grasps(user_kb: KnowledgeBase) -> None:
    grasps = user_kb.get_prop("plain_can", "graspSet", key="two_finger")
    assert [g.name for g in grasps][:2] == ["ring_180", "ring_225"] and len(grasps) == 8
    assert all(g.width == pytest.approx(0.06) for g in grasps)


def test_a_mesh_only_object_under_a_family_gets_antipodal_grasps_and_meets_requirements(
        user_kb: KnowledgeBase) -> None:
    """The family ``_bottle`` writes ring grasps; a mesh has no cylinder to size them: the default applies."""
    grasps = user_kb.get_prop("scanned_squeeze", "graspSet", key="two_finger")
    assert grasps and all(g.name.startswith("antipodal_") for g in grasps)
    found = explain(user_kb, "scanned_squeeze", "two_finger")
    assert found is not None and {c.pattern for c in found.items} == {"AntipodalGrasps"}
    problems = [i for i in lint(user_kb) if "scanned_squeeze" in i.subject]
    assert problems == []


def test_a_class_overrides_the_default_and_can_say_no_grasps(user_kb: KnowledgeBase) -> None:
    top = user_kb.get_prop("top_only_box", "graspSet", key="two_finger")
    assert top and all(g.name.startswith("box_top") for g in top)
    assert explain(user_kb, "top_only_box", "two_finger").source.cls == "top_only_box"
    assert user_kb.get_prop("untouchable_box", "graspSet", key="two_finger") == []
    assert user_kb.get_prop("untouchable_box", "graspSet", key="panda_hand") == []  # inherited by hand type


def test_grasps_are_filtered_by_the_hands_opening(user_kb: KnowledgeBase) -> None:
    """A 57.7 mm gripper and a 60 mm can: the ring grasps do not fit (widest = 57.7 - 8 mm)."""
    assert user_kb.get_prop("plain_can", "graspSet", key="tiny_gripper") == []
    found = explain(user_kb, "plain_can", "tiny_gripper")
    assert found is not None and len(found.items) == 8
    kinds = {c.misfit.kind for c in found.items if c.misfit is not None}
    assert kinds == {"too_wide"} and found.items[0].misfit.value == pytest.approx(0.06)
    assert found.items[0].misfit.limit == pytest.approx(0.0577 - 0.008)
    # the box's 4 cm side fits the same hand: box grasps are made for it
    assert user_kb.get_prop("plain_box", "graspSet", key="tiny_gripper")


def test_show_hand_lists_each_grasp_with_its_source(folder: Path) -> None:
    out, _ = cli("show", "plain_can", "--hand", "tiny_gripper", "-O", str(folder))
    assert "grasps of plain_can for hand type tiny_gripper (opening 0.0577 m" in out
    assert "grasp set from ontology/families.ttl:" in out or "families.ttl:" in out
    line = next(ln for ln in out.splitlines() if ln.strip().startswith("ring_180"))
    assert "does not fit: object width 0.0600 m" in line
    assert "generated by pc:RingGrasps declared at" in line and "families.ttl:" in line and "(_object)" in line
    assert "0 of 8 grasp(s) fit hand type tiny_gripper" in out
    out, _ = cli("show", "top_only_box", "--hand", "two_finger", "-O", str(folder))
    assert "generated by pc:BoxGrasps declared at" in out and "objects.ttl:" in out and "(top_only_box)" in out


def test_show_hand_lists_written_grasps_at_their_line(tmp_path: Path,
                                                      fresh_kb: Callable[..., KnowledgeBase]) -> None:
    folder = tmp_path / "o"
    folder.mkdir()
    (folder / "x.ttl").write_text(HEAD + """
p:handled_box a owl:Class ; rdfs:subClassOf p:_object ;
    pc:shape [ a pc:Box ; pc:size [ a pc:Extent ; pc:x 0.05 ; pc:y 0.05 ; pc:z 0.1 ] ; pc:offset [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.05 ] ] ;
    pc:graspSet [ a pc:GraspSet ; pc:hand p:two_finger ;
        pc:grasp [ a pc:Grasp ; pc:name "by_hand" ; pc:graspFrame [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.07 ; pc:roll 180.0 ] ;
                   pc:approachFrame [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.17 ; pc:roll 180.0 ] ; pc:approachHand 0.08 ; pc:preGrasp 0.078 ;
                   pc:graspWidth 0.06 ] ] .
p:tiny_gripper a owl:Class ; rdfs:subClassOf p:two_finger ;
    pc:maxOpening 0.0577 ; pc:fingerDepth 0.05 ; pc:fingerWidth 0.02 ; pc:tcpInset 0.01 .
""")
    out, _ = cli("show", "handled_box", "--hand", "panda_hand", "-O", str(folder))
    line = next(ln for ln in out.splitlines() if ln.strip().startswith("by_hand"))
    assert " fits " in line and "written at " in line and "x.ttl:9 (handled_box)" in line
    # a written grasp states no width: its 78 mm pre-grasp opening is more than this hand opens
    kb = fresh_kb(extra=[folder])
    assert kb.get_prop("handled_box", "graspSet", key="tiny_gripper") == []
    found = explain(kb, "handled_box", "tiny_gripper")
    assert found is not None and found.items[0].misfit is not None
    assert (found.items[0].misfit.kind, found.items[0].misfit.what) == ("too_wide", "pre-grasp opening")


def test_a_bad_for_shape_is_an_error_at_its_line(tmp_path: Path, fresh_kb: Callable[..., KnowledgeBase]) -> None:
    from kb.errors import OntologyError

    folder = tmp_path / "o"
    folder.mkdir()
    (folder / "x.ttl").write_text(HEAD + """
p:cone_thing a owl:Class ; rdfs:subClassOf p:_object ;
    pc:graspSet [ a pc:GraspSet ; pc:hand p:two_finger ; pc:pattern [ a pc:BoxGrasps ; pc:forShape pc:Cone ] ] .
""")
    with pytest.raises(OntologyError, match=r"x\.ttl:7: .*pc:forShape 'Cone' must be one of pc:Box"):
        fresh_kb(extra=[folder])


def test_a_mesh_wider_than_the_hand_says_so(tmp_path: Path, fresh_kb: Callable[..., KnowledgeBase]) -> None:
    """A 20 cm scanned drum: the default's antipodal pattern makes nothing, and says it is too wide."""
    import trimesh

    folder = tmp_path / "o"
    folder.mkdir()
    trimesh.creation.cylinder(radius=0.1, height=0.15, sections=24).export(folder / "drum.stl")
    (folder / "x.ttl").write_text(HEAD + """
p:scanned_drum a owl:Class ; rdfs:subClassOf p:_object ; pc:mass 1.0 ;
    pc:shape [ a pc:Mesh ; pc:mesh "drum.stl" ; pc:anchor "bottom" ] .
""")
    kb = fresh_kb(extra=[folder])
    assert kb.get_prop("scanned_drum", "graspSet", key="two_finger") == []
    found = explain(kb, "scanned_drum", "two_finger")
    assert found is not None and not found.items
    (misfit, origin), = found.misfits()
    assert misfit.kind == "too_wide" and misfit.value == pytest.approx(0.15, abs=0.01)
    assert origin.startswith("pc:AntipodalGrasps declared at") and "(_object)" in origin
