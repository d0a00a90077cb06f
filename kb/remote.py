"""The knowledge base on a SPARQL 1.1 server: an HTTP client and a shared world with versioned commits.

Design (see ``docs/server.md``):

- **The same kb API over two stores.** A :class:`~kb.knowledge.KnowledgeBase`
  always answers from its embedded pyoxigraph store. With a server, that store
  is a *local replica*: :meth:`SharedWorld.pull` reads the world state (the
  default graph and the state graphs of :data:`kb.world.STATE_GRAPHS`) and the
  world's version in **one** SELECT, planning and grounding work on the
  replica, and :meth:`SharedWorld.push` sends everything that changed since
  the pull in **one** SPARQL UPDATE. So a run costs a read and a commit (five requests:
  the lock's ticket, its number, a poll, the write, "did my write commit?"), whatever it does in between.
- **The ontology is loaded locally from its files** (as without a server: fast,
  and errors keep their file and line); the server holds a copy in one named
  graph per file, so other SPARQL clients see classes and world together, and
  a fingerprint of the files' contents. A client whose ontology differs from the
  server's is refused (:class:`~kb.errors.RemoteError` kind ``mismatch``): two
  robots never plan from different class knowledge.
- **Optimistic transactions under a commit lock.** The graph :data:`TX_GRAPH`
  holds the world's version (``w:state pc:version N``) and one
  ``pc:Transaction`` node per commit (id, version, client, counts). A push
  takes the shared world's commit lock (:mod:`kb.lock`: Lamport's bakery
  algorithm over plain SPARQL reads and writes, held for the few requests of
  the commit, never while planning), then sends one update ``DELETE {old
  version, removed quads} INSERT {new version, transaction, added quads}
  WHERE {version is still the one pulled}`` that also releases the lock: it
  changes all or nothing, and nothing when another writer committed since the
  pull. The push then asks whether its transaction id is there; if not,
  :class:`~kb.errors.ConflictError`. The lock is needed because one
  conditional update is *not* enough on a server that evaluates an update's
  ``WHERE`` on a snapshot without serializing updates — Oxigraph's on-disk
  store does exactly that, and two such updates both commit (measured in
  ``bench/server_bench.py``); the lock relies only on each request being
  atomic and seen by every request that starts after it returned.
  One version for the whole world: the planner reads every fact, so any
  commit may change a plan; :meth:`SharedWorld.transact` re-reads and re-does
  the work (a bounded number of times) instead of overwriting. Only a change
  that adds nothing but new records (failure facts, experience) has a
  narrower basis: that its node IRIs are still free (see :meth:`SharedWorld.push`).
- **Failures are errors, never silent results.** A refused connection, a
  time-out (the transport's safety net), a read-only server, an answer that
  does not parse: each raises :class:`~kb.errors.RemoteError` with its
  ``kind``. After a time-out on a write the outcome is unknown and the error
  carries the transaction id; :meth:`SharedWorld.committed` tells later.

Why :mod:`http.client` (the standard library) rather than ``requests``: three
kinds of request (POST a query, POST an update, GET/POST the graph store) on
one kept-alive connection (a new TCP connection per request cost more than the
request on a loaded machine), nothing worth a dependency; results are parsed by
pyoxigraph's own W3C result parser (:func:`pyoxigraph.parse_query_results`,
TSV: the fastest of its formats here).
Endpoint paths default to Oxigraph's (``/query``, ``/update``, ``/store``);
other servers take an :class:`Endpoint` with their own.
"""

from __future__ import annotations

import hashlib
import http.client
import json
import socket
import urllib.parse
import uuid
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, Iterable, Sequence, TypeVar

import pyoxigraph as ox

from .errors import ConflictError, LockedError, QueryError, RemoteError
from .lock import LOCK_GRAPH, BakeryLock, Ticket, break_lock
from .namespaces import CORE, PREFIXES, WORLD
from .store import QueryResult
from .world import STATE_GRAPHS, Snapshot

if TYPE_CHECKING:
    from .knowledge import KnowledgeBase

