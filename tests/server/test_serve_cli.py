"""``pragmata serve`` and ``pragmata --kb URL <command>`` (also ``PRAGMATA_KB``) against a real server (the
module's ``pristine`` one where the world must stay as it was)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner
from server_cases import client, stop

from reasoner.cli import app
from reasoner.cli.serve_process import ServeProcess, free_port

ROOT = Path(__file__).resolve().parents[2]
SCENE = str(ROOT / "scenes" / "pick_and_place.yaml")


@pytest.fixture(autouse=True)
def _no_env(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in ("PRAGMATA_ONTOLOGY_PATH", "PRAGMATA_KB", "PRAGMATA_KB_TOKEN", "PRAGMATA_KB_TOKEN_FILE",
                 "PRAGMATA_KB_TIMEOUT"):
        monkeypatch.delenv(name, raising=False)


def cli(*args: str, code: int = 0, env: dict[str, str] | None = None) -> tuple[str, str]:
    res = CliRunner().invoke(app, list(args), env=env)
    assert res.exception is None or isinstance(res.exception, SystemExit), res.exception
    assert res.exit_code == code, (res.stdout, res.stderr)
    assert "Traceback" not in res.stdout + res.stderr
    return res.stdout, res.stderr


def test_every_command_works_on_the_shared_world(served) -> None:  # noqa: ANN001
    srv = served("pick_and_place")
    url, token = srv.url, {"PRAGMATA_KB_TOKEN": srv.token or ""}
    out, _ = cli("--kb", url, "query", "SELECT ?o WHERE { ?o p:on w:tray }")
    assert "w:big_bottle" in out and "(1 row)" in out
    out, _ = cli("query", "ASK { w:big_bottle p:on w:tray }", env={"PRAGMATA_KB": url})
    assert out.strip() == "true"
    out, _ = cli("--kb", url, "plan", SCENE)
    assert "_object.pick small_bottle" in out
    _, err = cli("--kb", url, "query", "DELETE DATA { w:left_arm p:free true }", code=1)
    assert "needs the server's token" in err  # no token: no write
    out, _ = cli("--kb", url, "query", "DELETE DATA { w:left_arm p:free true }", env=token)
    assert "update committed" in out and "version 2, +0 -1" in out
    out, _ = cli("--kb", url, "query", "ASK { w:left_arm p:free true }")
    assert out.strip() == "false"
    out, err = cli("--kb", url, "run", SCENE, "--no-execute", env=token)
    assert "success" in out and "committed to" in err and "version 3" in err
    out, _ = cli("--kb", url, "query", "ASK { w:small_bottle p:on w:tray }")
    assert out.strip() == "true"


def test_the_token_file_of_a_server_is_found_by_its_address(served, tmp_path: Path) -> None:  # noqa: ANN001
    srv = served("pick_and_place")
    assert srv.token_file is not None
    out, _ = cli("--kb", srv.url, "query", "DELETE DATA { w:left_arm p:free true }",
                 env={"PRAGMATA_KB_TOKEN_FILE": str(srv.token_file)})
    assert "update committed" in out


@pytest.mark.parametrize(("args", "env", "said"), [
    (("--kb", "localhost:7878", "show", "bowl"), {}, "must look like http://HOST:PORT"),
    (("--kb", "http://[::1", "show", "bowl"), {}, "'http://[::1' must look like http://HOST:PORT"),
    (("--kb", "http://127.0.0.1:99999", "show", "bowl"), {}, "must look like http://HOST:PORT"),
    (("--kb", "http://127.0.0.1:7878", "show", "bowl"), {"PRAGMATA_KB_TIMEOUT": "abc"},
     "PRAGMATA_KB_TIMEOUT='abc': give the seconds"),
    (("--kb", "http://127.0.0.1:7878", "show", "bowl"), {"PRAGMATA_KB_TIMEOUT": "-1"},
     "PRAGMATA_KB_TIMEOUT='-1'"),
    (("serve", "--bind", "127.0.0.1:99999"), {}, "--bind 127.0.0.1:99999: give HOST:PORT with a port from 1 to 65535"),
    (("serve", "--bind", "127.0.0.1"), {}, "give HOST:PORT"),
    (("serve", "--bind", "0.0.0.0:7878"), {}, "only loopback addresses"),
])
def test_bad_server_inputs_are_clear_errors(args: tuple[str, ...], env: dict[str, str], said: str) -> None:
    _, err = cli(*args, code=1, env=env)
    assert said in err and err.startswith("error: ")


def test_serve_refuses_a_location_that_is_a_file_a_busy_port_and_a_scene_on_a_full_world(
        served, tmp_path: Path) -> None:  # noqa: ANN001
    afile = tmp_path / "db.txt"
    afile.write_text("not a database")
    _, err = cli("serve", "--bind", f"127.0.0.1:{free_port()}", "--location", str(afile), code=1)
    assert f"--location {afile} is a file, not a folder" in err
    assert afile.read_text() == "not a database"
    srv = served("pick_and_place")
    _, err = cli("serve", "--bind", srv.bind, "--token-file", str(tmp_path / "t"), code=1)
    assert f"cannot serve at {srv.bind}" in err
    _, err = cli("serve", "--bind", f"127.0.0.1:{free_port()}", "--location", str(srv.location), code=1)
    assert "cannot open the database" in err  # it is the running server's
    srv.stop()
    _, err = cli("serve", "--bind", f"127.0.0.1:{free_port()}", "--location", str(srv.location), "--scene", SCENE,
                 "--token-file", str(tmp_path / "t"), code=1)
    assert "world is not empty (version 1)" in err


def test_serve_runs_the_server_until_it_is_stopped(tmp_path: Path) -> None:
    port = free_port()
    url = f"http://127.0.0.1:{port}"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("PRAGMATA_ONTOLOGY_PATH", None)
    proc = subprocess.Popen([sys.executable, "-m", "reasoner.cli", "serve", "--bind", f"127.0.0.1:{port}",
                             "--location", str(tmp_path / "db"), "--scene", SCENE, "--token-file",
                             str(tmp_path / "token")], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        assert proc.stdout is not None
        printed = proc.stdout.readline()  # the URL, printed once it answers (EOF if serve ended)
        answered = client(url).query("ASK { w:small_bottle a p:small_bottle }").boolean
    finally:
        out, err = stop(proc)
    assert proc.returncode == 0, err
    assert printed.strip() == url and answered is True and out.strip() == ""
    assert f"commits need the token in {tmp_path / 'token'}" in err and "stopping the server" in err
    assert not client(url).ping()


def test_an_update_of_the_ontology_is_refused_on_a_shared_world(pristine: ServeProcess) -> None:
    srv = pristine
    before = client(srv.url).dataset()
    _, err = cli("--kb", srv.url, "query", "DELETE { GRAPH ?g { p:bowl pc:mass ?m } } INSERT { GRAPH ?g { p:bowl "
                 "pc:mass 9.0 } } WHERE { GRAPH ?g { p:bowl pc:mass ?m } }", code=1,
                 env={"PRAGMATA_KB_TOKEN": srv.token or ""})  # a valid edit of a class: still refused
    assert "changed the ontology" in err and "nothing was written" in err
    assert client(srv.url).dataset() == before


def test_serve_detach_leaves_the_server_running_and_names_its_process(tmp_path: Path) -> None:
    import os as _os
    import re
    import signal

    bind = f"127.0.0.1:{free_port()}"
    out, err = cli("serve", "--detach", "--bind", bind, "--scene", SCENE, "--token-file", str(tmp_path / "t"),
                   "--location", str(tmp_path / "db"))
    found = re.search(r"server process (\d+) keeps running", err)
    assert out.strip() == f"http://{bind}" and found
    pid = int(found.group(1))
    try:
        assert client(f"http://{bind}").query("ASK { w:small_bottle a p:small_bottle }").boolean is True
    finally:
        _os.kill(pid, signal.SIGTERM)
        _os.waitpid(pid, 0)  # a child of this process (the CLI ran in it): reap it
    assert not client(f"http://{bind}").ping()
