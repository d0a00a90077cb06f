"""Faults of a shared world, against a real server: a client killed at each step of its commit, the server
paused or killed in the middle of a commit, a lost response (the commit's key), the server stopping mid-run."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from server_cases import TOKENS, client, unreachable

from kb.errors import RemoteError
from kb.remote import STEPS, state_quads
from reasoner.cli.serve_process import ServeProcess
from reasoner.shared import run_shared

ROOT = Path(__file__).resolve().parents[2]
WORKER = Path(__file__).with_name("worker.py")
GOAL = "(on small_bottle tray)"
SETTINGS = {"execute": False}
POLLS = 3000  # safety nets: at most this many polls, 0.01-0.05 s apart


def _state(url: str) -> frozenset:  # noqa: ANN001
    return state_quads(client(url).dataset())


def _stopped(pid: int) -> bool:
    """Whether the process is stopped (SIGSTOP): its state in /proc is ``T``."""
    return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] == "T"


def _wait(condition, what: str) -> None:  # noqa: ANN001
    for _ in range(POLLS):
        if condition():
            return
        time.sleep(0.01)
    raise AssertionError(f"{what}: not after {POLLS} polls")


@pytest.mark.parametrize("step", STEPS)
def test_a_client_killed_at_any_step_of_its_commit_leaves_the_others_able_to_commit_at_once(
        step: str, served, robot) -> None:  # noqa: ANN001
    srv = served("pick_and_place")
    before = _state(srv.url)
    env = {**os.environ, "PYTHONPATH": str(ROOT), "PRAGMATA_KB_TOKEN": TOKENS[srv.url]}
    proc = subprocess.run([sys.executable, str(WORKER), "dies", srv.url, "doomed", step], env=env,
                          capture_output=True, text=True)
    assert proc.returncode == -9, proc.stderr[-2000:]  # it died at that step
    tx = json.loads(proc.stdout.splitlines()[0])["tx"]
    kb, shared = robot(srv.url, "B")
    if step in ("connect", "half_sent"):  # the server never got the whole request: it can never apply it
        assert not shared.committed(tx) and _state(srv.url) == before
    else:  # it got the whole request: it applies it once (answering a client that is gone)
        _wait(lambda: shared.committed(tx), "the dead client's complete commit is applied")
        shared.pull()
        assert not kb.world.holds("free", "left_arm") and len(kb.world.failures()) == 1
    # nothing is left behind that others must wait for or clean up: B commits on its first attempt,
    # also a change of the very object the dead client changed
    _, commit = shared.transact(lambda k: k.world.retract_fact("free", "right_arm") or
                                k.world.assert_fact("free", "left_arm"), attempts=1)
    assert commit is not None and [t["tx"] for t in shared.log()][-1] == commit.tx
    assert [t["version"] for t in shared.log()] == list(range(1, len(shared.log()) + 1))


def test_a_lost_response_is_sent_again_and_applied_exactly_once(served, robot) -> None:  # noqa: ANN001
    srv = served("pick_and_place")
    before = _state(srv.url)
    kb, shared = robot(srv.url, "A")
    kb.world.retract_fact("free", "left_arm")
    kb.world.add_failure(unreachable(why="lost response"))
    changed = frozenset(kb.world.snapshot().quads)
    cut: list[str] = []

    def lose(step: str) -> None:  # the first commit request's answer never arrives: cut the connection
        if step == "sent" and not cut:
            cut.append(step)
            conn = shared.client._http
            assert conn is not None and conn.sock is not None
            conn.sock.shutdown(socket.SHUT_RDWR)

    shared.client.fault = lose
    commit = shared.push()
    shared.client.fault = None
    assert cut and commit is not None
    log = shared.log()
    assert [t["tx"] for t in log].count(commit.tx) == 1 and log[-1]["version"] == commit.version == 2
    assert _state(srv.url) == changed != before  # the change once, not twice, nothing else
    # the same key once more (as a client would after any doubt): the recorded outcome, nothing applied
    again = shared.client.commit(shared_request(shared, commit.tx))
    assert again == (200, {"tx": commit.tx, "version": 2, "replayed": True})
    assert _state(srv.url) == changed and len(shared.log()) == 2


def shared_request(shared, tx: str):  # noqa: ANN001, ANN201 - a commit request with key ``tx`` (any content)
    from kb.commits import CommitRequest

    return CommitRequest(tx, "again", {}, (), (), frozenset())


def test_a_server_paused_in_the_middle_of_a_commit_finishes_it_and_the_next_one_after(serve, robot) -> None:  # noqa: ANN001
    srv = serve("pick_and_place", env={"PRAGMATA_SERVER_FAULT": "stop"})  # stops itself inside its first commit
    before = _state(srv.url)
    kb_a, a = robot(srv.url, "A")
    kb_b, b = robot(srv.url, "B")
    kb_a.world.retract_fact("free", "left_arm")
    kb_b.world.retract_fact("free", "right_arm")
    done: dict[str, object] = {}

    def push(name: str, shared) -> None:  # noqa: ANN001
        try:
            done[name] = shared.push()
        except Exception as e:  # noqa: BLE001 - reported below
            done[name] = e

    ta = threading.Thread(target=push, args=("A", a))
    ta.start()
    assert srv.proc is not None
    _wait(lambda: _stopped(srv.proc.pid), "the server stopped inside A's commit")
    sent = threading.Event()
    b.client.fault = lambda step: sent.set() if step == "sent" else None
    tb = threading.Thread(target=push, args=("B", b))  # B's commit arrives while the server is stopped
    tb.start()
    _wait(sent.is_set, "B sent its commit")
    srv.resume()
    ta.join()
    tb.join()
    assert {c.version for c in done.values()} == {2, 3}, done  # type: ignore[union-attr]
    kb, shared = robot(srv.url, "checker")
    assert not kb.world.holds("free", "left_arm") and not kb.world.holds("free", "right_arm")
    assert [t["client"] for t in shared.log()][1:] == ["A", "B"]  # A's commit first: it held the server's mutex
    assert _state(srv.url) != before


def test_a_server_killed_in_the_middle_of_a_commit_applied_none_of_it_and_the_same_key_commits_once(
        serve, robot, tmp_path: Path) -> None:  # noqa: ANN001
    srv = serve("pick_and_place", env={"PRAGMATA_SERVER_FAULT": "exit"}, location=tmp_path / "db")
    before = _state(srv.url)
    kb, shared = robot(srv.url, "A")
    kb.world.retract_fact("free", "left_arm")
    changed = frozenset(kb.world.snapshot().quads)
    with pytest.raises(RemoteError, match="whether transaction [0-9a-f]+ committed is unknown") as e:
        shared.push()
    assert e.value.kind == "unreachable" and e.value.tx and shared.unanswered is not None
    srv.stop()
    again = ServeProcess(tmp_path / "db", srv.bind).start()  # the same database, no fault hook
    TOKENS[again.url] = again.token or ""
    try:
        assert _state(again.url) == before  # the commit the server died in: none of it
        commit = shared.resend()  # the same key: applied now, once
        assert commit is not None and commit.tx == e.value.tx and commit.version == 2
        assert shared.resend() is None
        assert _state(again.url) == changed
        assert [t["tx"] for t in shared.log()].count(commit.tx) == 1
    finally:
        again.stop()


def test_a_server_that_stops_mid_run_loses_nothing_and_a_retry_commits(served, robot) -> None:  # noqa: ANN001
    srv = served("pick_and_place_unreachable")
    before = _state(srv.url)
    kb, shared = robot(srv.url, "A")

    def progress(line: str) -> None:
        if line.startswith("plan:") and srv.running:  # the run has read the world and planned
            srv.stop()

    with pytest.raises(RemoteError, match="cannot reach the server") as e:
        run_shared(shared, GOAL, progress=progress, settings=SETTINGS, attempts=1)
    assert e.value.kind == "unreachable"
    assert kb.world.holds("on", "small_bottle", "table")  # the replica is back as it was read
    again = ServeProcess(srv.location, srv.bind).start()
    TOKENS[again.url] = again.token or ""
    try:
        assert _state(again.url) == before  # nothing half-written
        run = run_shared(shared, GOAL, settings=SETTINGS)
        assert run.result.success and run.commit is not None
        after = _state(again.url)
        assert after == (before - set(run.commit.removed)) | set(run.commit.added)
        kb_b, _ = robot(again.url, "B")
        assert kb_b.world.holds("on", "small_bottle", "tray")
        # the failure fact of the right arm is there (expired now: the bottle it was about has moved)
        assert [(f.predicate, *f.args, f.expired) for f in kb_b.world.failures()] == [
            ("unreachable", "small_bottle", "right_arm", True)]
    finally:
        again.stop()


def test_a_hung_server_is_a_time_out_error_never_a_silent_result(served, robot) -> None:  # noqa: ANN001
    srv = served("pick_and_place")
    kb, shared = robot(srv.url, "A")  # attached with the default time-out: a slow machine must not fail here
    kb.world.retract_fact("free", "left_arm")
    shared.client.close()
    shared.client.timeout = 0.5  # only the requests to the frozen server: they can never be answered
    shared.resends = 0
    srv.pause()
    try:
        with pytest.raises(RemoteError, match="did not answer the query within 0.5 s") as e:
            shared.server_version()
        assert e.value.kind == "timeout"
        with pytest.raises(RemoteError, match="whether transaction [0-9a-f]+ committed is unknown") as e:
            shared.push()
        assert e.value.kind == "timeout"
    finally:
        srv.resume()
    shared.client.close()
    shared.client.timeout = 30.0
    # the server got the request and applies it when it runs again; the resend with the same key is
    # applied or answered from the log, whichever comes first: once either way
    commit = shared.resend()
    assert commit is not None and commit.tx == e.value.tx and commit.version == 2
    assert [t["tx"] for t in shared.log()].count(commit.tx) == 1


def test_nothing_listening_is_unreachable(robot) -> None:  # noqa: ANN001
    from reasoner.cli.serve_process import free_port

    with pytest.raises(RemoteError, match="cannot reach the server") as e:
        robot(f"http://127.0.0.1:{free_port()}")
    assert e.value.kind == "unreachable"