__all__ = ["Commit", "Endpoint", "SharedWorld", "SparqlClient", "TX_GRAPH", "ontology_fingerprint",
           "ontology_quads"]

#: named graph of the world's version and the log of committed transactions
TX_GRAPH = WORLD + "transactions"
STATE = ox.NamedNode(WORLD + "state")
VERSION = ox.NamedNode(CORE + "version")
FINGERPRINT = ox.NamedNode(CORE + "ontologyFingerprint")
TRANSACTION = ox.NamedNode(CORE + "Transaction")
#: the graphs of independent records (failure facts, experience): see :meth:`SharedWorld.push`
_RECORD_GRAPHS = frozenset(g for g in STATE_GRAPHS if isinstance(g, ox.NamedNode))
_RESULTS = "text/tab-separated-values"  # parses fastest (W3C SPARQL 1.1 TSV results)

T = TypeVar("T")


@dataclass(frozen=True)
class Endpoint:
    """Where a SPARQL 1.1 server answers queries, updates and the graph store protocol."""

    query: str
    update: str
    store: str

    @classmethod
    def from_url(cls, url: str) -> "Endpoint":
        """Oxigraph's layout under a base URL: ``/query``, ``/update``, ``/store``.

        :raises RemoteError: for a URL that is not ``http://host:port``.
        """
        parts = urllib.parse.urlsplit(url)
        if parts.scheme not in ("http", "https") or not parts.netloc:
            raise RemoteError(f"knowledge base URL {url!r} must look like http://HOST:PORT", kind="rejected",
                              url=url)
        base = url.rstrip("/")
        return cls(base + "/query", base + "/update", base + "/store")

    @property
    def base(self) -> str:
        """The URL without the endpoint path (for messages)."""
        return self.query.rsplit("/", 1)[0]


