"""``pragmata serve`` and ``pragmata --kb URL <command>`` (also ``PRAGMATA_KB``) against a real server."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from kb.remote import SparqlClient
from kb.server import free_port
from reasoner.cli import app
from server_cases import stop

ROOT = Path(__file__).resolve().parents[2]
SCENE = str(ROOT / "scenes" / "pick_and_place.yaml")


@pytest.fixture(autouse=True)
def _no_env(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("PRAGMATA_ONTOLOGY_PATH", raising=False)
    monkeypatch.delenv("PRAGMATA_KB", raising=False)


def cli(*args: str, code: int = 0, env: dict[str, str] | None = None) -> tuple[str, str]:
    res = CliRunner().invoke(app, list(args), env=env)
    assert res.exception is None or isinstance(res.exception, SystemExit), res.exception
    assert res.exit_code == code, (res.stdout, res.stderr)
    assert "Traceback" not in res.stdout + res.stderr
    return res.stdout, res.stderr


def test_serve_attaches_to_a_running_server_and_loads_the_scene(server) -> None:  # noqa: ANN001
    bind = server.url.removeprefix("http://")
    out, err = cli("serve", "--bind", bind, "--scene", SCENE)
    assert out.strip() == server.url and "attached" in err and "world version 1" in err
    _, err = cli("serve", "--bind", bind, "--scene", SCENE, code=1)
    assert "is not empty (6 instances, version 1)" in err


def test_every_command_works_on_the_shared_world(served) -> None:  # noqa: ANN001
    url = served("pick_and_place").url
    out, _ = cli("--kb", url, "query", "SELECT ?o WHERE { ?o p:on w:tray }")
    assert "w:big_bottle" in out and "(1 row)" in out
    out, _ = cli("query", "ASK { w:big_bottle p:on w:tray }", env={"PRAGMATA_KB": url})
    assert out.strip() == "true"
    out, _ = cli("--kb", url, "plan", SCENE)
    assert "_object.pick small_bottle" in out
    out, _ = cli("--kb", url, "query", "DELETE DATA { w:left_arm p:free true }")
    assert "update committed" in out and "version 2, +0 -1" in out
    out, _ = cli("--kb", url, "query", "ASK { w:left_arm p:free true }")
    assert out.strip() == "false"
    out, err = cli("--kb", url, "run", SCENE, "--no-execute")
    assert "success" in out and "committed to" in err and "version 3" in err
    out, _ = cli("--kb", url, "query", "ASK { w:small_bottle p:on w:tray }")
    assert out.strip() == "true"


def test_shared_world_errors_are_clear(served, tmp_path: Path) -> None:  # noqa: ANN001
    url = served("pick_and_place").url
    _, err = cli("--kb", url, "query", "--scene", SCENE, "ASK {}", code=1)
    assert "with --kb the world is the server's" in err
    other = tmp_path / "other.yaml"
    other.write_text("robot: justin\ngoal: (on cup tray)\nobjects:\n  table: {class: table, pose: '0.8 0 0'}\n"
                     "  cup: {class: small_bottle, on: table, at: '0.6 0'}\n")
    _, err = cli("--kb", url, "plan", str(other), code=1)
    assert "has no cup" in err
    _, err = cli("--kb", f"http://127.0.0.1:{free_port()}", "show", "bowl", code=1)
    assert "error: cannot reach the SPARQL server" in err
    _, err = cli("--kb", "localhost:7878", "show", "bowl", code=1)
    assert "must look like http://HOST:PORT" in err
    _, err = cli("serve", "--bind", "0.0.0.0:7878", code=1)
    assert "only loopback addresses" in err


def test_serve_runs_the_server_until_it_is_stopped(tmp_path: Path) -> None:
    port = free_port()
    url = f"http://127.0.0.1:{port}"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("PRAGMATA_ONTOLOGY_PATH", None)
    proc = subprocess.Popen([sys.executable, "-m", "reasoner.cli", "serve", "--bind", f"127.0.0.1:{port}",
                             "--location", str(tmp_path / "db"), "--scene", SCENE], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    client = SparqlClient(url, timeout=30.0)
    try:
        for _ in range(600):  # polls for the server to answer with the scene's world
            if client.ping() and client.query("ASK { w:small_bottle a p:small_bottle }").boolean:
                break
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.05)
        else:
            raise AssertionError("pragmata serve did not come up")
        assert proc.stdout is not None
        printed = proc.stdout.readline()  # the URL, printed once the world is loaded (EOF if serve ended)
    finally:
        out, err = stop(proc)
    assert proc.returncode == 0, err
    assert printed.strip() == url and out.strip() == "" and "stopping the server" in err
    assert not client.ping()  # the Oxigraph child stopped with it


def test_an_update_of_the_ontology_is_refused_on_a_shared_world(served) -> None:  # noqa: ANN001
    url = served("pick_and_place").url
    before = SparqlClient(url).dataset()
    _, err = cli("--kb", url, "query", "DELETE { GRAPH ?g { p:bowl pc:mass ?m } } INSERT { GRAPH ?g { p:bowl pc:mass 9.0 } } "
                 "WHERE { GRAPH ?g { p:bowl pc:mass ?m } }", code=1)  # a valid edit of a class: still refused
    assert "changed the ontology" in err and "nothing was written" in err
    assert SparqlClient(url).dataset() == before
