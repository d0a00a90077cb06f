"""A real ``pragmata serve`` on 127.0.0.1 (a free port, a database folder of the test's own) per test, and one
per module for the tests that leave its world as it was (``pristine``)."""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Iterator

import pytest

from kb import KnowledgeBase, load_kb
from kb.remote import SharedWorld
from reasoner.cli.serve_process import ServeProcess
from server_cases import TOKENS, client

ROOT = Path(__file__).resolve().parents[2]
SCENES = ROOT / "scenes"

@pytest.fixture
def serve(tmp_path: Path) -> Iterator[Callable[..., ServeProcess]]:
    """``serve("pick_and_place", "--private", env=...)``: a running server with that scene's world (``None``:
    an empty world), its database on disk; stopped at the end of the test."""
    started: list[ServeProcess] = []

    def make(scene: str | None = "pick_and_place", *args: str, env: dict[str, str] | None = None,
             location: Path | None = None) -> ServeProcess:
        extra = [*(["--scene", str(SCENES / f"{scene}.yaml")] if scene else []), *args]
        srv = ServeProcess(location or tmp_path / f"db{len(started)}", args=extra, env={
            "PRAGMATA_QUIET": "1", **(env or {})})
        started.append(srv)
        srv.start()
        assert srv.token is not None
        TOKENS[srv.url] = srv.token
        return srv

    try:
        yield make
    finally:
        for srv in started:
            srv.stop()


@pytest.fixture(scope="module")
def pristine(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ServeProcess]:
    """A running server with the pick-and-place world, shared by the tests of one module that leave that world as
    it was: they read it, or send writes it must refuse (and check that it did; a write let through fails that
    test, and the tests after it that read). Its database is on disk, in a folder of the module's own."""
    srv = ServeProcess(tmp_path_factory.mktemp("pristine") / "db", args=["--scene", str(SCENES / "pick_and_place.yaml")],
                       env={"PRAGMATA_QUIET": "1"})
    srv.start()
    try:
        assert srv.token is not None
        TOKENS[srv.url] = srv.token
        yield srv
    finally:
        srv.stop()


@pytest.fixture
def served(serve: Callable[..., ServeProcess]) -> Callable[..., ServeProcess]:
    """``served("pick_and_place")``: a server with the packaged ontology and that scene's world on it."""
    return serve


@pytest.fixture
def server(serve: Callable[..., ServeProcess]) -> ServeProcess:
    """A running server whose world is empty (the ontology only)."""
    return serve(None)


@pytest.fixture
def robot() -> Callable[..., tuple[KnowledgeBase, SharedWorld]]:
    """``robot(url, "A")``: a knowledge base with the packaged ontology attached to the shared world (pulled)."""

    def make(url: str, name: str = "robot", *, timeout: float = 30.0) -> tuple[KnowledgeBase, SharedWorld]:
        kb = load_kb(use_env=False)
        shared = SharedWorld(kb, client(url, timeout=timeout), name=name)
        shared.pull()
        return kb, shared

    return make