class SparqlClient:
    """A SPARQL 1.1 protocol client (query, update, graph store) with errors as data.

    :param url: the server's base URL (Oxigraph layout) or an :class:`Endpoint`.
    :param timeout: seconds one request may take before it is abandoned and reported
        (a safety net against a hung server, never a result).
    """

    def __init__(self, url: str | Endpoint, *, timeout: float = 30.0) -> None:
        self.endpoint = url if isinstance(url, Endpoint) else Endpoint.from_url(url)
        self.timeout = float(timeout)
        #: requests sent so far (the benchmark counts round trips with it)
        self.requests = 0
        self._http: http.client.HTTPConnection | None = None
        self._reused = False

    @property
    def url(self) -> str:
        return self.endpoint.base

    # transport -----------------------------------------------------------------------
    def _connection(self) -> http.client.HTTPConnection:
        if self._http is None:
            parts = urllib.parse.urlsplit(self.endpoint.query)
            cls = http.client.HTTPSConnection if parts.scheme == "https" else http.client.HTTPConnection
            self._http = cls(parts.hostname or "", parts.port, timeout=self.timeout)
            self._reused = False
        return self._http

    def close(self) -> None:
        """Close the kept-alive connection (a later request opens a new one)."""
        if self._http is not None:
            self._http.close()
        self._http = None

    def _send(self, url: str, *, data: bytes | None = None, headers: dict[str, str] | None = None,
              method: str = "GET", what: str = "request") -> bytes:
        parts = urllib.parse.urlsplit(url)
        target = parts.path + (f"?{parts.query}" if parts.query else "")
        for retry in (False, True):
            conn = self._connection()
            reused = self._reused
            self.requests += 1
            try:
                if conn.sock is None:  # a new connection: no Nagle delay between headers and a large body
                    conn.connect()
                    if isinstance(conn.sock, socket.socket):
                        conn.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                conn.request(method, target, body=data, headers=headers or {})
                resp = conn.getresponse()
                body = resp.read()
            except (TimeoutError, socket.timeout):
                self.close()
                raise RemoteError(f"the SPARQL server at {self.url} did not answer the {what} within "
                                  f"{self.timeout:g} s (time-out)", kind="timeout", url=url) from None
            except (http.client.HTTPException, ConnectionError, OSError) as e:
                self.close()
                # a kept-alive connection the server has closed meanwhile: once more on a new one
                # (safe for every request here: queries read; a lock ticket's writes are idempotent, and a
                # commit is conditional on the version and on its ticket, which the commit deletes)
                if reused and not retry and isinstance(e, (http.client.RemoteDisconnected, BrokenPipeError,
                                                           ConnectionResetError)):
                    continue
                reason = getattr(e, "strerror", None) or str(e) or type(e).__name__
                raise RemoteError(f"cannot reach the SPARQL server at {self.url} ({what}): {reason}",
                                  kind="unreachable", url=url) from None
            self._reused = True
            if resp.will_close:
                self.close()
            if resp.status >= 400:
                raise self._http_error(resp.status, body.decode("utf-8", "replace").strip(), what)
            return body
        raise AssertionError("unreachable")  # pragma: no cover - the loop returns or raises

    def _http_error(self, code: int, body: str, what: str) -> RemoteError | QueryError:
        first = body.splitlines()[0] if body else ""
        if code in (401, 403, 405) or "read-only" in body.lower() or "read only" in body.lower():
            return RemoteError(f"the SPARQL server at {self.url} refused the {what}: it is read-only "
                               f"(HTTP {code}{': ' + first if first else ''})", kind="read_only", url=self.url)
        if code == 400 and what.startswith(("query", "update")):
            return QueryError(f"the SPARQL server at {self.url} rejected the {what}: {first}")
        return RemoteError(f"the SPARQL server at {self.url} answered the {what} with HTTP {code}"
                           f"{': ' + first if first else ''}", kind="rejected", url=self.url)

    # SPARQL protocol -----------------------------------------------------------------
    def query(self, text: str) -> QueryResult:
        """Run a SELECT or ASK on the server (the project's prefixes are bound).

        :raises QueryError: if the server rejects the query; :class:`RemoteError` for transport failures.
        """
        data = urllib.parse.urlencode({"query": _prologue(text) + text}).encode()
        raw = self._send(self.endpoint.query, data=data, method="POST", what="query",
                         headers={"Content-Type": "application/x-www-form-urlencoded", "Accept": _RESULTS})
        try:
            res = ox.parse_query_results(raw, format=ox.QueryResultsFormat.TSV)
        except (SyntaxError, ValueError) as e:
            raise RemoteError(f"the SPARQL server at {self.url} sent results that do not parse: {e}",
                              kind="protocol", url=self.url) from None
        if isinstance(res, ox.QueryBoolean):
            return QueryResult("ask", boolean=bool(res))
        variables = tuple(v.value for v in res.variables)
        n = range(len(variables))
        return QueryResult("select", variables=variables, rows=tuple(tuple(s[i] for i in n) for s in res))

    def update(self, text: str, *, what: str = "update") -> None:
        """Run a SPARQL UPDATE on the server (one request, one transaction there).

        :param what: what the update is, for messages (starts with ``update``).
        :raises QueryError: if the server rejects it; :class:`RemoteError` for transport failures,
            kind ``read_only`` for a read-only server.
        """
        self._send(self.endpoint.update, data=(_prologue(text) + text).encode("utf-8"), method="POST",
                   what=what, headers={"Content-Type": "application/sparql-update"})

    def add_quads(self, quads: Iterable[ox.Quad]) -> None:
        """Add quads with one graph store POST (N-Quads) to the dataset."""
        data = ox.serialize(list(quads), format=ox.RdfFormat.N_QUADS) or b""
        self._send(self.endpoint.store, data=data, method="POST", what="graph store upload",
                   headers={"Content-Type": "application/n-quads"})

    def dataset(self) -> list[ox.Quad]:
        """Every quad on the server (graph store GET of the whole dataset)."""
        raw = self._send(self.endpoint.store, headers={"Accept": "application/n-quads"}, what="graph store read")
        try:
            return list(ox.parse(raw, format=ox.RdfFormat.N_QUADS))
        except SyntaxError as e:
            raise RemoteError(f"the SPARQL server at {self.url} sent a dataset that does not parse: {e}",
                              kind="protocol", url=self.url) from None

    def ping(self) -> bool:
        """Whether a SPARQL server answers at the URL (an ASK; transport errors mean no)."""
        try:
            return self.query("ASK {}").boolean is True
        except (RemoteError, QueryError):
            return False


