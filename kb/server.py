"""The shared world's HTTP server: the process that owns the store answers SPARQL reads and applies commits.

Endpoints (one :class:`WorldServer` per process, loopback addresses only):

- ``GET|POST /query``: the SPARQL 1.1 Protocol's query operation (``query=`` in the URL or a
  form-encoded body, or an ``application/sparql-query`` body), results in the W3C formats the
  ``Accept`` header asks for (TSV, JSON, XML, CSV; N-Triples/Turtle for CONSTRUCT);
- ``GET /store``: the whole dataset as N-Quads (the graph store protocol's read);
- ``POST /commit``: one commit (``application/json``, :class:`kb.commits.CommitRequest`), applied by
  :meth:`kb.commits.WorldStore.commit`. There is no SPARQL ``/update``: a raw update would bypass the
  per-object versions; every write is a commit.

Access control, every request: the ``Host`` header must name the address served
(``127.0.0.1:PORT``, ``localhost:PORT``, ``[::1]:PORT``: a page of another site reached
through DNS rebinding sends its own name and is refused); an ``Origin`` header, if present,
must be that same origin (a page of another site cannot post a form here); a commit must be
``application/json`` (a form cannot send that) and carry ``Authorization: Bearer TOKEN``; with
``private`` reads need the token too. The token is a random secret kept in a file only its
owner may read (:func:`token_for`).

Why the standard library's :class:`http.server.ThreadingHTTPServer`: the server answers a few
robots on a loopback address; one thread per connection, HTTP/1.1 keep-alive, no parsing it
must get right beyond the request line, headers and a ``Content-Length`` body (the checks
above are ours either way). Reads run in parallel (pyoxigraph queries a snapshot each);
commits go one at a time through :class:`~kb.commits.WorldStore`'s mutex.
"""

from __future__ import annotations

import hmac
import json
import logging
import os
import secrets
import socket
import stat
import threading
import urllib.parse
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import TYPE_CHECKING, Callable

import pyoxigraph as ox

from .commits import CommitRequest, WorldStore, object_of
from .errors import RemoteError

if TYPE_CHECKING:
    from .knowledge import KnowledgeBase

__all__ = ["WorldServer", "commit_scene", "default_token_file", "open_store", "parse_bind", "token_for"]

log = logging.getLogger("pragmata.server")

_RESULTS = {"text/tab-separated-values": ox.QueryResultsFormat.TSV, "application/sparql-results+json":
            ox.QueryResultsFormat.JSON, "application/json": ox.QueryResultsFormat.JSON,
            "application/sparql-results+xml": ox.QueryResultsFormat.XML, "text/csv": ox.QueryResultsFormat.CSV}
_GRAPHS = {"application/n-triples": ox.RdfFormat.N_TRIPLES, "text/turtle": ox.RdfFormat.TURTLE}
#: largest request body accepted (a commit of a large world is a few MB)
MAX_BODY = 256 * 2**20
LOOPBACK = ("127.0.0.1", "localhost", "::1")


def parse_bind(text: str) -> tuple[str, int]:
    """``HOST:PORT`` of a loopback address as ``(host, port)``.

    :raises RemoteError: kind ``rejected`` for anything else (saying what is wrong).
    """
    host, sep, port = text.rpartition(":")
    host = host.strip("[]")
    if not sep or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise RemoteError(f"--bind {text}: give HOST:PORT with a port from 1 to 65535", kind="rejected")
    if host not in LOOPBACK:
        raise RemoteError(f"--bind {text}: only loopback addresses are served (127.0.0.1:PORT)", kind="rejected")
    return host, int(port)


def default_token_file(host: str, port: int) -> Path:
    """Where the server for ``host:port`` keeps its token unless told otherwise (per user)."""
    base = os.environ.get("XDG_RUNTIME_DIR") or str(Path.home() / ".cache")
    return Path(base) / "pragmata" / f"server-{host.strip('[]')}-{port}.token"


def token_for(path: Path, *, create: bool = False) -> str:
    """The token in ``path``; with ``create``, a new random one written there first if there is none.

    The file and its folder are made readable by their owner only (0600/0700); an existing file that
    others may read is refused.

    :raises RemoteError: kind ``unauthorized`` for a missing, empty or world-readable token file.
    """
    if create and not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        with os.fdopen(fd, "w") as f:
            f.write(secrets.token_urlsafe(32) + "\n")
    try:
        mode = path.stat().st_mode
        text = path.read_text(encoding="utf-8").strip()
    except OSError as e:
        raise RemoteError(f"cannot read the server's token file {path}: {e.strerror or e}", kind="unauthorized") from None
    if mode & (stat.S_IRWXG | stat.S_IRWXO):
        raise RemoteError(f"the token file {path} may be read by others (mode {stat.S_IMODE(mode):o}): "
                          f"chmod 600 {path}", kind="unauthorized")
    if not text:
        raise RemoteError(f"the token file {path} is empty", kind="unauthorized")
    return text


