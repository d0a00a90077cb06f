"""The knowledge base on a shared-world server: a SPARQL 1.1 protocol client and a replica with atomic commits.

Design (see ``docs/server.md``):

- **The same kb API over two stores.** A :class:`~kb.knowledge.KnowledgeBase`
  always answers from its embedded pyoxigraph store. With a server, that store
  is a *local replica*: :meth:`SharedWorld.pull` reads the world state (the
  default graph and the state graphs of :data:`kb.world.STATE_GRAPHS`), the
  world's version and every object's version in **one** SPARQL SELECT;
  planning and grounding work on the replica, and :meth:`SharedWorld.push`
  sends everything that changed since the pull as **one** commit request,
  which the server applies as a compare-and-set under its own mutex
  (:mod:`kb.commits`). No client holds anything on the server: a client that
  dies at any point of a commit leaves nothing behind.
- **The ontology is loaded locally from its files** (as without a server: fast,
  and errors keep their file and line); the server holds a copy in one named
  graph per file, and a fingerprint of the files' contents. A client whose
  ontology differs from the server's is refused (:class:`~kb.errors.RemoteError`
  kind ``mismatch``): two robots never plan from different class knowledge.
- **Per-object versions.** A commit's basis is the version, as read, of every
  object whose statements it changes in the world graph, and of every world
  instance the added statements name (what an object is put on):
  runs on different objects do not conflict; a change to an object someone
  else changed since the read is refused (:class:`~kb.errors.ConflictError`,
  nothing written) and :meth:`SharedWorld.transact` reads again and redoes the
  work. What a commit adds to records (failure facts, experience) is merged,
  never a conflict.
- **Idempotent commits.** A commit carries a key (its transaction id). When its
  response is lost (the connection breaks, the server stops answering), the
  client sends the same commit again (:attr:`SharedWorld.resends` times): the
  server applies a key at most once and answers the recorded outcome to a
  repeat, so the commit is applied exactly once or not at all.
- **Failures are errors, never silent results.** A refused connection, a
  time-out (the transport's safety net), a missing token, an answer that does
  not parse: each raises :class:`~kb.errors.RemoteError` with its ``kind``.

Why :mod:`http.client` (the standard library) rather than ``requests``: three
kinds of request (POST a query, POST a commit, GET the dataset) on one
kept-alive connection, nothing worth a dependency; results are parsed by
pyoxigraph's own W3C result parser (:func:`pyoxigraph.parse_query_results`,
TSV: the fastest of its formats here).
"""

from __future__ import annotations

import hashlib
import http.client
import json
import socket
import urllib.parse
import uuid
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, Sequence, TypeVar

import pyoxigraph as ox

from .commits import FINGERPRINT, STATE, TRANSACTION, TX_GRAPH, VERSION, VERSIONS_GRAPH, CommitRequest, object_of
from .errors import ConflictError, QueryError, RemoteError
from .namespaces import CORE, PREFIXES, WORLD
from .store import QueryResult
from .world import STATE_GRAPHS, Snapshot
from .worldnodes import owner

if TYPE_CHECKING:
    from .knowledge import KnowledgeBase

__all__ = ["Commit", "Endpoint", "SharedWorld", "SparqlClient", "TX_GRAPH", "ontology_fingerprint",
           "ontology_quads", "state_quads"]

#: the graphs of records (failure facts, experience): what a commit adds there merges
_RECORD_GRAPHS = frozenset(g for g in STATE_GRAPHS if isinstance(g, ox.NamedNode))
_RESULTS = "text/tab-separated-values"  # parses fastest (W3C SPARQL 1.1 TSV results)
#: the steps of a request, as the fault-injection hook :attr:`SparqlClient.fault` sees them
STEPS = ("connect", "half_sent", "sent", "answered")

T = TypeVar("T")


