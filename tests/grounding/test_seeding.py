"""Seeding per alternative (``seeding: per_alternative``): the draws of one alternative come from the run seed
and its identity, so adding or reordering another alternative does not move its geometry."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from grounding.bodies.manipulation import place
from grounding.bodies.registry import BodyContext
from grounding.seeding import derive, key_words
from kb import ExperienceRecord, GroundingError, KnowledgeBase, load_kb, load_scene
from reasoner.run import RunResult, run_task

SCENE = Path(__file__).resolve().parents[2] / "scenes" / "pick_and_place.yaml"
PLACE = ("body", "_object.place small_bottle tray right_arm", 0, ("grasp ring_180",))


def test_a_key_is_hashed_the_same_in_every_process_and_names_its_stream() -> None:
    # SHA-256 of the key's JSON, not Python's hash() (salted per process): a fixed value
    assert key_words("robot") == (3447916051, 816442080, 2443448281, 1715290960, 3611453939, 718932532,
                                  4221087087, 1106018009)
    a, b = derive(0, "robot", "grasp ring_180").random(4), derive(0, "robot", "grasp ring_180").random(4)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, derive(1, "robot", "grasp ring_180").random(4))  # the run seed counts
    assert not np.array_equal(a, derive(0, "robot", "grasp ring_225").random(4))  # and the alternative
    assert not np.array_equal(derive(0, "ab", "c").random(4), derive(0, "a", "bc").random(4))  # parts stay apart
    with pytest.raises(ValueError, match="from 0, got -1"):
        derive(-1, "x")


def test_the_setting_takes_only_its_two_values() -> None:
    from grounding.simstate import Settings

    assert Settings.from_dict({"seeding": "per_alternative"}).seeding == "per_alternative"
    with pytest.raises(GroundingError, match="seeding is one of per_call, per_alternative"):
        Settings.from_dict({"seeding": "per_run"})


def _context(kb: KnowledgeBase, history: list[str]) -> BodyContext:
    w = kb.world
    return BodyContext(kb, "_object.place", "_object.place", history, np.random.default_rng(0), w.pose,
                       lambda o: {}, lambda m: ("small_bottle", "ring_180"), {}, seed=0, key=PLACE)


def test_a_learned_spot_tried_first_moves_no_placement_sample() -> None:
    kb = load_kb(use_env=False)
    load_scene(kb, SCENE)
    ctx = _context(kb, [])
    alone = [place(ctx, "small_bottle", "tray", "right_arm") for _ in range(2)]
    assert ctx.history == ["sample 1", "sample 2"] and all(a is not None for a in alone)
    spot = (-0.079, 0.002)  # a free spot of the tray that worked before: one alternative more, tried first
    kb.world.record_experience([ExperienceRecord("_object.place", "small_bottle", "sample 1",
                                                 json.dumps({"offset": spot}), ("small_bottle", "tray", "right_arm"),
                                                 0)])
    ctx = _context(kb, [])
    learned, *drawn = [place(ctx, "small_bottle", "tray", "right_arm") for _ in range(3)]
    assert ctx.history == ["learned -0.079 0.002", "sample 2", "sample 3"]
    assert learned is not None and learned.params["offset"] == spot and learned.identity == "spot -0.0790 0.0020"
    # the samples after it are the same spots as without it (the same draws), and the same alternatives
    assert [a.params["offset"] for a in drawn if a] == [a.params["offset"] for a in alone if a]
    assert [a.identity for a in drawn if a] == [a.identity for a in alone if a]
    # another path before the step (another grasp chosen) draws other samples
    other = BodyContext(kb, "_object.place", "_object.place", ["learned -0.079 0.002"], np.random.default_rng(0),
                        kb.world.pose, lambda o: {}, lambda m: ("small_bottle", "ring_270"), {"use_experience": False},
                        seed=0, key=(*PLACE[:3], ("grasp ring_270",)))
    moved = place(other, "small_bottle", "tray", "right_arm")
    assert moved is not None and moved.params["offset"] != alone[0].params["offset"]


@pytest.fixture(scope="module")
def reordered() -> tuple[RunResult, RunResult]:
    """Pick and place grounded per alternative, then again with experience saying the first grasp failed
    (it is tried last: the other grasps move up one place)."""
    settings = {"execute": False, "seeding": "per_alternative", "motion_budget": 2000}  # a grasp without a path
    # costs the budget: a small one keeps the test cheap (both runs have the same)
    kb = load_kb(use_env=False)
    load_scene(kb, SCENE)
    first = run_task(kb, "(on small_bottle tray)", seed=0, settings={**settings, "use_experience": False})
    again = load_kb(use_env=False)
    load_scene(again, SCENE)
    again.world.record_experience([ExperienceRecord("_object.pick", "small_bottle", "grasp ring_180",
                                                    json.dumps({"grasp": "ring_180"}),
                                                    ("small_bottle", "right_arm", "table"), 0, outcome="failed",
                                                    op="plan_to")])
    return first, run_task(again, "(on small_bottle tray)", seed=0, settings=settings)


def test_reordering_one_grasp_moves_no_other_alternatives_geometry(reordered: tuple[RunResult, RunResult]) -> None:
    first, second = reordered
    assert first.success and second.success
    picks = [a.alternative for a in first.trace.attempts if a.template == "_object.pick"]
    assert picks[0] == "grasp ring_180" and len(picks) > 1
    assert [a.alternative for a in second.trace.attempts if a.template == "_object.pick"][0] != "grasp ring_180"

    def tree(res: RunResult) -> dict[str, list[tuple[str, str, str]]]:
        """Per grasp, its outcome and reason, and the placements under it with theirs."""
        out: dict[str, list[tuple[str, str, str]]] = {}
        by_id = {a.id: a for a in res.trace.attempts}
        for a in res.trace.attempts:
            grasp = a.alternative if a.template == "_object.pick" else by_id[str(a.parent)].alternative
            out.setdefault(grasp, []).append((a.alternative, a.outcome, a.reason))
        return out

    before, after = tree(first), tree(second)
    shared = [g for g in after if g in before and g != "grasp ring_180"]
    assert shared
    for g in shared:  # every grasp both runs tried went the same way, with the same placements under it
        assert after[g] == before[g], g
