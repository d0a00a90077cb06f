"""Shared fixtures: the packaged knowledge base (session-scoped, read-only) and fresh ones to change."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import pytest

from kb import KnowledgeBase, load_kb, load_scene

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
