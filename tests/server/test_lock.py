"""The shared world's commit lock (Lamport's bakery over SPARQL): order, a stuck holder, breaking it."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from server_cases import stop, unreachable
from click.testing import CliRunner

from kb.errors import LockedError
from kb.lock import BakeryLock, tickets
from kb.remote import SparqlClient
from kb.server import OxigraphServer, free_port
from reasoner.cli import app

ROOT = Path(__file__).resolve().parents[2]


def test_a_second_client_waits_for_the_holder_and_gets_the_lock_after_it(server) -> None:  # noqa: ANN001
    a = BakeryLock(SparqlClient(server.url), name="A")
    b = BakeryLock(SparqlClient(server.url), name="B", polls=3)
    held = a.acquire()
    assert a.last_polls == 1  # the lock was free: one poll
    [t] = tickets(a.client)
    assert (t.iri, t.client, t.pid, t.host, t.number, t.choosing) == (
        held, "A", os.getpid(), socket.gethostname(), 1, False)
    with pytest.raises(LockedError, match=r"stayed locked through 3 polls: the commit lock is held by 'A' "
                                          rf"\(pid {os.getpid()} on host .*nothing was written") as e:
        b.acquire()
    assert (e.value.kind, e.value.client, e.value.pid, e.value.ticket) == ("locked", "A", os.getpid(), held)
    assert [t.iri for t in tickets(a.client)] == [held]  # B's ticket went with its failed wait
    a.release(held)
    mine = b.acquire()
    assert [(t.iri, t.number) for t in tickets(a.client)] == [(mine, 1)]  # numbers start again at 1
    b.release(mine)
    assert tickets(a.client) == []


def test_a_later_ticket_gets_a_larger_number_and_the_lock_when_the_holder_leaves(server) -> None:  # noqa: ANN001
    a = BakeryLock(SparqlClient(server.url), name="A")
    first = a.acquire()
    b = BakeryLock(SparqlClient(server.url), name="B", polls=10**7)  # waits until A leaves, however slow the machine
    got: list[str] = []
    waiter = threading.Thread(target=lambda: got.append(b.acquire()))
    waiter.start()
    c = SparqlClient(server.url)
    for _ in range(6000):  # polls until B has its number (it then waits for A)
        found = tickets(c)
        if len(found) == 2 and found[1].number is not None:
            break
        time.sleep(0.01)
    assert [(t.client, t.number) for t in found] == [("A", 1), ("B", 2)]
    assert not got  # B waits
    a.release(first)
    waiter.join()
    assert [(t.iri, t.client) for t in tickets(c)] == [(got[0], "B")]
    b.release(got[0])


def test_a_ticket_still_choosing_blocks_the_lock(server) -> None:  # noqa: ANN001
    c = SparqlClient(server.url)
    c.update("INSERT DATA { GRAPH w:locks { w:ticket_x a pc:Ticket ; pc:choosing true ; pc:client \"C\" } }")
    b = BakeryLock(SparqlClient(server.url), name="B", polls=2)
    with pytest.raises(LockedError, match="held by 'C'"):
        b.acquire()
    assert [(t.client, t.number, t.choosing) for t in tickets(c)] == [("C", None, True)]


def test_a_crashed_clients_ticket_blocks_commits_until_the_lock_is_broken(served, robot) -> None:  # noqa: ANN001
    srv = served("pick_and_place")
    crashed = BakeryLock(SparqlClient(srv.url), name="crashed robot")
    stale = crashed.acquire()  # and never released
    kb, shared = robot(srv.url, "A")
    shared.lock.polls = 4
    before = SparqlClient(srv.url).dataset()
    kb.world.add_failure(unreachable(why="A"))
    with pytest.raises(LockedError, match="held by 'crashed robot'.*pragmata --kb .* unlock") as e:
        shared.push()
    assert e.value.ticket == stale
    assert SparqlClient(srv.url).dataset() == before  # nothing written, and A's own ticket is gone again
    res = CliRunner().invoke(app, ["--kb", srv.url, "unlock"])
    assert res.exit_code == 0, res.stderr
    assert f"removed 'crashed robot' (pid {os.getpid()}" in res.stdout and "1 ticket(s) removed" in res.stderr
    commit = shared.push()
    assert commit is not None and commit.version == 2
    assert tickets(shared.client) == []
    res = CliRunner().invoke(app, ["unlock"], env={"PRAGMATA_KB": ""})
    assert res.exit_code == 1 and "give its server with --kb URL" in res.stderr


def test_a_lock_broken_under_a_holder_writes_nothing(served, robot) -> None:  # noqa: ANN001
    srv = served("pick_and_place")
    kb, shared = robot(srv.url, "A")
    acquire = shared.lock.acquire

    def acquire_then_broken() -> str:
        ticket = acquire()
        shared.break_lock()  # someone removes the ticket while A holds the lock
        return ticket

    shared.lock.acquire = acquire_then_broken  # type: ignore[method-assign]
    before = SparqlClient(srv.url).dataset()
    kb.world.retract_fact("free", "left_arm")
    with pytest.raises(LockedError, match="was removed while this client held it.*nothing was written"):
        shared.push()
    assert SparqlClient(srv.url).dataset() == before


def test_serve_removes_the_tickets_of_a_previous_run(tmp_path: Path) -> None:
    db = tmp_path / "db"
    port = free_port()
    old = OxigraphServer(db, f"127.0.0.1:{port}").start()
    try:
        BakeryLock(SparqlClient(old.url), name="crashed robot").acquire()
    finally:
        old.stop()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("PRAGMATA_ONTOLOGY_PATH", None)
    env.pop("PRAGMATA_KB", None)
    proc = subprocess.Popen([sys.executable, "-m", "reasoner.cli", "serve", "--bind", f"127.0.0.1:{port}",
                             "--location", str(db)], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        assert proc.stdout is not None
        printed = proc.stdout.readline()  # the URL, once the server runs with the knowledge base on it
        assert printed.strip() == old.url
        assert tickets(SparqlClient(old.url)) == []
    finally:
        _, err = stop(proc)
    assert "removed 1 commit lock ticket(s) of a previous run: 'crashed robot'" in err
