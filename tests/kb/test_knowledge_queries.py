"""Every query of docs/knowledge-queries.md runs and gives the answer the page states (the one asked at a
shared-world server, marked ``server=``, runs on a real server in ``tests/server/test_typed_world.py``)."""

from __future__ import annotations

import re
from decimal import Decimal
from pathlib import Path

import pytest

from kb import KnowledgeBase, load_kb, load_scene

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "knowledge-queries.md"
BLOCK = re.compile(r"<!-- query: (\w+)(?: (scene|server)=(\w+))? -->\n```sparql\n(.*?)```", re.S)

#: the answers the page states, as rows of lexical values (prefixed names for IRIs)
ANSWERS = {
    "substitutes": [("w:stone",)],
    "heavy_and_flat": [("p:stone", "0.73", "0.06")],
    "grasps_fit_8cm": [("p:hedge_shear", "handle1_top", "0.08"), ("p:hedge_shear", "handle2_under", "0.08")],
    "grasps_fit_hand": [("p:hedge_shear", "handle1_top", "0.08", "0.12"),
                        ("p:hedge_shear", "handle2_under", "0.08", "0.12"),
                        ("p:ketchup_dispenser", "pump_top", "0.09", "0.12")],
    "load": [("w:table", "0.755", "3")],
    "wide_boxes": [("p:blue_region", "0.16"), ("p:cabbage", "0.07"), ("p:cubby", "0.3"), ("p:goal_spot", "0.07"),
                   ("p:ketchup_dispenser", "0.22"), ("p:ketchup_dispenser", "0.12"), ("p:narrow_tray", "0.16"),
                   ("p:partition_wall", "0.1"), ("p:plate", "0.27"), ("p:red_region", "0.16"), ("p:sink", "0.2"), ("p:sponge", "0.07"),
                   ("p:stack_block", "0.06"), ("p:stone", "0.06"), ("p:stove", "0.2"), ("p:table", "0.7"),
                   ("p:tall_block", "0.07"), ("p:tamp_block", "0.07"), ("p:tamp_table", "0.6"), ("p:tray", "0.2"),
                   ("p:wide_plate", "0.6")],
    "box_tops": [("p:blue_block", "0.08"), ("p:blue_region", "0.002"), ("p:cabbage", "0.1"),
                 ("p:claw_hammer", "0.03"), ("p:cubby", "0.38"), ("p:goal_spot", "0.002"), ("p:narrow_tray", "0.03"),
                 ("p:partition_wall", "1"), ("p:peer_u_walls", "0.14"), ("p:plate", "0.01"), ("p:red_block", "0.08"), ("p:red_region", "0.002"),
                 ("p:sink", "0.01"), ("p:sponge", "0.04"), ("p:stack_block", "0.06"), ("p:stone", "0.05"),
                 ("p:stove", "0.02"), ("p:table", "0.75"), ("p:tall_block", "0.14"), ("p:tamp_block", "0.1"),
                 ("p:tamp_table", "0.73"), ("p:tray", "0.03"), ("p:u_walls", "0.14"), ("p:wide_plate", "0.01")],
    "near_point": [("w:small_bottle", "0.3741"), ("w:tray", "0.4185")],
}
#: the queries asked at a server, run by tests/server/test_typed_world.py
SERVER_QUERIES = ("failures_since",)

BLOCKS = BLOCK.findall(DOC.read_text())
QUERIES = [(name, scene, text) for name, where, scene, text in BLOCKS if where != "server"]


def _shown(term: object) -> str:
    value = getattr(term, "value", str(term))
    for prefix, ns in (("p", "https://w3id.org/pragmata/object#"), ("w", "https://w3id.org/pragmata/world#")):
        if value.startswith(ns):
            return f"{prefix}:{value[len(ns):]}"
    try:
        return str(Decimal(value).normalize()) if re.fullmatch(r"-?[\d.]+", value) else value
    except ArithmeticError:
        return value


def test_the_page_has_every_query() -> None:
    assert sorted(name for name, _, _ in QUERIES) == sorted(ANSWERS)
    assert tuple(name for name, where, _, _ in BLOCKS if where == "server") == SERVER_QUERIES


@pytest.fixture(scope="module")
def worlds() -> dict[str, KnowledgeBase]:
    out = {}
    for scene in sorted({s for _, s, _ in QUERIES if s}):
        k = load_kb(use_env=False)
        load_scene(k, ROOT / "scenes" / f"{scene}.yaml")
        out[scene] = k
    return out


@pytest.mark.parametrize("name,scene,text", QUERIES, ids=[q[0] for q in QUERIES])
def test_query_gives_the_stated_answer(name: str, scene: str, text: str, kb: KnowledgeBase,
                                       worlds: dict[str, KnowledgeBase]) -> None:
    k = worlds[scene] if scene else kb
    rows = [tuple(_shown(t) for t in row) for row in k.query(text).rows]
    assert rows == ANSWERS[name]


def test_box_tops_agree_with_the_kbs_geometry(kb: KnowledgeBase) -> None:
    text = next(t for n, _, t in QUERIES if n == "box_tops")
    for cls, top in kb.query(text).rows:
        name = cls.value.rsplit("#", 1)[-1]
        assert float(top.value) == pytest.approx(kb.get_prop(name, "geometry").height())


def test_the_point_is_the_right_shoulder_and_nothing_is_within_half_a_metre(worlds: dict[str, KnowledgeBase]) -> None:
    k = worlds["pick_and_place"]
    text = next(t for n, _, t in QUERIES if n == "near_point")
    (arm,) = [m for m in k.robot(k.world.robot() or "").manipulators if m.name == "right_arm"]
    assert arm.shoulder is not None
    shoulder = k.world.base_pose().apply(arm.shoulder)
    stated = re.search(r"VALUES \(\?px \?py \?pz \?r\) \{ \(([-\d.]+) ([-\d.]+) ([-\d.]+) 0\.65\) \}", text)
    assert stated is not None
    assert [float(v) for v in stated.groups()] == pytest.approx(list(shoulder), abs=1e-9)
    for name, d2 in ANSWERS["near_point"]:  # the squared distances, from the typed poses
        assert float(d2) == pytest.approx(float(((k.world.pose(name[2:]).p - shoulder) ** 2).sum()), abs=1e-9)
    assert not k.query(text.replace(" 0.65) }", " 0.5) }")).rows
