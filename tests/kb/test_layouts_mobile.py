"""Layouts for mobile robots (kb/layouts.py): PDDLStream's ``blocked`` on two tables 9 m apart with its spare
targets, and ``packed`` with the robot 1 m before the table; where the robot starts comes from the layout."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from kb import load_kb, load_scene
from kb.errors import SceneError
from kb.layouts import SPARE_DISTANCE, LayoutError, peer_blocked_apart, rect_distance
from kb.pose import Pose

ROOT = Path(__file__).resolve().parent.parent.parent


def _load(scene: str, robot: str, seed: int = 0):  # noqa: ANN202 - (kb, Scene)
    kb = load_kb(use_env=False)
    return kb, load_scene(kb, ROOT / "scenes" / f"{scene}.yaml", robot=robot, seed=seed)


@pytest.mark.parametrize("robot", ["pr2_mobile", "justin_mobile"])
def test_blocked_apart_has_two_tables_nine_metres_apart_and_the_robot_two_metres_from_the_first(robot: str) -> None:
    kb, sc = _load("blocked_mobile", robot)
    assert sc.objects == ("counter", "wide_plate", "walls", "target", "blocker", "counter2")
    near, far = kb.world.pose("counter"), kb.world.pose("counter2")
    assert near.p == pytest.approx((4.5, 0.0, 0.0)) and far.p == pytest.approx((-4.5, 0.0, 0.0))
    assert kb.world.base_pose().p == pytest.approx((2.5, 0.0, 0.0))  # the layout's robot start, not pc:basePose
    at = {n: (near.inv() * kb.world.pose(n)).p for n in ("wide_plate", "target", "blocker")}
    assert at["target"][:2] == pytest.approx((0.0, 0.3)) and at["blocker"][:2] == pytest.approx((-0.15, 0.3))
    assert kb.world.holds("on", "blocker", "counter") and not any(o.startswith("s") for o in sc.objects)


def test_the_spare_targets_are_drawn_on_the_far_table_from_the_seed() -> None:
    kb, sc = _load("blocked_mobile_spare", "pr2_mobile")
    assert sc.objects[-1] == "s1" and kb.world.holds("on", "s1", "counter2")
    assert kb.world.class_of("s1") == kb.world.class_of("target") == "tall_block"
    local = kb.world.pose("counter2").inv() * kb.world.pose("s1")
    assert abs(local.p[0]) <= 0.3 and abs(local.p[1]) <= 0.6 and local.p[2] == pytest.approx(0.73)
    again = _load("blocked_mobile_spare", "pr2_mobile")[0].world.pose("s1").p
    other = _load("blocked_mobile_spare", "pr2_mobile", seed=1)[0].world.pose("s1").p
    assert again == pytest.approx(kb.world.pose("s1").p) and other != pytest.approx(again)
    # many spares keep the peer's least distance, and too many for the table are refused after a count of draws
    drawn = peer_blocked_apart(np.random.default_rng(0), Pose((4.5, 0.0, 0.0)), spares=12)
    spares = [(d.pose.p[0], d.pose.p[1], math.radians(d.pose.rpy_deg()[2]), 0.035, 0.035)
              for d in drawn if d.name.startswith("s")]
    assert len(spares) == 12 and all(rect_distance(a, b) >= SPARE_DISTANCE - 1e-9
                                     for i, a in enumerate(spares) for b in spares[i + 1:])
    with pytest.raises(LayoutError) as e:
        peer_blocked_apart(np.random.default_rng(0), Pose((4.5, 0.0, 0.0)), spares=60)  # 51 fit at seed 0
    assert e.value.kind == "no_layout" and e.value.obj.startswith("s")


def test_packed_for_a_mobile_robot_starts_it_one_metre_before_the_table() -> None:
    kb, sc = _load("packed_mobile", "justin_mobile")
    assert len(sc.objects) == 7 and kb.world.pose("counter").p == pytest.approx((0.0, 0.0, 0.0))
    assert kb.world.base_pose().p == pytest.approx((-1.0, 0.0, 0.0))


def test_a_bad_robot_start_is_refused_at_its_line(tmp_path: Path) -> None:
    scene = tmp_path / "bad_start.yaml"
    scene.write_text("robot: pr2_mobile\ngoal: (on target wide_plate)\nlayout:\n  draw: peer_blocked_apart\n"
                     '  table: {pr2_mobile: {x: 4.5, y: 0, z: 0}}\n  robot: {pr2_mobile: {x: 2.5, y: zero}}\n')
    kb = load_kb(use_env=False)
    with pytest.raises(SceneError, match=r"bad_start\.yaml:6: layout: robot for pr2_mobile"):
        load_scene(kb, scene)
    assert not kb.world.instances() and kb.world.robot_base() is None
