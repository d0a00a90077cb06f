"""Grasps generated from an object's own geometry: box face grasps and seeded antipodal grasps."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np
import pytest

from kb import KnowledgeBase
from kb.errors import OntologyError
from kb.grasps import PRE_MARGIN, object_mesh

FIXTURES = Path(__file__).resolve().parent.parent / "fixtures"
OBJECTS = FIXTURES / "objects" / "ontology"
HEAD = ("@prefix pc: <https://w3id.org/pragmata/core#> .\n@prefix p: <https://w3id.org/pragmata/object#> .\n"
        "@prefix owl: <http://www.w3.org/2002/07/owl#> .\n@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .\n")


def extra(tmp_path: Path, text: str) -> Path:
    folder = tmp_path / "o"
    folder.mkdir(exist_ok=True)
    (folder / "x.ttl").write_text(HEAD + text)
    return folder


def axes(g) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # noqa: ANN001
    r = g.grasp_frame.rotation()
    return r[:, 0], r[:, 1], r[:, 2]


def test_box_grasps_of_a_cereal_box(fresh_kb: Callable[..., KnowledgeBase]) -> None:
    kb = fresh_kb(extra=[OBJECTS])
    grasps = kb.get_prop("cereal_box", "graspSet", key="two_finger")
    names = [g.name for g in grasps]
    assert names and all(n.startswith(("box_top_", "box_side_")) for n in names)
    assert {n.split("_")[1] for n in names} == {"top", "side"}
    assert [g.rank for g in grasps] == sorted(g.rank for g in grasps)
    for g in grasps:
        x, y, z = axes(g)
        # the fingers close across the 6 cm side (x), never across the 15 cm one the hand cannot span
        assert abs(y[0]) == pytest.approx(1.0)
        assert g.grasp == pytest.approx(0.05) and g.pre_grasp == pytest.approx(0.06 + 2 * PRE_MARGIN)
        # the tool frame is inside the box, and the approach frame 10 cm back along the approach axis
        p = np.asarray(g.grasp_frame.p)
        assert abs(p[0]) <= 0.03 and abs(p[1]) <= 0.075 and 0 < p[2] < 0.22
        assert np.allclose(g.approach_frame.p, p - 0.10 * z)
        if g.name.startswith("box_top"):
            assert z == pytest.approx([0, 0, -1])
            assert p[2] == pytest.approx(0.22 - 0.04)  # as deep as the fingers allow: depth - inset - clearance
        else:
            assert abs(z[1]) == pytest.approx(1.0) and x == pytest.approx([0, 0, 1])
            assert p[2] == pytest.approx(0.11)  # pc:heightFraction 0.5
    # side grasps pass through the centre: they rank before the top grasps
    assert names[0].startswith("box_side")


def test_hand_type_geometry_comes_from_the_ontology(tmp_path: Path, fresh_kb: Callable[..., KnowledgeBase]) -> None:
    hands = """
p:narrow_hand a owl:Class ; rdfs:subClassOf p:_hand ; pc:maxOpening 0.05 ; pc:fingerDepth 0.04 ; pc:tcpInset 0.01 .
p:wide_hand a owl:Class ; rdfs:subClassOf p:_hand ; pc:maxOpening 0.2 ; pc:fingerDepth 0.08 ; pc:tcpInset 0.01 .
p:flat_box a owl:Class ; rdfs:subClassOf p:_object ;
    pc:shape [ a pc:Box ; pc:size [ a pc:Extent ; pc:x 0.06 ; pc:y 0.15 ; pc:z 0.22 ] ; pc:offset [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.11 ] ] ;
