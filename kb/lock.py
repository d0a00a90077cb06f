"""A commit lock over plain SPARQL reads and writes: Lamport's bakery algorithm on a shared server.

Why a lock, and why this one (see ``docs/server.md``): a shared world's commit
must be *check the basis, then write*, with nobody else's commit in between.
One conditional SPARQL update (``DELETE … INSERT … WHERE { version = N }``)
does that only on a server that runs updates one at a time. Oxigraph's
in-memory store does (a global transaction lock: 4 clients × 150 conditional
increments end at 600); its on-disk store (RocksDB) does not: an update's
``WHERE`` is evaluated on a snapshot taken when the update starts and its
writes go in as a batch, with no conflict check ("repeatable read", its own
documentation says), so two updates that start together both see version N and
both commit (measured, ``bench/server_bench.py``: 4 × 150 "successful"
increments end at 523-596 in five runs, 4 to 77 lost). SPARQL 1.1 itself promises nothing about isolation between requests.

So the commit's mutual exclusion is built from the two things every SPARQL 1.1
server does give, and that Oxigraph on disk was checked to give (its source:
every query and update runs on one RocksDB snapshot, an update's changes are
committed as one write batch): **(A)** each request is atomic — an update is
all or nothing, a query reads one consistent state; **(B)** a request that
starts after another returned sees its effect. With those, requests on one
server behave as atomic reads and writes of shared registers, and Lamport's
bakery algorithm (1974) gives mutual exclusion without any atomic
read-modify-write — and with any number of clients, who join by writing a
ticket (dynamic membership: no fixed list of processes).

The protocol (graph :data:`LOCK_GRAPH`, one ``pc:Ticket`` node per client waiting
or holding):

1. ``INSERT DATA`` my ticket with ``pc:choosing true`` (and who I am: client
   name, process id, host — for the message when it is stuck);
2. one update: delete my ``choosing`` and write ``pc:number`` = the largest
   number among all tickets + 1 (read on that update's snapshot, which
   starts after step 1 returned);
3. poll, one query per poll: every ticket; wait while another ticket is
   ``choosing`` or has a smaller ``(number, ticket IRI)`` than mine;
4. the critical section (the caller's check of its basis and its write; the
   write request also deletes my ticket, so write and release are one atomic
   update), else 5.;
5. delete my ticket (on every error path too).

**Why it is correct.** Let clients *i* and *j* both be in the critical section,
and let *tᵢ* and *tⱼ* be the snapshots of their last polls (each after its own
step 2 returned; each ticket is still there, since it is deleted only on
leaving). Look at *j*'s ticket in *i*'s snapshot *tᵢ*. It cannot be
``choosing`` (*i* would wait). If it is numbered, *i* saw ``(nⱼ, j) >
(nᵢ, i)``; then in *tⱼ*, *i*'s ticket is either numbered (*j* sees the smaller
``(nᵢ, i)`` and waits — a contradiction), ``choosing`` (*j* waits), or absent —
but then *i*'s step 1 committed after *tⱼ*, so *i*'s step 2 read after
*tⱼ*, which is after *j*'s number was written, and ``nᵢ > nⱼ``: a
contradiction. If *j*'s ticket is absent in *tᵢ*, *j*'s step 1 committed after
*tᵢ*, so (by **B**) *j*'s step 2 read after *i*'s number was written and
``nⱼ > nᵢ``; *j*'s last poll *tⱼ* came after that and *i*'s ticket was still
there, numbered ``nᵢ < nⱼ``: *j* waits — a contradiction. So the critical
sections never overlap; and since a holder's write returns before its ticket's
deletion commits (or commits with it), the next holder's poll snapshot — and
every request after it — sees that write (**B**). A write's ``WHERE`` inside
the critical section therefore checks the latest state: the conditional
update is serialized by the lock, on any server with **A** and **B**.

**Waiting is bounded by a count of polls**, not by the clock: the polls are
paced by short sleeps (doubling from 1 ms to 5 ms), and after ``polls`` of
them the wait ends with :class:`~kb.errors.LockedError` naming the holder.
The lock is held only around a commit (a few requests), never while planning.

**Stale tickets.** A client that crashes between steps 1 and 5 leaves its
ticket, and every later commit waits on it until it is removed:
:func:`break_lock` (``SharedWorld.break_lock()``, ``pragmata --kb URL
unlock``) removes tickets, and ``pragmata serve`` removes those of a previous
server run when it starts a server. A ticket whose removal failed (the server
did not answer) is remembered by its :class:`BakeryLock` and removed with its
next ticket; its own old tickets never make it wait. (They still make others
wait until then: a request the server received but never answered may still
be applied. That is the one case the lock does not cover: a commit's write
that timed out and is applied late, while the same client's next commit —
which removed the old ticket — is in its critical section.)

Why written here rather than taken from a library: no Python library offers
mutual exclusion over a SPARQL endpoint; the usual alternatives need an
atomic compare-and-set the SPARQL protocol does not have (the failed
conditional update above), or a second service (Redis, a lock server) the
project does not otherwise need.
"""

