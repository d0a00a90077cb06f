"""Layouts drawn from the seed (kb/layouts.py): the peer's ``packed`` and ``blocked`` (docs/tamp.md, "Drawn layouts")."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from kb import load_kb, load_scene
from kb.errors import SceneError
from kb.layouts import MAX_DRAWS, MIN_DISTANCE, LayoutError, peer_packed, rect_distance
from kb.pose import Pose

ROOT = Path(__file__).resolve().parent.parent.parent
FIX = ROOT / "tests" / "fixtures" / "kb" / "layouts"


def _load(scene: str, robot: str | None = None, seed: int = 0):  # noqa: ANN202 - (kb, Scene)
    kb = load_kb(use_env=False)
    return kb, load_scene(kb, ROOT / "scenes" / f"{scene}.yaml", robot=robot, seed=seed)


def _rect(kb, name: str, half: float) -> tuple[float, float, float, float, float]:  # noqa: ANN001
    p = kb.world.pose(name)
    return (float(p.p[0]), float(p.p[1]), math.radians(p.rpy_deg()[2]), half, half)


def test_rect_distance() -> None:
    assert rect_distance((0, 0, 0, 0.5, 0.5), (2, 0, 0, 0.5, 0.5)) == pytest.approx(1.0)
    assert rect_distance((0, 0, 0, 0.5, 0.5), (0.9, 0.9, 0, 0.5, 0.5)) == 0.0  # overlap
    # a square turned by 45 degrees: its corner at 0.5 * sqrt(2) from its centre
    assert rect_distance((0, 0, math.pi / 4, 0.5, 0.5), (2, 0, 0, 0.5, 0.5)) == pytest.approx(1.5 - 0.5 * math.sqrt(2))


@pytest.mark.parametrize("robot", ["justin", "pr2", "panda"])
def test_packed_layout_follows_the_peers_rules_and_passes_the_physical_checks(robot: str) -> None:
    kb, sc = _load("packed_peer", robot, seed=3)  # load_scene ran kb.physical's checks on the drawn world
    assert sc.objects == ("counter", "plate", "b1", "b2", "b3", "b4", "b5")
    table = kb.world.pose("counter")
    assert (table.inv() * kb.world.pose("plate")).p[:2] == pytest.approx((0.0, 0.0))  # the plate at the centre
    rects = {"plate": _rect(kb, "plate", 0.135), **{f"b{i}": _rect(kb, f"b{i}", 0.035) for i in range(1, 6)}}
    for a, b in itertools.combinations(rects, 2):
        assert rect_distance(rects[a], rects[b]) >= MIN_DISTANCE - 1e-9, (a, b)
    yaws = set()
    for i in range(1, 6):
        local = table.inv() * kb.world.pose(f"b{i}")
        assert abs(local.p[0]) <= 0.3 and abs(local.p[1]) <= 0.6 and local.p[2] == pytest.approx(0.73)
        assert kb.world.holds("on", f"b{i}", "counter")
        yaws.add(round(local.rpy_deg()[2] % 90, 1))
    assert len(yaws) > 1  # random yaw, not one fixed orientation


def test_packed_layout_is_drawn_from_the_seed() -> None:
    poses = []
    for seed in (0, 0, 1):
        kb, _ = _load("packed_peer", seed=seed)
        poses.append([tuple(np.round(kb.world.pose(f"b{i}").p, 9)) for i in range(1, 6)])
    assert poses[0] == poses[1] and poses[0] != poses[2]


def test_a_layout_that_cannot_be_drawn_is_refused_after_a_count_of_draws() -> None:
    rng = np.random.default_rng(0)
    with pytest.raises(LayoutError, match="no spot for b") as e:
        peer_packed(rng, Pose((0.7, 0.0, 0.0)), seed=0, blocks=40)  # 40 blocks 5 cm apart: no room on 0.6 x 1.2 m
    assert e.value.kind == "no_layout" and e.value.draws == MAX_DRAWS and e.value.obj.startswith("b")


def test_blocked_layout_has_the_peers_geometry() -> None:
    kb, sc = _load("blocked_peer", "panda")
    assert set(sc.objects) == {"counter", "wide_plate", "walls", "target", "blocker"}
    table = kb.world.pose("counter")
    at = {n: (table.inv() * kb.world.pose(n)).p for n in sc.objects}
    assert at["wide_plate"][:2] == pytest.approx((0.0, -0.3)) and at["target"][:2] == pytest.approx((0.0, 0.3))
    assert at["blocker"][:2] == pytest.approx((-0.15, 0.3))  # 15 cm in front: towards the robot (-x)
    walls = kb.get_prop("walls", "geometry").shapes
    sides = sorted(s.offset.p[1] for s in walls if s.size[0] == pytest.approx(0.15))
    assert sides == pytest.approx([-0.15, 0.15])  # side walls 0.30 m apart
    (back,) = [s for s in walls if s.size[1] == pytest.approx(0.30)]
    assert back.offset.p[0] == pytest.approx(0.15) and back.size[2] == pytest.approx(0.14)
    grasps = kb.get_prop("target", "graspSet", key="panda_arm")
    assert grasps and all("top" not in g.name for g in grasps)  # side grasps only


@pytest.mark.parametrize("case, message", [
    ("unknown_layout", r"unknown_layout\.yaml:4: layout: unknown layout 'peer_packd'.*peer_packed"),
    ("no_table_for_robot", r"no_table_for_robot\.yaml:5: layout: no table pose for robot 'justin' \(given for panda\)"),
])
def test_bad_layouts_are_refused_at_their_line(case: str, message: str) -> None:
    kb = load_kb(use_env=False)
    with pytest.raises(SceneError, match=message):
        load_scene(kb, FIX / f"{case}.yaml")
    assert not kb.world.instances()  # a refused scene leaves the world as it was