@dataclass(frozen=True)
class Endpoint:
    """Where a shared-world server answers queries, commits and the dataset read."""

    query: str
    commit: str
    store: str

    @classmethod
    def from_url(cls, url: str) -> "Endpoint":
        """The layout under a base URL: ``/query``, ``/commit``, ``/store``.

        :raises RemoteError: kind ``rejected`` for a URL that is not ``http://HOST:PORT``.
        """
        try:
            parts = urllib.parse.urlsplit(url)
            port = parts.port
        except ValueError as e:  # an unclosed IPv6 bracket, a port out of range
            raise RemoteError(f"knowledge base URL {url!r} must look like http://HOST:PORT ({e})", kind="rejected",
                              url=url) from None
        if parts.scheme not in ("http", "https") or not parts.hostname:
            raise RemoteError(f"knowledge base URL {url!r} must look like http://HOST:PORT", kind="rejected",
                              url=url)
        del port
        base = url.rstrip("/")
        return cls(base + "/query", base + "/commit", base + "/store")

    @property
    def base(self) -> str:
        """The URL without the endpoint path (for messages)."""
        return self.query.rsplit("/", 1)[0]


class SparqlClient:
    """A SPARQL 1.1 protocol client (query, dataset read) and the commit request, with errors as data.

    :param url: the server's base URL or an :class:`Endpoint`.
    :param timeout: seconds one request may take before it is abandoned and reported
        (a safety net against a hung server, never a result).
    :param token: the server's token (``Authorization: Bearer``): needed for commits, and for reads
        on a private server.
    """

    def __init__(self, url: str | Endpoint, *, timeout: float = 30.0, token: str | None = None) -> None:
        self.endpoint = url if isinstance(url, Endpoint) else Endpoint.from_url(url)
        self.timeout = float(timeout)
        self.token = token
        #: requests sent so far (the benchmark counts round trips with it)
        self.requests = 0
        #: a fault-injection hook: called with each step of :data:`STEPS` of every request (tests kill
        #: the process or cut the connection there)
        self.fault: Callable[[str], None] | None = None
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

    def _step(self, name: str) -> None:
        if self.fault is not None:
            self.fault(name)

    def _send(self, url: str, *, data: bytes | None = None, headers: dict[str, str] | None = None,
              method: str = "GET", what: str = "request", answers: tuple[int, ...] = ()) -> tuple[int, bytes]:
        parts = urllib.parse.urlsplit(url)
        target = parts.path + (f"?{parts.query}" if parts.query else "")
        heads = dict(headers or {})
        if self.token is not None:
            heads["Authorization"] = f"Bearer {self.token}"
        body = data or b""
        for retry in (False, True):
            conn = self._connection()
            reused = self._reused
            self.requests += 1
            try:
                self._step("connect")
                if conn.sock is None:  # a new connection: no Nagle delay between headers and a large body
                    conn.connect()
                    if isinstance(conn.sock, socket.socket):
                        conn.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                conn.putrequest(method, target)
                for k, v in heads.items():
                    conn.putheader(k, v)
                if data is not None:
                    conn.putheader("Content-Length", str(len(body)))
                conn.endheaders(body[:len(body) // 2] if data is not None else None)
                self._step("half_sent")
                if data is not None:
                    conn.send(body[len(body) // 2:])
                self._step("sent")
                resp = conn.getresponse()
                raw = resp.read()
                self._step("answered")
            except (TimeoutError, socket.timeout):
                self.close()
                raise RemoteError(f"the server at {self.url} did not answer the {what} within "
                                  f"{self.timeout:g} s (time-out)", kind="timeout", url=url) from None
            except (http.client.HTTPException, ConnectionError, OSError) as e:
                self.close()
                # a kept-alive connection the server has closed meanwhile: once more on a new one (safe for
                # every request here: queries read, and a commit is idempotent by its key)
                if reused and not retry and isinstance(e, (http.client.RemoteDisconnected, BrokenPipeError,
                                                           ConnectionResetError)):
                    continue
                reason = getattr(e, "strerror", None) or str(e) or type(e).__name__
                raise RemoteError(f"cannot reach the server at {self.url} ({what}): {reason}",
                                  kind="unreachable", url=url) from None
            self._reused = True
            if resp.will_close:
                self.close()
            if resp.status >= 400 and resp.status not in answers:
                raise self._http_error(resp.status, raw.decode("utf-8", "replace").strip(), what)
            return resp.status, raw
        raise AssertionError("unreachable")  # pragma: no cover - the loop returns or raises

    def _http_error(self, code: int, body: str, what: str) -> RemoteError | QueryError:
        try:
            said = json.loads(body)
        except json.JSONDecodeError:
            said = None
        kind, text = (said.get("kind", ""), said.get("error", "")) if isinstance(said, dict) else ("", "")
        text = text or (body.splitlines()[0] if body else "")
        if code == 401:
            return RemoteError(f"the server at {self.url} refused the {what}: it needs the server's token (give "
                               f"it with PRAGMATA_KB_TOKEN, or keep the token file 'pragmata serve' wrote)",
                               kind="unauthorized", url=self.url)
        if code == 403:
            return RemoteError(f"the server at {self.url} refused the {what}: {text}", kind="forbidden",
                               url=self.url)
        if code == 400 and what.startswith("query"):
            return QueryError(f"the SPARQL server at {self.url} rejected the {what}: {text}")
        return RemoteError(f"the server at {self.url} answered the {what} with HTTP {code}"
                           f"{': ' + text if text else ''}", kind="rejected" if kind in ("", "rejected") else kind,
                           url=self.url)

    # SPARQL protocol -----------------------------------------------------------------
    def query(self, text: str) -> QueryResult:
        """Run a SELECT or ASK on the server (the project's prefixes are bound).

        :raises QueryError: if the server rejects the query; :class:`RemoteError` for transport failures.
        """
        data = urllib.parse.urlencode({"query": _prologue(text) + text}).encode()
        _, raw = self._send(self.endpoint.query, data=data, method="POST", what="query",
                            headers={"Content-Type": "application/x-www-form-urlencoded", "Accept": _RESULTS})
        try:
            res = ox.parse_query_results(raw, format=ox.QueryResultsFormat.TSV)
        except (SyntaxError, ValueError) as e:
            raise RemoteError(f"the server at {self.url} sent results that do not parse: {e}",
                              kind="protocol", url=self.url) from None
        if isinstance(res, ox.QueryBoolean):
            return QueryResult("ask", boolean=bool(res))
        variables = tuple(v.value for v in res.variables)
        n = range(len(variables))
        return QueryResult("select", variables=variables, rows=tuple(tuple(s[i] for i in n) for s in res))

    def commit(self, req: CommitRequest) -> tuple[int, dict[str, object]]:
        """Send one commit; ``(200 or 409, the server's answer)`` (see :meth:`kb.commits.WorldStore.commit`).

        :raises RemoteError: for transport failures (kind ``unreachable``, ``timeout``: the outcome is
            unknown, sending the same request again is safe), a missing token (``unauthorized``).
        """
        code, raw = self._send(self.endpoint.commit, data=req.to_json(), method="POST", what="commit",
                               headers={"Content-Type": "application/json"}, answers=(409,))
        try:
            answer = json.loads(raw)
            assert isinstance(answer, dict) and answer.get("tx") == req.tx
        except (json.JSONDecodeError, AssertionError):
            raise RemoteError(f"the server at {self.url} answered the commit with something else: {raw[:200]!r}",
                              kind="protocol", url=self.url, tx=req.tx) from None
        return code, answer

    def dataset(self) -> list[ox.Quad]:
        """Every quad on the server (graph store GET of the whole dataset)."""
        _, raw = self._send(self.endpoint.store, headers={"Accept": "application/n-quads"}, what="dataset read")
        try:
            return list(ox.parse(raw, format=ox.RdfFormat.N_QUADS))
        except SyntaxError as e:
            raise RemoteError(f"the server at {self.url} sent a dataset that does not parse: {e}",
                              kind="protocol", url=self.url) from None

    def ping(self) -> bool:
        """Whether a server answers at the URL (an ASK; transport errors mean no)."""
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
    """A committed write: its transaction id, the version it made, and what it changed.

    :param replayed: the server had applied this commit before (its first response was lost).
    """

    tx: str
    version: int
    added: tuple[ox.Quad, ...]
    removed: tuple[ox.Quad, ...]
    replayed: bool = False


class SharedWorld:
    """``kb``'s world state kept on a shared-world server; ``kb``'s store is the local replica.

    :param kb: the knowledge base (ontology loaded locally).
    :param client: the server.
    :param name: who writes (recorded with every transaction).
    :param resends: how often a commit whose response was lost is sent again (same key: applied once).
    :raises RemoteError: kind ``not_initialized`` if the server holds no pragmata knowledge base,
        ``mismatch`` if its ontology differs from ``kb``'s (checked at every pull).
    """

    def __init__(self, kb: "KnowledgeBase", client: SparqlClient, *, name: str = "pragmata", resends: int = 3) -> None:
        self.kb = kb
        self.client = client
        self.name = name
        self.resends = resends
        self.fingerprint = ontology_fingerprint(kb)
        #: the world's version when the replica was read (``None`` before the first pull)
        self.version: int | None = None
        #: every object's version as read (``0``: never written)
        self.versions: dict[str, int] = {}
        self._base: frozenset[ox.Quad] = frozenset()
        #: the writes this object committed, in order
        self.commits: list[Commit] = []
        #: the last commit whose response was lost through every resend (see :meth:`resend`)
        self.unanswered: CommitRequest | None = None

    # reading ---------------------------------------------------------------------------
    def pull(self) -> int:
        """Replace the replica's world state by the server's, in one query; return its version."""
        graphs = " ".join(str(g) for g in STATE_GRAPHS if isinstance(g, ox.NamedNode))
        res = self.client.query(f"""SELECT ?g ?s ?p ?o ?v ?fp ?k ?kv WHERE {{
            {{ GRAPH <{TX_GRAPH}> {{ OPTIONAL {{ {STATE} {VERSION} ?v }} OPTIONAL {{ {STATE} {FINGERPRINT} ?fp }} }} }}
            UNION {{ GRAPH <{VERSIONS_GRAPH}> {{ ?k {VERSION} ?kv }} }}
            UNION {{ ?s ?p ?o }}
            UNION {{ VALUES ?g {{ {graphs} }} GRAPH ?g {{ ?s ?p ?o }} }} }}""")
        version: int | None = None
        fp: str | None = None
        quads = []
        versions: dict[str, int] = {}
        default = ox.DefaultGraph()
        for g, s, p, o, v, f, k, kv in res.rows:
            if k is not None:
                versions[k.value] = int(kv.value)
            elif s is None:
                version = int(v.value) if v is not None else version
                fp = f.value if f is not None else fp
            else:
                quads.append(ox.Quad(s, p, o, g if g is not None else default))
        if fp is None:
            raise RemoteError(f"the server at {self.client.url} holds no pragmata knowledge base "
                              f"(start one with 'pragmata serve')", kind="not_initialized", url=self.client.url)
        if fp != self.fingerprint:
            raise RemoteError(f"the server at {self.client.url} was started with another ontology "
                              f"(fingerprint {fp[:12]}, local {self.fingerprint[:12]}): load the same "
                              f"ontology folders as 'pragmata serve' did", kind="mismatch", url=self.client.url)
        self.kb.world.restore(Snapshot(tuple(quads)))
        self._base = frozenset(quads)
        self.versions = versions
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

    def basis(self, removed: Sequence[ox.Quad], added: Sequence[ox.Quad]) -> tuple[dict[str, int], frozenset[str]]:
        """The objects a change depends on, with their versions as read, and every object it touches.

        Depends on: the subject of every statement removed, and of every statement added to the world
        graph, and every world instance an added world statement names as its object (what an object
        is put on takes room there; leaving a support only frees room, so the support it leaves is
        not part of the basis). Statements added to records only merge: touched, not checked.
        """
        instances = {q.subject for q in (*self._base, *added) if isinstance(q.graph_name, ox.DefaultGraph)}
        checked: set[str] = set()
        touched: set[str] = set()
        for q in removed:
            checked.add(object_of(q))
        for q in added:
            (touched if q.graph_name in _RECORD_GRAPHS else checked).add(object_of(q))
        for q in added:
            if isinstance(q.graph_name, ox.DefaultGraph) and isinstance(q.object, ox.NamedNode) and q.object in instances:
                checked.add(owner(q.object.value))
        return {k: self.versions.get(k, 0) for k in sorted(checked)}, frozenset(touched | checked)

    def push(self) -> Commit | None:
        """Send the replica's changes as one commit (see the module docstring); ``None`` if nothing changed.

        :raises ConflictError: if an object of the basis changed since the read (nothing was written;
            :attr:`ConflictError.conflicts` names them).
        :raises RemoteError: if the server cannot be reached or refuses; kind ``timeout`` or
            ``unreachable`` after :attr:`resends` tries: whether it committed is unknown,
            :attr:`RemoteError.tx` names it for :meth:`committed`, and sending it again is safe.
        """
        if self.version is None:
            raise RemoteError("push before pull: read the shared world first", kind="rejected", url=self.client.url)
        removed, added = self.changes()
        if not removed and not added:
            return None
        basis, touched = self.basis(removed, added)
        req = CommitRequest(uuid.uuid4().hex, self.name, basis, tuple(removed), tuple(added), touched)
        return self._done(req, *self.send(req))

    def resend(self) -> Commit | None:
        """Send the commit whose response was lost (:attr:`unanswered`) again, with the same key.

        Returns its commit (``replayed`` if the server had applied it before), ``None`` if there is none.

        :raises ConflictError: if it was not applied and its basis changed meanwhile.
        """
        req = self.unanswered
        if req is None:
            return None
        return self._done(req, *self.send(req))

    def _done(self, req: CommitRequest, code: int, answer: dict[str, object]) -> Commit:
        self.unanswered = None
        removed, added, touched = req.removed, req.added, req.touched
        if code == 409:
            conflicts = tuple((str(k), int(e), int(f)) for k, e, f in answer.get("conflicts", []))  # type: ignore
            names = ", ".join(f"{_short(k)} (read at version {e}, now {f})" for k, e, f in conflicts)
            raise ConflictError(f"the shared world changed since it was read: {names}; nothing was written; read "
                                f"it again and redo the work", url=self.client.url, tx=req.tx, conflicts=conflicts,
                                expected=self.version or 0, found=int(answer.get("version", 0)))  # type: ignore
        version = int(answer["version"])  # type: ignore[call-overload]
        commit = Commit(req.tx, version, tuple(added), tuple(removed), bool(answer.get("replayed")))
        self.commits.append(commit)
        self._base = (self._base - set(removed)) | set(added)
        for k in touched:
            self.versions[k] = version
        if self.version is not None and version == self.version + 1:  # nobody else committed in between: the replica is the server's world
            self.version = version
        return commit

    def send(self, req: CommitRequest) -> tuple[int, dict[str, object]]:
        """Send ``req``, again (the same key) up to :attr:`resends` times while its response is lost."""
        for left in range(self.resends, -1, -1):
            try:
                return self.client.commit(req)
            except RemoteError as e:
                if e.kind not in ("timeout", "unreachable"):
                    raise
                if left == 0:
                    self.unanswered = req
                    raise RemoteError(f"{e}; whether transaction {req.tx} committed is unknown (ask "
                                      f"SharedWorld.committed('{req.tx}') once the server answers; sending it "
                                      f"again is safe: it is applied at most once)", kind=e.kind, url=e.url,
                                      tx=req.tx) from None
        raise AssertionError("unreachable")  # pragma: no cover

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

        :raises ConflictError: when every attempt met a changed object (naming how many were made).
        :raises RemoteError: for transport failures (nothing was written, except after a lost
            response to the commit itself: see :meth:`push`).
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
        raise ConflictError(f"gave up after {attempts} attempt(s): each time another writer changed an object "
                            f"first (last: {last})", url=self.client.url, tx=last.tx, expected=last.expected,
                            found=last.found, conflicts=last.conflicts)

    def log(self) -> list[dict[str, object]]:
        """The server's transaction log, oldest first (id, version, client, counts)."""
        res = self.client.query(f"""SELECT ?t ?v ?c ?a ?r WHERE {{ GRAPH <{TX_GRAPH}> {{ ?t a {TRANSACTION} ;
            {VERSION} ?v ; <{CORE}client> ?c ; <{CORE}added> ?a ; <{CORE}removed> ?r }} }} ORDER BY ?v""")
        return [{"tx": t.value[len(WORLD) + 3:], "version": int(v.value), "client": c.value, "added": int(a.value),
                 "removed": int(r.value)} for t, v, c, a, r in res.rows]


def _short(iri: str) -> str:
    return iri[len(WORLD):] if iri.startswith(WORLD) else iri


def state_quads(quads: Sequence[ox.Quad]) -> frozenset[ox.Quad]:
    """The quads of the world state among ``quads`` (for comparing a server's dataset with a replica)."""
    state = set(STATE_GRAPHS)
    return frozenset(q for q in quads if q.graph_name in state)
