"""Shared setup of the CLI tests: no ontology folders leak in from the environment."""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True)
def _no_env_ontology(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("PRAGMATA_ONTOLOGY_PATH", raising=False)