def _prologue(text: str) -> str:
    """PREFIX lines for the project's prefixes the text does not declare itself."""
    low = text.lower()
    return "".join(f"PREFIX {k}: <{v}>\n" for k, v in PREFIXES.items() if f"prefix {k}:" not in low)


def ontology_fingerprint(kb: "KnowledgeBase") -> str:
    """A SHA-256 over the ontology files' contents in load order (paths left out)."""
    h = hashlib.sha256()
    for f in kb.files:
        h.update(hashlib.sha256(f.read_bytes()).digest())
    return h.hexdigest()


def ontology_quads(kb: "KnowledgeBase") -> list[ox.Quad]:
    """The ontology part of ``kb``'s store: every quad outside the state graphs."""
    state = set(STATE_GRAPHS)
    return [q for q in kb.store.quads() if q.graph_name not in state]


@dataclass(frozen=True)
class Commit:
    """A committed write: its transaction id, the version it made, and what it changed."""

    tx: str
    version: int
    added: tuple[ox.Quad, ...]
    removed: tuple[ox.Quad, ...]


def _nt(term: object) -> str:
    if isinstance(term, ox.BlankNode):
        raise RemoteError(f"cannot write the blank node {term} to a shared world (name it)", kind="rejected")
    return str(term)


def _block(quads: Iterable[ox.Quad]) -> str:
    """Quads as an update template: default-graph triples, then one ``GRAPH`` block per named graph."""
    by_graph: dict[str, list[str]] = {}
    for q in quads:
        g = "" if isinstance(q.graph_name, ox.DefaultGraph) else str(q.graph_name)
        by_graph.setdefault(g, []).append(f"{_nt(q.subject)} {_nt(q.predicate)} {_nt(q.object)} .")
    parts = by_graph.pop("", [])
    for g, lines in sorted(by_graph.items()):
        parts.append(f"GRAPH {g} {{ {' '.join(lines)} }}")
    return "\n".join(parts)