from __future__ import annotations

import json
import os
import socket
import time
import uuid
from dataclasses import dataclass
from typing import TYPE_CHECKING

from .errors import LockedError, RemoteError
from .namespaces import CORE, WORLD

if TYPE_CHECKING:
    from .remote import SparqlClient

__all__ = ["BakeryLock", "LOCK_GRAPH", "Ticket", "break_lock", "tickets"]

#: named graph of the commit lock's tickets (not part of the world state: never pulled)
LOCK_GRAPH = WORLD + "locks"
_L = f"<{LOCK_GRAPH}>"
_TICKET = f"<{CORE}Ticket>"
_NUMBER = f"<{CORE}number>"
_CHOOSING = f"<{CORE}choosing>"
_CLIENT = f"<{CORE}client>"
_PID = f"<{CORE}pid>"
_HOST = f"<{CORE}host>"


@dataclass(frozen=True)
class Ticket:
    """A ticket of the commit lock as the server holds it."""

    #: the ticket's IRI
    iri: str
    client: str
    pid: int | None
    host: str
    #: its number once chosen (``None`` while choosing)
    number: int | None
    choosing: bool

    @property
    def key(self) -> tuple[int, str]:
        """The bakery order: smaller number first, ties by IRI."""
        return (self.number or 0, self.iri)

    def describe(self) -> str:
        """Who holds it, for messages: ``'robotA' (pid 12 on host lab1, ticket w:ticket_…)``."""
        pid = f"pid {self.pid}" if self.pid is not None else "no pid"
        return f"{self.client!r} ({pid} on host {self.host or '?'}, ticket {self.iri})"


def tickets(client: "SparqlClient") -> list[Ticket]:
    """Every ticket of the commit lock on the server (one query), in bakery order."""
    res = client.query(f"""SELECT ?t ?n ?c ?who ?pid ?host WHERE {{ GRAPH {_L} {{ ?t a {_TICKET} .
        OPTIONAL {{ ?t {_NUMBER} ?n }} OPTIONAL {{ ?t {_CHOOSING} ?c }} OPTIONAL {{ ?t {_CLIENT} ?who }}
        OPTIONAL {{ ?t {_PID} ?pid }} OPTIONAL {{ ?t {_HOST} ?host }} }} }}""")
    out = []
    for t, n, c, who, pid, host in res.rows:
        out.append(Ticket(t.value, who.value if who is not None else "", int(pid.value) if pid is not None else None,
                          host.value if host is not None else "", int(n.value) if n is not None else None,
                          c is not None and c.value == "true"))
    return sorted(out, key=lambda k: (k.choosing, k.key))


def break_lock(client: "SparqlClient", iris: list[str] | None = None) -> list[Ticket]:
    """Remove tickets of the commit lock (all, or those named); return the ones removed.

    For tickets of clients that crashed: removing a live client's ticket lets another
    client commit at the same time as it (its own write then still checks its basis,
    but the two are no longer serialized).
    """
    found = tickets(client)
    gone = [t for t in found if iris is None or t.iri in iris]
    if gone:
        client.update(" ;\n".join(_delete(t.iri) for t in gone), what="update (remove commit lock tickets)")
    return gone


def _delete(iri: str) -> str:
    return f"DELETE WHERE {{ GRAPH {_L} {{ <{iri}> ?p ?o }} }}"


