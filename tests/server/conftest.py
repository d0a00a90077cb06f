"""A real Oxigraph server on 127.0.0.1 (a free port, a database folder of the test's own) per test."""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Iterator

import pytest

from kb import KnowledgeBase, load_kb
from kb.remote import SharedWorld, SparqlClient
from kb.server import OxigraphServer, free_port, serve_kb

ROOT = Path(__file__).resolve().parents[2]
SCENES = ROOT / "scenes"


@pytest.fixture
def server(tmp_path: Path) -> Iterator[OxigraphServer]:
    """A running ``oxigraph serve`` with an empty database (stopped at the end of the test)."""
    srv = OxigraphServer(tmp_path / "db", f"127.0.0.1:{free_port()}").start()
    try:
        yield srv
    finally:
        srv.stop()


@pytest.fixture
def served(server: OxigraphServer) -> Callable[..., OxigraphServer]:
    """``served("pick_and_place")``: the server with the packaged ontology and that scene's world on it."""

    def make(scene: str | None = "pick_and_place") -> OxigraphServer:
        serve_kb(load_kb(use_env=False), SparqlClient(server.url), SCENES / f"{scene}.yaml" if scene else None)
        return server

    return make


@pytest.fixture
def robot() -> Callable[..., tuple[KnowledgeBase, SharedWorld]]:
    """``robot(url, "A")``: a knowledge base with the packaged ontology attached to the shared world (pulled)."""

    def make(url: str, name: str = "robot", *, timeout: float = 30.0) -> tuple[KnowledgeBase, SharedWorld]:
        kb = load_kb(use_env=False)
        shared = SharedWorld(kb, SparqlClient(url, timeout=timeout), name=name)
        shared.pull()
        return kb, shared

    return make