class _Handler(BaseHTTPRequestHandler):
    protocol_version = "HTTP/1.1"
    server: "_HTTP"

    def setup(self) -> None:
        super().setup()
        # an answer is written as headers, then body: without this, Nagle's algorithm holds the body
        # back until the client's delayed ACK of the headers (40 ms per request, measured)
        self.request.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)

    def log_message(self, format: str, *args: object) -> None:  # noqa: A002 - the stdlib's name
        log.debug("%s " + format, self.address_string(), *args)

    # answers ---------------------------------------------------------------------------
    def _answer(self, code: int, body: bytes, ctype: str = "text/plain; charset=utf-8") -> None:
        self.send_response(code)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def _refuse(self, code: int, kind: str, text: str) -> None:
        self._answer(code, json.dumps({"kind": kind, "error": text}).encode(), "application/json")

    def _allowed(self, *, write: bool) -> bool:
        """The Host, Origin and token checks (see the module docstring); refuses and returns False."""
        w = self.server.world
        if self.headers.get("Host", "") not in w.hosts:
            self._refuse(403, "host", f"Host {self.headers.get('Host', '')!r} is not this server's address")
            return False
        origin = self.headers.get("Origin")
        if origin is not None and origin not in w.origins:
            self._refuse(403, "origin", f"requests from the origin {origin!r} are refused")
            return False
        if write or w.private:
            given = self.headers.get("Authorization", "")
            if not hmac.compare_digest(given.encode(), f"Bearer {w.token}".encode()):
                self._refuse(401, "unauthorized", "this request needs the server's token (Authorization: Bearer)")
                return False
        return True

    def _body(self) -> bytes | None:
        try:
            n = int(self.headers.get("Content-Length", "0"))
        except ValueError:
            n = -1
        if not 0 <= n <= MAX_BODY:
            self._refuse(400, "rejected", "a request body needs a Content-Length up to 256 MB")
            return None
        data = self.rfile.read(n)
        if len(data) != n:  # the client went away in the middle of its request: nothing is done
            self.close_connection = True
            return None
        return data

    # routes ----------------------------------------------------------------------------
    def do_GET(self) -> None:  # noqa: N802 - the stdlib's name
        url = urllib.parse.urlsplit(self.path)
        if not self._allowed(write=False):
            return
        if url.path == "/query":
            self._query(urllib.parse.parse_qs(url.query).get("query", [""])[0])
        elif url.path == "/store":
            self._answer(200, self.server.world.store.store.dump(format=ox.RdfFormat.N_QUADS) or b"",
                         "application/n-quads")
        else:
            self._refuse(404, "rejected", f"no {url.path} here (/query, /store, /commit)")

    def do_POST(self) -> None:  # noqa: N802
        path = urllib.parse.urlsplit(self.path).path
        if not self._allowed(write=path != "/query"):
            return
        ctype = self.headers.get("Content-Type", "").split(";")[0].strip().lower()
        body = self._body()
        if body is None:
            return
        if path == "/query":
            if ctype == "application/x-www-form-urlencoded":
                self._query(urllib.parse.parse_qs(body.decode("utf-8", "replace")).get("query", [""])[0])
            elif ctype == "application/sparql-query":
                self._query(body.decode("utf-8", "replace"))
            else:
                self._refuse(415, "rejected", f"a query is form-encoded or application/sparql-query, not {ctype!r}")
        elif path == "/commit":
            if ctype != "application/json":
                self._refuse(415, "rejected", f"a commit is application/json, not {ctype!r}")
                return
            try:
                req = CommitRequest.from_json(body)
            except ValueError as e:
                self._refuse(400, "rejected", str(e))
                return
            code, answer = self.server.world.store.commit(req)
            self._answer(code, json.dumps(answer).encode(), "application/json")
        else:
            self._refuse(404, "rejected", f"no {path} here (/query, /store, /commit)")

    def _query(self, text: str) -> None:
        accept = [a.split(";")[0].strip() for a in self.headers.get("Accept", "").split(",")]
        try:
            res = self.server.world.store.store.query(text)
        except SyntaxError as e:
            self._answer(400, f"query rejected: {e}".encode())
            return
        if isinstance(res, ox.QueryTriples):
            ctype = next((a for a in accept if a in _GRAPHS), "application/n-triples")
            self._answer(200, res.serialize(format=_GRAPHS[ctype]) or b"", ctype)
            return
        ctype = next((a for a in accept if a in _RESULTS), "application/sparql-results+json")
        self._answer(200, res.serialize(format=_RESULTS[ctype]) or b"", ctype)


