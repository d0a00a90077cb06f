"""Fixtures of the kb tests: no ontology folders from the environment, a kb with the gadgets folder."""

from __future__ import annotations

import pytest
from kbcases import KB_FIX

from kb import KnowledgeBase, load_kb


@pytest.fixture(autouse=True)
def _no_env_ontology(monkeypatch: pytest.MonkeyPatch) -> None:
    """Tests choose their ontology folders explicitly."""
    monkeypatch.delenv("PRAGMATA_ONTOLOGY_PATH", raising=False)


@pytest.fixture(scope="session")
def gadgets_kb() -> KnowledgeBase:
    """Packaged ontology + the gadgets folder (an inheritance test hierarchy). Read-only."""
    return load_kb([KB_FIX / "ontology" / "gadgets"], use_env=False)
