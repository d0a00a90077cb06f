"""Runs several test modules of the reasoner read: each is run once per session (real SAPIEN, seed 0)."""

from __future__ import annotations

from pathlib import Path

import pytest

from kb import KnowledgeBase, load_kb, load_scene
from reasoner.run import RunResult, run_task

SCENES = Path(__file__).resolve().parents[2] / "scenes"
CROWDED_GOAL = "(on small_bottle narrow_tray)"


@pytest.fixture(scope="session")
def crowded_run() -> tuple[KnowledgeBase, RunResult]:
    """The crowded tray, seed 0, executed in the physics: its kb (the world afterwards, with what the run
    learned: failure facts and experience) and its result. Read it; do not change it."""
    kb = load_kb(use_env=False)
    load_scene(kb, SCENES / "pick_and_place_crowded.yaml")
    return kb, run_task(kb, CROWDED_GOAL, seed=0, scene="pick_and_place_crowded")