class _HTTP(ThreadingHTTPServer):
    daemon_threads = True
    world: "WorldServer"


class _HTTP6(_HTTP):
    address_family = socket.AF_INET6


class WorldServer:
    """The HTTP server of one :class:`~kb.commits.WorldStore` (see the module docstring).

    :param store: the world's store (this process is its only writer).
    :param bind: ``HOST:PORT`` on a loopback address.
    :param token: the secret commits (and, with ``private``, reads) must carry.
    """

    def __init__(self, store: WorldStore, bind: str, *, token: str, private: bool = False) -> None:
        host, port = parse_bind(bind)
        self.store = store
        self.token = token
        self.private = private
        try:
            self.http = (_HTTP6 if host == "::1" else _HTTP)((host, port), _Handler)
        except OSError as e:
            raise RemoteError(f"cannot serve at {bind}: {e.strerror or e}", kind="unreachable") from None
        self.http.world = self
        self.port = int(self.http.server_address[1])
        names = ("[::1]", "localhost") if host == "::1" else (host, "127.0.0.1", "localhost")
        #: the Host headers accepted (the names of this address), and the origins
        self.hosts = frozenset(f"{n}:{self.port}" for n in names)
        self.origins = frozenset(f"http://{h}" for h in self.hosts)
        shown = f"[{host}]" if ":" in host else host
        self.url = f"http://{shown}:{self.port}"

    def serve_forever(self) -> None:
        """Answer requests until :meth:`close` (from another thread or a signal handler)."""
        self.http.serve_forever(poll_interval=0.2)

    def start(self) -> "WorldServer":
        """Answer requests in a background thread."""
        threading.Thread(target=self.serve_forever, name="pragmata-server", daemon=True).start()
        return self

    def close(self) -> None:
        self.http.shutdown()
        self.http.server_close()



def open_store(kb: "KnowledgeBase", location: Path | None, *, fault: Callable[[str], None] | None = None
               ) -> tuple[WorldStore, bool]:
    """The world store in the folder ``location`` (``None``: in memory) with ``kb``'s ontology in it.

    Returns ``(store, fresh)``: ``fresh`` if the ontology was put in now.

    :raises RemoteError: kind ``rejected`` for a location that is a file or cannot be opened (e.g. in use
        by another server), ``mismatch`` for a database made with another ontology.
    """
    from .remote import ontology_fingerprint

    if location is None:
        raw = ox.Store()
    else:
        if location.exists() and not location.is_dir():
            raise RemoteError(f"--location {location} is a file, not a folder: give the database's folder "
                              f"(it is made if missing)", kind="rejected")
        try:
            location.mkdir(parents=True, exist_ok=True)
            raw = ox.Store(str(location))
        except OSError as e:
            raise RemoteError(f"cannot open the database at {location}: {e} (is another server using it?)",
                              kind="rejected") from None
    store = WorldStore(raw, fault=fault)
    return store, store.initialize(kb, ontology_fingerprint(kb))


def commit_scene(store: WorldStore, kb: "KnowledgeBase", scene: Path, *, robot: str | None = None) -> int:
    """Load a scene file's world into an empty world store, as one commit; returns its version.

    :raises RemoteError: kind ``rejected`` if the store's world is not empty.
    :raises SceneError: for a bad scene file (nothing is written).
    """
    from .scene import load_scene

    if not store.world_is_empty():
        raise RemoteError(f"the database's world is not empty (version {store.version}); a scene is loaded "
                          f"only into an empty world", kind="rejected")
    load_scene(kb, scene, robot=robot)
    quads = tuple(kb.world.snapshot().quads)
    touched = frozenset(object_of(q) for q in quads)
    code, answer = store.commit(CommitRequest(secrets.token_hex(16), "pragmata serve", {k: 0 for k in touched},
                                              (), quads, touched))
    assert code == 200, answer
    return int(answer["version"])
