"""Shared fixtures: the packaged knowledge base (session-scoped, read-only), scene worlds shared by a module's
tests that only read them, fresh ones to change, and the session's executed pick-and-place run."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import pytest

from kb import KnowledgeBase, Scene, load_kb, load_scene
from paper_runs import Run, run_scene

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = ROOT / "tests" / "fixtures"
SCENES = ROOT / "scenes"


@pytest.fixture(scope="session")
def kb() -> KnowledgeBase:
    """The packaged ontology without a world. Read-only: tests that change it use ``fresh_kb``."""
    return load_kb(use_env=False)


@pytest.fixture
def fresh_kb() -> Callable[..., KnowledgeBase]:
    """A factory of new knowledge bases: ``fresh_kb(scene="pick_and_place", extra=[folder])``."""

    def make(scene: str | Path | None = None, extra: list[str | Path] | None = None) -> KnowledgeBase:
        k = load_kb(extra or [], use_env=False)
        if scene is not None:
            path = Path(scene)
            load_scene(k, path if path.suffix else SCENES / f"{scene}.yaml")
        return k

    return make


@pytest.fixture(scope="module")
def shared_world() -> Callable[..., tuple[KnowledgeBase, Scene]]:
    """``shared_world(path, robot=None, ontology=())``: the scene's world and its :class:`Scene`, loaded once per
    module and (scene, robot, extra ontology folders), for tests that only read it (build tasks, plan, query).

    A test that changes its world (a fact, a failure, a run) uses ``fresh_kb`` instead.
    """
    cache: dict[tuple[Path, str | None, tuple[Path, ...]], tuple[KnowledgeBase, Scene]] = {}

    def get(scene: Path, *, robot: str | None = None,
            ontology: tuple[Path, ...] = ()) -> tuple[KnowledgeBase, Scene]:
        key = (Path(scene), robot, tuple(ontology))
        if key not in cache:
            k = load_kb(list(ontology), use_env=False)
            cache[key] = (k, load_scene(k, key[0], robot=robot))
        return cache[key]

    return get


@pytest.fixture(scope="session")
def pick_and_place_run() -> Run:
    """The pick-and-place scene's goal run once per session (seed 0, grounded and executed in SAPIEN, joints
    recorded): the tests of the paper's experiments and of the run loop read it. Read-only."""
    return run_scene("pick_and_place")
