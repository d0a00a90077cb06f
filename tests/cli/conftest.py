"""Shared setup of the CLI tests: no ontology folders leak in from the environment; one grounded run of the
pick-and-place scene whose output, trace and saved world several test files read."""

from __future__ import annotations

from pathlib import Path

import pytest
from cli_run import run

ROOT = Path(__file__).resolve().parent.parent.parent
PNP = str(ROOT / "scenes" / "pick_and_place.yaml")


@pytest.fixture(autouse=True)
def _no_env_ontology(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("PRAGMATA_ONTOLOGY_PATH", raising=False)


@pytest.fixture(scope="session")
def pnp_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[str, str, Path, Path]:
    """``(stdout, stderr, trace, saved world)`` of ``pragmata run`` on pick-and-place, seed 0, not executed,
    with ``--trace`` and ``--save-world``. Read-only: a test that changes a file works on its own copy."""
    folder = tmp_path_factory.mktemp("pnp_run")
    trace, saved = folder / "trace.json", folder / "world.trig"
    with pytest.MonkeyPatch.context() as mp:
        mp.delenv("PRAGMATA_ONTOLOGY_PATH", raising=False)
        out, err = run("run", PNP, "--seed", "0", "--no-execute", "--trace", str(trace), "--save-world", str(saved))
    return out, err, trace, saved