class SharedWorld:
    """``kb``'s world state kept on a SPARQL server; ``kb``'s store is the local replica.

    :param kb: the knowledge base (ontology loaded locally).
    :param client: the server.
    :param name: who writes (recorded with every transaction and in its lock tickets).
    :param lock_polls: how many polls a commit waits for the commit lock before :class:`~kb.errors.LockedError`.
    :raises RemoteError: kind ``not_initialized`` if the server holds no pragmata knowledge base,
        ``mismatch`` if its ontology differs from ``kb``'s (checked at every pull).
    """

    def __init__(self, kb: "KnowledgeBase", client: SparqlClient, *, name: str = "pragmata",
                 lock_polls: int = 4000) -> None:
        self.kb = kb
        self.client = client
        self.name = name
        self.fingerprint = ontology_fingerprint(kb)
        #: the version the replica was read at (``None`` before the first pull)
        self.version: int | None = None
        self._base: frozenset[ox.Quad] = frozenset()
        #: the writes this object committed, in order
        self.commits: list[Commit] = []
        #: the commit lock every push takes (see :mod:`kb.lock`)
        self.lock = BakeryLock(client, name=name, polls=lock_polls)

    # reading ---------------------------------------------------------------------------
    def pull(self) -> int:
        """Replace the replica's world state by the server's, in one query; return its version."""
        graphs = " ".join(str(g) for g in STATE_GRAPHS if isinstance(g, ox.NamedNode))
        res = self.client.query(f"""SELECT ?g ?s ?p ?o ?v ?fp WHERE {{
            {{ GRAPH <{TX_GRAPH}> {{ OPTIONAL {{ {STATE} {VERSION} ?v }} OPTIONAL {{ {STATE} {FINGERPRINT} ?fp }} }} }}
            UNION {{ ?s ?p ?o }}
            UNION {{ VALUES ?g {{ {graphs} }} GRAPH ?g {{ ?s ?p ?o }} }} }}""")
        version: int | None = None
        fp: str | None = None
        quads = []
        default = ox.DefaultGraph()
        for g, s, p, o, v, f in res.rows:
            if s is None:
                version = int(v.value) if v is not None else version
                fp = f.value if f is not None else fp
            else:
                quads.append(ox.Quad(s, p, o, g if g is not None else default))
        if fp is None:
            raise RemoteError(f"the SPARQL server at {self.client.url} holds no pragmata knowledge base "
                              f"(start it with 'pragmata serve')", kind="not_initialized", url=self.client.url)
        if fp != self.fingerprint:
            raise RemoteError(f"the SPARQL server at {self.client.url} was started with another ontology "
                              f"(fingerprint {fp[:12]}, local {self.fingerprint[:12]}): load the same "
                              f"ontology folders as 'pragmata serve' did", kind="mismatch", url=self.client.url)
        self.kb.world.restore(Snapshot(tuple(quads)))
        self._base = frozenset(quads)
        self.version = version or 0
        return self.version

    def server_version(self) -> int:
        """The server's world version now (one small query; for polling)."""
        res = self.client.query(f"SELECT ?v WHERE {{ GRAPH <{TX_GRAPH}> {{ {STATE} {VERSION} ?v }} }}")
        return int(res.rows[0][0].value) if res.rows else 0

    def refresh(self) -> bool:
        """Pull if the server's version differs from the replica's; whether it did."""
        if self.version is not None and self.server_version() == self.version:
            return False
        self.pull()
        return True

    # writing ---------------------------------------------------------------------------
    def changes(self) -> tuple[list[ox.Quad], list[ox.Quad]]:
        """What changed in the replica since the pull: ``(removed, added)``, sorted."""
        now = frozenset(self.kb.world.snapshot().quads)
        return sorted(self._base - now, key=str), sorted(now - self._base, key=str)

    def discard(self) -> None:
        """Put the replica back to what was pulled."""
        self.kb.world.restore(Snapshot(tuple(self._base)))

    def push(self) -> Commit | None:
        """Write the replica's changes in one update under the commit lock; ``None`` if nothing changed.

        The commit takes the shared world's lock (:class:`~kb.lock.BakeryLock`: a ticket, its
        number, a poll), then sends one update that checks the basis of the work, writes, and
        releases the lock, then asks whether it committed: five requests when nobody else is
        committing. The basis, checked by the update's ``WHERE`` under the lock (so no other
        commit can come between the check and the write): for any change, that the world's version
        is still the one pulled. A change that only adds new records — nodes whose IRIs were not in
        the world, in the failure or experience graph (a failed run's failure facts, experience) —
        depends on nothing but those IRIs being new, so its condition is only that: it commits
        even after others' commits (records are independent and carry their own fingerprints),
        and it conflicts only if another writer took one of its names. Either way the commit
        makes the next version: versions are 1, 2, 3, ... with none twice.

        :raises ConflictError: if the condition failed (nothing was written).
        :raises LockedError: if the lock stayed held through its polls (nothing was written).
        :raises RemoteError: if the server is unreachable, read-only or times out (kind ``timeout``:
            whether the write committed is unknown; :attr:`RemoteError.tx` names it for :meth:`committed`).
        """
        if self.version is None:
            raise RemoteError("push before pull: read the shared world first", kind="rejected", url=self.client.url)
        removed, added = self.changes()
        if not removed and not added:
            return None
        tx = uuid.uuid4().hex
        old = self.version
        node = ox.NamedNode(f"{WORLD}tx_{tx}")
        subjects = sorted({q.subject for q in added}, key=str)
        known = {q.subject for q in self._base}
        append = not removed and all(q.graph_name in _RECORD_GRAPHS for q in added) and not known & set(subjects)
        log = (f"GRAPH <{TX_GRAPH}> {{ {STATE} {VERSION} ?new . {node} a {TRANSACTION} ; {VERSION} ?new ; "
               f"<{CORE}client> {json.dumps(self.name)} ; <{CORE}added> {len(added)} ; "
               f"<{CORE}removed> {len(removed)} }}")
        names = " ".join(_nt(x) for x in subjects)
        taken = f"{{ VALUES ?s {{ {names} }} {{ GRAPH ?g {{ ?s ?p ?o }} }} UNION {{ ?s ?p ?o }} }}"
        if append:
            basis = (f"OPTIONAL {{ GRAPH <{TX_GRAPH}> {{ {STATE} {VERSION} ?old }} }} "
                     f"BIND(COALESCE(?old, 0) + 1 AS ?new) FILTER NOT EXISTS {taken}")
        else:
            basis = (f"GRAPH <{TX_GRAPH}> {{ {STATE} {VERSION} ?old }} FILTER(?old = {old}) BIND(?old + 1 AS ?new)"
                     if old else f"FILTER NOT EXISTS {{ GRAPH <{TX_GRAPH}> {{ {STATE} {VERSION} ?any }} }} "
                     f"BIND(1 AS ?new)")
        drop = f"GRAPH <{TX_GRAPH}> {{ {STATE} {VERSION} ?old }}\n{_block(removed)}"
        ticket = self.lock.acquire()
        # the write holds only while the ticket does: a write whose lock was broken writes nothing
        held = f"GRAPH <{LOCK_GRAPH}> {{ <{ticket}> <{CORE}number> ?lock }}"
        text = (f"DELETE {{\n{drop}\n}}\nINSERT {{\n{log}\n{_block(added)}\n}}\nWHERE {{ {held} {basis} }} ;\n"
                f"{self.lock.release_text(ticket)}")  # write and release: one request, one transaction
        sent = False
        try:
            self.client.update(text, what="update (commit)")
            sent = True
        except RemoteError as e:
            if e.kind in ("timeout", "unreachable"):
                self.lock.stale.add(ticket)  # the server does not answer: removed with the next ticket
                sent = True
            if e.kind == "timeout":
                raise RemoteError(f"{e}; whether transaction {tx} committed is unknown (ask "
                                  f"SharedWorld.committed('{tx}') once the server answers)", kind="timeout",
                                  url=e.url, tx=tx) from None
            raise
        finally:
            if not sent:
                self.lock.release(ticket)
        version = self.committed_version(tx)
        if version is None:
            found = self.server_version()
            if (not append and found == old) or (append and not self.client.query(f"ASK {taken}").boolean):
                raise LockedError(f"the commit lock's ticket {ticket} was removed while this client held it "
                                  f"(someone broke the lock): nothing was written; read it again and redo the "
                                  f"work", url=self.client.url, ticket=ticket)
            what = ("another writer took one of its names" if append else
                    f"the shared world changed since it was read (version {old}, now {found})")
            raise ConflictError(f"{what}: nothing was written; read it again and redo the work",
                                url=self.client.url, tx=tx, expected=old, found=found)
        commit = Commit(tx, version, tuple(added), tuple(removed))
        self.commits.append(commit)
        self._base = (self._base - set(removed)) | set(added)
        if not append:  # an append does not bring in what others committed meanwhile: keep the version read
            self.version = version
        return commit

    def committed_version(self, tx: str) -> int | None:
        """The version transaction ``tx`` made, or ``None`` if it is not in the server's log."""
        res = self.client.query(f"SELECT ?v WHERE {{ GRAPH <{TX_GRAPH}> {{ <{WORLD}tx_{tx}> {VERSION} ?v }} }}")
        return int(res.rows[0][0].value) if res.rows else None

    def committed(self, tx: str) -> bool:
        """Whether transaction ``tx`` is in the server's log."""
        res = self.client.query(f"ASK {{ GRAPH <{TX_GRAPH}> {{ <{WORLD}tx_{tx}> a {TRANSACTION} }} }}")
        return bool(res.boolean)

    def transact(self, work: Callable[["KnowledgeBase"], T], *, attempts: int = 3,
                 on_conflict: Callable[[ConflictError], None] | None = None) -> tuple[T, Commit | None]:
        """Read, ``work(kb)`` on the replica, write; on a conflict read again and redo, ``attempts`` times.

        If ``work`` raises, nothing is written and the replica's world is put back; work that
        changes the ontology is refused (:class:`RemoteError` kind ``rejected``; the local
        ontology then differs from the files: load the knowledge base again).

        :raises ConflictError: when every attempt met a newer version (naming how many were made).
        :raises RemoteError: for transport failures (nothing was written, except after a time-out
            on the write itself: see :meth:`push`).
        """
        if attempts < 1:
            raise ValueError("attempts must be at least 1")
        last: ConflictError | None = None
        for _ in range(attempts):
            self.pull()
            ontology = frozenset(ontology_quads(self.kb))
            try:
                out = work(self.kb)
            except BaseException:
                self.discard()
                raise
            if frozenset(ontology_quads(self.kb)) != ontology:
                self.discard()
                raise RemoteError("the work changed the ontology, which a shared world does not write to the "
                                  "server (it is loaded from the files): nothing was written; edit the ontology "
                                  "files and restart the server instead", kind="rejected", url=self.client.url)
            try:
                return out, self.push()
            except ConflictError as e:
                last = e
                if on_conflict is not None:
                    on_conflict(e)
            except RemoteError:
                self.discard()
                raise
        assert last is not None
        raise ConflictError(f"gave up after {attempts} attempt(s): each time another writer committed first "
                            f"(last: {last})", url=self.client.url, tx=last.tx, expected=last.expected,
                            found=last.found)

    def break_lock(self) -> list[Ticket]:
        """Remove every ticket of the commit lock (of clients that crashed); return them.

        Only for tickets no live client holds: see :func:`kb.lock.break_lock`.
        """
        return break_lock(self.client)

    def log(self) -> list[dict[str, object]]:
        """The server's transaction log, oldest first (id, version, client, counts)."""
        res = self.client.query(f"""SELECT ?t ?v ?c ?a ?r WHERE {{ GRAPH <{TX_GRAPH}> {{ ?t a {TRANSACTION} ;
            {VERSION} ?v ; <{CORE}client> ?c ; <{CORE}added> ?a ; <{CORE}removed> ?r }} }} ORDER BY ?v""")
        return [{"tx": t.value[len(WORLD) + 3:], "version": int(v.value), "client": c.value, "added": int(a.value),
                 "removed": int(r.value)} for t, v, c, a, r in res.rows]


