"""The non-monotonic problem's failure causes, each at the seed that showed it (ground only, no physics)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from grounding.bodies.manipulation import pick, place
from grounding.bodies.registry import BodyContext, LaterStep
from grounding.bodies.room import hand_room
from grounding.session import Grounding
from grounding.simstate import SimState
from kb import KnowledgeBase, Pose, load_kb, load_scene

SCENE = Path(__file__).resolve().parent.parent.parent / "scenes" / "nonmonotonic.yaml"


def _on_plate(kb: KnowledgeBase, state: SimState, **where: tuple[float, float]) -> SimState:
    """``state`` with each named object standing on the plate at the given world (x, y)."""
    top = kb.world.pose("plate") * kb.get_prop("plate", "supportArea").offset
    poses = dict(state.poses)
    for obj, (x, y) in where.items():
        poses[obj] = Pose((x, y, top.p[2] + 0.002), state.pose(obj).q)
    return state.replace(poses=poses)


def _free_grasp(kb: KnowledgeBase, g: Grounding, state: SimState, obj: str, arm: str) -> str:
    """The first grasp of ``obj`` on the plate whose goal configurations ``arm`` reaches free of collisions
    (IK and collision checks only), ``""`` if none."""
    history: list[str] = []
    while True:
        ctx = BodyContext(kb, "_object.pick", "_object.pick", history, np.random.default_rng(0), state.pose,
                          lambda o: {}, lambda m: None)
        alt = pick(ctx, obj, arm, "plate")
        if alt is None:
            return ""
        if g.robot.check_goals(state, alt.ops, rng=np.random.default_rng(1)).ok:
            return str(alt.params["grasp"])


def _place_ctx(kb: KnowledgeBase, state: SimState, *, later: tuple[LaterStep, ...] = ()) -> BodyContext:
    """The place body's context of the target's third sample in the Panda's seed-3 run (attempt place_4: plan 1,
    step 4, the step's third call; ``seeding: per_call``), at ``state``."""
    return BodyContext(kb, "_object.place", "_object.place", ["sample 1", "sample 2"],
                       np.random.default_rng([3, 1, 3, 2, 0]), state.pose, lambda o: {}, lambda m: None, later=later)


@pytest.fixture(scope="module")
def panda_nonmonotonic() -> tuple[KnowledgeBase, Grounding]:
    kb = load_kb(use_env=False)
    load_scene(kb, SCENE, robot="panda")
    return kb, Grounding(kb, "panda", settings={"execute": False})


def test_panda_puts_the_target_on_the_plate_where_the_blocker_keeps_a_grasp(panda_nonmonotonic) -> None:
    # the Panda, seed 3, used up its 60 alternatives: with the blocker on the plate where that run put it, next
    # to the walls, the target went down in front of it (its robot side), where the walls and the Panda's reach
    # leave the blocker its only grasps, and no grasp of the blocker was left to take it back to its spot. The
    # blocker is taken again later in the plan, so the target now keeps the hand's room (the grasps' approach
    # distance) to it: the same draws then put the target where the blocker keeps a grasp.
    kb, g = panda_nonmonotonic
    state = _on_plate(kb, g.start, blocker=(0.693, -0.325))
    assert hand_room(kb, "blocker", "arm") == pytest.approx(0.10)
    # the plan's later steps: what each moves is read from its action's effects, not from its arguments
    back = (LaterStep("_object.pick", ("blocker", "arm", "plate"), frozenset({"blocker"})),
            LaterStep("_object.place", ("blocker", "spot", "arm"), frozenset({"blocker"})))
    spots = []
    for later in ((), back):
        alt = place(_place_ctx(kb, state, later=later), "target", "plate", "arm")
        assert alt is not None
        x, y = alt.params["placement"]
        gap = float(np.hypot(x - 0.693, y + 0.325)) - 2 * 0.035  # between the two cans' footprints
        spots.append(((x, y), gap, _free_grasp(kb, g, _on_plate(kb, state, target=(x, y)), "blocker", "arm")))
    (before, gap_before, free_before), (after, gap_after, free_after) = spots
    assert before == pytest.approx((0.613, -0.324), abs=1e-3)  # where that run put it
    assert gap_before < 0.10 and free_before == ""
    assert gap_after >= 0.10 and free_after, (after, free_after)
