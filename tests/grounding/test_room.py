"""A uniform placement that would leave no room for what the plan puts on the surface later is drawn again
(grounding/bodies/room.py and the place body), and only then: PDDLStream's ``packed`` with the paper scenes'
uniform sampler (justin seed 6 used up its budget with the last block finding no free spot)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from grounding.bodies.manipulation import place
from grounding.bodies.registry import BodyContext, LaterStep
from grounding.bodies.room import Coming, Extent, leaves_room
from kb import KnowledgeBase, Pose, load_kb, load_scene
from reasoner.run import run_task

SCENE = Path(__file__).resolve().parent.parent.parent / "scenes" / "packed.yaml"
#: PDDLStream's block on its plate: a 0.07 m square whose centre may go 0.10 m from the plate's, 1 cm apart
BLOCK = Coming("b", ("rect", 0.0, 0.0, 0.035, 0.035), 0.10, 0.10, True, 0.01)


def block(x: float, y: float) -> tuple[Extent, bool]:
    return ("rect", x, y, 0.035, 0.035), True


def test_room_is_found_around_a_block_and_missed_where_two_blocks_crowd_the_plate() -> None:
    # one block in the middle leaves the four corners; four more with any of them (the plate holds nine)
    assert leaves_room([block(0.0, 0.0)], [BLOCK] * 4)
    assert leaves_room([block(0.03, 0.03)], [BLOCK] * 4)
    # justin seed 6 before the change: b1 and b2 drawn here leave room for two blocks more, not three
    crowd = [block(0.056, -0.046), block(-0.057, 0.029)]
    assert leaves_room(crowd, [BLOCK] * 2)
    assert not leaves_room(crowd, [BLOCK] * 3)
    # the gap counts: without it three more fit beside the same two
    assert leaves_room(crowd, [Coming("b", BLOCK.extent, 0.10, 0.10, True, 0.0)] * 3)
    assert leaves_room(crowd, [])


def _plate(kb: KnowledgeBase, at: dict[str, tuple[float, float]]) -> None:
    top = kb.world.pose("plate") * kb.get_prop("plate", "supportArea").offset
    for o, (x, y) in at.items():
        kb.world.set_pose(o, top * Pose((x, y, 0.002), kb.world.pose(o).q))


def _spot(kb: KnowledgeBase, later: tuple[LaterStep, ...], **settings: object) -> dict:
    ctx = BodyContext(kb, "_object.place", "_object.place", [], np.random.default_rng(0), kb.world.pose,
                      lambda o: {}, lambda m: ("b2", "box_top_0a"), dict(settings), seed=6,
                      key=("body", "_object.place b2 plate right_arm", 0, ("grasp box_top_0a",)), later=later)
    alt = place(ctx, "b2", "plate", "right_arm")
    assert alt is not None
    return alt.params


def test_a_placement_is_drawn_again_only_when_it_leaves_no_room_for_later_blocks() -> None:
    kb = load_kb(use_env=False)
    load_scene(kb, SCENE, robot="justin")
    _plate(kb, {"b1": (0.056, -0.046)})
    rest = tuple(LaterStep("_object.place", (b, "plate", "left_arm")) for b in ("b3", "b4", "b5"))
    alone = _spot(kb, ())
    assert "ordered_by" not in alone
    # nothing more for the plate (the paper scenes' plans: one object per surface), or only for another
    # surface: the same draw
    assert _spot(kb, (LaterStep("_object.place", ("b3", "counter", "left_arm")),)) == alone
    # this draw leaves no room for the three blocks still to come: drawn again, to one that does
    assert not leaves_room([block(0.056, -0.046), block(*alone["offset"])], [BLOCK] * 3)
    ahead = _spot(kb, rest)
    assert ahead["offset"] != alone["offset"] and "no room left for b3, b4, b5" in ahead["ordered_by"]
    assert leaves_room([block(0.056, -0.046), block(*ahead["offset"])], [BLOCK] * 3)
    # the packing lattice keeps its own order
    assert _spot(kb, rest, placement="packing") == _spot(kb, (), placement="packing")


def test_packed_uniform_justin_seed_6_is_grounded_without_backtracking() -> None:
    # the seed that used up its budget of 60 attempts: the last block found no free spot on the plate
    kb = load_kb(use_env=False)
    sc = load_scene(kb, SCENE, robot="justin")
    assert sc.goal
    result = run_task(kb, sc.goal, robot="justin", seed=6, scene="packed", settings={"execute": False})
    assert result.success, result.message
    plan = result.trace.plans[-1]
    assert plan.backtracks == 0 and len(result.trace.plans) == 1
    assert any("no room left" in str(a.params.get("ordered_by", "")) for a in plan.attempts)
    assert all(kb.world.holds("on", b, "plate") for b in ("b1", "b2", "b3", "b4", "b5"))


def test_the_overlap_rule_separates_rectangles_circles_and_a_circle_at_a_corner() -> None:
    # one rule for the place body's single draws and the room search's grid: answers worked out by hand
    from grounding.bodies.room import apart

    box: Extent = ("rect", 0.0, 0.0, 0.05, 0.05)        # me: half sides 5 cm
    other_box: Extent = ("rect", 0.0, 0.0, 0.05, 0.05)  # at the origin
    can: Extent = ("circle", 0.0, 0.0, 0.04, 0.04)      # me: radius 4 cm
    other_can: Extent = ("circle", 0.0, 0.0, 0.04, 0.04)
    xs, ys = np.array([0.099, 0.101, 0.07, 0.07]), np.array([0.0, 0.0, 0.07, 0.0])
    assert list(apart(xs, ys, box, other_box)) == [False, True, False, False]
    assert list(apart(xs, ys, can, other_can)) == [True, True, True, False]  # 9.9 cm, 10.1 cm, hypot(7, 7) = 9.9 cm apart: >= 8 cm
    # a can of 4 cm by a box's corner (5, 5): its centre at (0.07, 0.07) is hypot(0.02, 0.02) = 2.8 cm away
    assert list(apart(xs, ys, can, other_box)) == [True, True, False, False]
    assert list(apart(np.array([0.08]), np.array([0.08]), can, other_box)) == [True]  # 4.2 cm from the corner


def test_the_room_kept_for_later_blocks_has_room_for_the_pr2s_fingers() -> None:
    # the PR2 at seed 19: b1, b2, b3 drawn here left room for b4 and b5 with 1 cm between footprints, and
    # every sample of b5 then had the open fingers hit b1 or b2; with the lattice's 3 cm there is none
    from grounding.bodies.manipulation import PACKING_GAP, _coming

    crowd = [block(0.086, -0.003), block(-0.023, 0.076), block(-0.066, -0.062)]
    assert leaves_room(crowd, [BLOCK] * 2)
    assert not leaves_room(crowd, [Coming("b", BLOCK.extent, 0.10, 0.10, True, PACKING_GAP)] * 2)
    kb = load_kb(use_env=False)
    load_scene(kb, SCENE, robot="pr2")
    ctx = BodyContext(kb, "_object.place", "_object.place", [], np.random.default_rng(0), kb.world.pose,
                      lambda o: {}, lambda m: None, {}, later=(LaterStep("_object.place", ("b5", "plate", "l_arm")),))
    top = kb.world.pose("plate") * kb.get_prop("plate", "supportArea").offset
    (b5,) = _coming(ctx, "b4", "plate", top, [])
    assert b5.name == "b5" and b5.gap == PACKING_GAP and (b5.free_x, b5.free_y) == pytest.approx((0.10, 0.10))