def initialize(kb: "KnowledgeBase", client: SparqlClient) -> bool:
    """Put ``kb``'s ontology (one named graph per file) and its fingerprint on an empty server.

    Returns ``False`` (and changes nothing) when the server already holds a knowledge base.

    :raises RemoteError: kind ``mismatch`` if it holds one with another ontology.
    """
    res = client.query(f"SELECT ?fp WHERE {{ GRAPH <{TX_GRAPH}> {{ {STATE} {FINGERPRINT} ?fp }} }}")
    fp = ontology_fingerprint(kb)
    if res.rows:
        if res.rows[0][0].value != fp:
            raise RemoteError(f"the SPARQL server at {client.url} holds a knowledge base with another ontology "
                              f"(fingerprint {res.rows[0][0].value[:12]}, local {fp[:12]})", kind="mismatch",
                              url=client.url)
        return False
    client.add_quads(ontology_quads(kb))
    # the fingerprint last: a server is initialized only once its ontology is complete
    client.update(f"INSERT DATA {{ GRAPH <{TX_GRAPH}> {{ {STATE} {FINGERPRINT} {json.dumps(fp)} }} }}")
    return True


def state_quads(quads: Sequence[ox.Quad]) -> frozenset[ox.Quad]:
    """The quads of the world state among ``quads`` (for comparing a server's dataset with a replica)."""
    state = set(STATE_GRAPHS)
    return frozenset(q for q in quads if q.graph_name in state)
