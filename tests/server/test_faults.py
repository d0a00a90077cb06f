"""Faults of a shared world: the server stops mid-run, hangs (a time-out), or is read-only."""

from __future__ import annotations

from pathlib import Path

import pytest

from kb.errors import RemoteError
from kb.lock import tickets
from kb.remote import SparqlClient, state_quads
from kb.server import OxigraphServer
from reasoner.shared import run_shared

GOAL = "(on small_bottle tray)"
SETTINGS = {"execute": False}


def _state(url: str) -> frozenset:  # noqa: ANN001
    return state_quads(SparqlClient(url).dataset())


def test_a_server_that_stops_mid_run_loses_nothing_and_a_retry_commits(served, robot) -> None:  # noqa: ANN001
    srv = served("pick_and_place_unreachable")
    before = _state(srv.url)
    kb, shared = robot(srv.url, "A")

    def progress(line: str) -> None:
        if line.startswith("plan:") and srv.running:  # the run has read the world and planned
            srv.stop()

    with pytest.raises(RemoteError, match="cannot reach the SPARQL server") as e:
        run_shared(shared, GOAL, progress=progress, settings=SETTINGS, attempts=1)
    assert e.value.kind == "unreachable"
    assert kb.world.holds("on", "small_bottle", "table")  # the replica is back as it was read
    again = OxigraphServer(srv.location, srv.bind).start()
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
    before = _state(srv.url)
    kb, shared = robot(srv.url, "A")  # attached with the default time-out: a slow machine must not fail here
    kb.world.retract_fact("free", "left_arm")
    changed = frozenset(kb.world.snapshot().quads)
    shared.client.close()
    shared.client.timeout = 0.5  # only the requests to the frozen server: they can never be answered
    srv.pause()
    try:
        with pytest.raises(RemoteError, match="did not answer the query within 0.5 s") as e:
            shared.server_version()
        assert e.value.kind == "timeout"
        # hung before the commit: its first request (the lock's ticket) times out, nothing else is sent
        with pytest.raises(RemoteError, match=r"commit lock ticket\) within 0.5 s .*nothing of the commit was "
                                              r"written") as e:
            shared.push()
        assert e.value.kind == "timeout"
    finally:
        srv.resume()
    # hung between taking the lock and the write: the write's outcome is unknown
    acquire = shared.lock.acquire

    def acquire_then_hang() -> str:
        ticket = acquire()
        srv.pause()
        return ticket

    shared.lock.acquire = acquire_then_hang  # type: ignore[method-assign]
    try:
        with pytest.raises(RemoteError, match="whether transaction [0-9a-f]+ committed is unknown") as e:
            shared.push()
        assert e.value.kind == "timeout" and e.value.tx
    finally:
        shared.lock.acquire = acquire  # type: ignore[method-assign]
        srv.resume()
    assert _state(srv.url) in (before, changed)  # one read, one snapshot: all of the write or none of it
    # redoing the work is safe whichever it was: the world ends with the change exactly once, and the
    # tickets the time-outs may have left are removed by this client's next commit
    shared.client.close()
    shared.client.timeout = 30.0
    shared.transact(lambda k: k.world.retract_fact("free", "left_arm"), attempts=3)
    assert _state(srv.url) == changed
    kb.world.assert_fact("free", "left_arm")
    shared.push()
    assert tickets(shared.client) == []


def test_a_read_only_server_answers_reads_and_refuses_writes(tmp_path: Path, served, robot) -> None:  # noqa: ANN001
    srv = served("pick_and_place")
    before = _state(srv.url)
    srv.stop()
    ro = OxigraphServer(srv.location, srv.bind, read_only=True).start()
    try:
        kb, shared = robot(ro.url, "A")
        assert kb.world.holds("on", "small_bottle", "table")
        kb.world.retract_fact("free", "left_arm")
        with pytest.raises(RemoteError, match="is read-only: it refused the commit lock's ticket, the first "
                                              "write of every commit .*HTTP 403.*nothing was written") as e:
            shared.push()
        assert e.value.kind == "read_only"
        with pytest.raises(RemoteError, match="read-only"):
            run_shared(shared, GOAL, settings=SETTINGS, attempts=1)
        assert _state(ro.url) == before
    finally:
        ro.stop()


def test_nothing_listening_is_unreachable(robot) -> None:  # noqa: ANN001
    from kb.server import free_port

    with pytest.raises(RemoteError, match="cannot reach the SPARQL server") as e:
        robot(f"http://127.0.0.1:{free_port()}")
    assert e.value.kind == "unreachable"