"""
    def folder(name: str, hand: str) -> Path:
        path = tmp_path / name
        path.mkdir()
        (path / "x.ttl").write_text(HEAD + hands + f'    pc:graspSet [ a pc:GraspSet ; pc:hand p:{hand} ; '
                                    f'pc:pattern [ a pc:BoxGrasps ] ] .\n')
        return path

    # a hand that cannot close on any face, and a hand type with no class: errors when the kb loads
    with pytest.raises(OntologyError, match=r"x\.ttl:\d+: .*no face of the box .* fits hand 'narrow_hand'"):
        fresh_kb(extra=[folder("narrow", "narrow_hand")])
    with pytest.raises(OntologyError, match="hand type 'no_hand' has no class p:no_hand"):
        fresh_kb(extra=[folder("none", "no_hand")])
    kb = fresh_kb(extra=[folder("wide", "wide_hand")])
    wide = kb.get_prop("flat_box", "graspSet", key="wide_hand")
    # a wider hand also closes across the 15 cm side
    assert any(abs(axes(g)[1][1]) == pytest.approx(1.0) for g in wide)
    top = next(g for g in wide if g.name.startswith("box_top"))
    assert top.grasp_frame.p[2] == pytest.approx(0.22 - (0.08 - 0.01 - 0.005))


def test_antipodal_grasps_of_a_scanned_mesh(kb: KnowledgeBase) -> None:
    grasps = kb.get_prop("mustard_bottle", "graspSet", key="two_finger")
    assert [g.name for g in grasps] == [f"antipodal_{i}" for i in range(16)]
    hand = kb.hand_spec("two_finger")
    geo = kb.get_prop("mustard_bottle", "geometry")
    hull = object_mesh(geo)  # what collides: the hull
    from trimesh.ray.ray_triangle import RayMeshIntersector

    rays = RayMeshIntersector(hull)
    for g in grasps:
        x, y, z = axes(g)
        assert np.allclose(np.cross(y, z), x) and float(z[2]) <= 0.5  # right-handed; never from below
        width = g.pre_grasp - 2 * PRE_MARGIN
        assert 0 < width <= hand.widest
        assert np.allclose(g.approach_frame.p, np.asarray(g.grasp_frame.p) - 0.10 * z)
        # the closing axis runs through the object: both finger pads meet its surface at half the width
        c = np.asarray(g.grasp_frame.p)
        for d in (y, -y):
            hits, _, _ = rays.intersects_location([c], [d])
            assert len(hits) >= 1
            assert float(np.linalg.norm(hits - c, axis=1).min()) == pytest.approx(width / 2, abs=2e-3)


def test_antipodal_grasps_are_seeded(tmp_path: Path, fresh_kb: Callable[..., KnowledgeBase]) -> None:
    folder = extra(tmp_path, """
p:mustard_seed1 a owl:Class ; rdfs:subClassOf p:mustard_bottle ;
    pc:graspSet [ a pc:GraspSet ; pc:hand p:two_finger ;
        pc:pattern [ a pc:AntipodalGrasps ; pc:samples 300 ; pc:count 16 ; pc:seed 1 ] ] .
""")
    a = fresh_kb(extra=[folder])
    b = fresh_kb(extra=[folder])
    same = [(g.name, g.grasp_frame) for g in a.get_prop("mustard_bottle", "graspSet", key="two_finger")]
    assert same == [(g.name, g.grasp_frame) for g in b.get_prop("mustard_bottle", "graspSet", key="two_finger")]
    other = [g.grasp_frame for g in a.get_prop("mustard_seed1", "graspSet", key="two_finger")]
    assert other != [f for _, f in same]


def test_no_hand_written_grasps_in_these_classes(fresh_kb: Callable[..., KnowledgeBase]) -> None:
    kb = fresh_kb(extra=[OBJECTS])
    where = "?c rdfs:subClassOf* ?fam . VALUES ?fam { p:_box p:_solid } ?c pc:graspSet ?s . "
    assert len(kb.query(f"SELECT ?c WHERE {{ {where} ?s pc:grasp ?g }}").rows) == 0
    patterns = {r[0].value.rsplit("#", 1)[-1] for r in kb.query(f"SELECT ?c WHERE {{ {where} ?s pc:pattern ?g }}").rows}
    assert {"_box", "_solid"} <= patterns  # the grasp sets there are, are patterns (tamp.ttl's blocks: top-only ones)