class BakeryLock:
    """The commit lock of one client (see the module docstring); one holder at a time per object.

    :param client: the server.
    :param name: who this client is (written into its tickets).
    :param polls: how many polls a wait may take before :class:`~kb.errors.LockedError`.
    """

    def __init__(self, client: "SparqlClient", *, name: str, polls: int = 4000) -> None:
        if polls < 1:
            raise ValueError("polls must be at least 1")
        self.client = client
        self.name = name
        self.polls = polls
        #: tickets of this object whose removal was not confirmed (removed with the next ticket)
        self.stale: set[str] = set()
        #: polls the last acquisition took (1: the lock was free)
        self.last_polls = 0

    def acquire(self) -> str:
        """Take the lock; return the ticket's IRI (pass it to :meth:`release_text` or :meth:`release`).

        :raises LockedError: if another ticket kept it through :attr:`polls` polls (named in the error).
        :raises RemoteError: for a server that fails (kind ``read_only`` at the ticket's first write).
        """
        iri = f"{WORLD}ticket_{uuid.uuid4().hex}"
        me = f"<{iri}>"
        who = (f"{me} a {_TICKET} ; {_CHOOSING} true ; {_CLIENT} {json.dumps(self.name)} ; "
               f"{_PID} {os.getpid()} ; {_HOST} {json.dumps(socket.gethostname())} .")
        old = sorted(self.stale)
        try:
            self.client.update(" ;\n".join([*(_delete(t) for t in old), f"INSERT DATA {{ GRAPH {_L} {{ {who} }} }}"]),
                               what="update (commit lock ticket)")
        except RemoteError as e:
            if e.kind == "read_only":
                raise RemoteError(f"the SPARQL server at {self.client.url} is read-only: it refused the commit "
                                  f"lock's ticket, the first write of every commit ({e}); nothing was written",
                                  kind="read_only", url=e.url) from None
            if e.kind in ("timeout", "unreachable"):
                self.stale.add(iri)  # it may have been applied: remove it with the next ticket
            if e.kind == "timeout":
                raise RemoteError(f"{e}; nothing of the commit was written (only its lock ticket may be: "
                                  f"this client's next commit removes it)", kind="timeout", url=e.url) from None
            raise
        self.stale.difference_update(old)
        try:
            self.client.update(f"""DELETE {{ GRAPH {_L} {{ {me} {_CHOOSING} true }} }}
                INSERT {{ GRAPH {_L} {{ {me} {_NUMBER} ?n }} }}
                WHERE {{ GRAPH {_L} {{ {me} {_CHOOSING} true }}
                         {{ SELECT (MAX(?m) AS ?top) WHERE {{ GRAPH {_L} {{ ?x {_NUMBER} ?m }} }} }}
                         BIND(COALESCE(?top, 0) + 1 AS ?n) }}""", what="update (commit lock number)")
            self._wait(iri)
        except RemoteError as e:
            if e.kind in ("timeout", "unreachable"):  # asking again would only wait again
                self.stale.add(iri)
            else:
                self.release(iri)
            raise
        except BaseException:
            self.release(iri)
            raise
        return iri

    def _wait(self, iri: str) -> None:
        pause = 0.001
        blocker: Ticket | None = None
        for k in range(1, self.polls + 1):
            found = tickets(self.client)
            mine = next((t for t in found if t.iri == iri), None)
            if mine is None or mine.number is None:
                raise LockedError(f"the commit lock's ticket {iri} was removed while this client waited for the "
                                  f"lock (someone broke the lock); nothing was written", url=self.client.url,
                                  ticket=iri)
            blocker = next((t for t in found if t.iri != iri and t.iri not in self.stale
                            and (t.choosing or t.key < mine.key)), None)
            if blocker is None:
                self.last_polls = k
                return
            time.sleep(pause)
            pause = min(2 * pause, 0.005)
        assert blocker is not None
        raise LockedError(f"the shared world at {self.client.url} stayed locked through {self.polls} polls: the "
                          f"commit lock is held by {blocker.describe()}; nothing was written. If that client has "
                          f"crashed, remove its ticket: pragmata --kb {self.client.url} unlock",
                          url=self.client.url, ticket=blocker.iri, client=blocker.client, pid=blocker.pid,
                          host=blocker.host)

    @staticmethod
    def release_text(iri: str) -> str:
        """The update operation that releases the lock (appended to the critical section's write)."""
        return _delete(iri)

    def release(self, iri: str) -> None:
        """Delete the ticket (its own request); if the server does not answer, remember it as stale."""
        try:
            self.client.update(_delete(iri), what="update (release the commit lock)")
        except RemoteError:
            self.stale.add(iri)
            return
        self.stale.discard(iri)
