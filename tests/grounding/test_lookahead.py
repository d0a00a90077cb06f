"""The look-ahead before an alternative's motions (grounding/lookahead.py): the same attempts, fewer motion plans.

The paper's pick-and-place scene at seed 0, grounded without execution with the look-ahead and without it:
its first grasp of the small bottle passes its goals, and all three placements on the tray then fail at
their goals on the big bottle. With the look-ahead, that grasp's approach (an RRT-Connect query) is not
planned; its second grasp's descent collides with the tray (a straight line, which the look-ahead plans:
the attempt fails as it did). Every attempt, its outcome and its reason are the same either way.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from kb import load_kb, load_scene
from reasoner.run import RunResult, run_task

SCENES = Path(__file__).resolve().parents[2] / "scenes"


def ground(look_ahead: bool) -> RunResult:
    kb = load_kb(use_env=False)
    sc = load_scene(kb, SCENES / "pick_and_place.yaml")
    return run_task(kb, sc.goal or "", seed=0, scene=sc.name, settings={"execute": False, "look_ahead": look_ahead})


def attempts(res: RunResult) -> list[tuple[Any, ...]]:
    """Every attempt of the run: id, alternative, outcome, reason and parameters (the look-ahead's own aside)."""
    return [(a.id, a.alternative, a.outcome, a.why, {k: v for k, v in a.params.items() if k != "motion"})
            for p in res.trace.plans for a in p.attempts]


@pytest.fixture(scope="module")
def both() -> tuple[RunResult, RunResult]:
    return ground(True), ground(False)


def test_a_pick_whose_placements_all_fail_is_not_planned_and_no_attempt_changes(
        both: tuple[RunResult, RunResult]) -> None:
    on, off = both
    assert on.success and off.success
    assert attempts(on) == attempts(off)
    unplanned = [a.id for p in on.trace.plans for a in p.attempts if a.params.get("motion") == "not planned"]
    assert unplanned == ["pick_1"]
    assert not any("motion" in a.params for p in off.trace.plans for a in p.attempts)
    # the second grasp failed on its descent's post-check in both: the look-ahead planned that line
    second = next(a for p in on.trace.plans for a in p.attempts if a.id == "pick_2")
    assert not second.ok and second.why is not None and second.why.at == "path"
    # fewer RRT-Connect checks: the first grasp's approach was not planned
    assert on.trace.counts["motion_checks"] < off.trace.counts["motion_checks"]
    assert [str(s) for s in on.steps] == [str(s) for s in off.steps]


def test_the_setting_is_checked() -> None:
    from grounding.bodies.registry import check_settings
    from kb.errors import GroundingError

    check_settings({"look_ahead": False})
    with pytest.raises(GroundingError, match="look_ahead must be true or false"):
        check_settings({"look_ahead": "sometimes"})
