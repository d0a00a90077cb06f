"""The shared world's store on the server: atomic compare-and-set commits with per-object versions.

The serving process (``pragmata serve``) is the only writer of its pyoxigraph
store. :class:`WorldStore` applies every commit under one mutex as one store
update (pyoxigraph applies an update in one storage transaction: all of it or
nothing, also if the process dies in the middle), so nothing a client holds
or does can leave the world half-written or locked.

A commit (:class:`CommitRequest`) carries

- ``tx``: an idempotency key chosen by the client. The log keeps every
  committed key; a commit whose key is in the log is not applied again, its
  recorded outcome is answered instead. So a commit whose response was lost
  can be sent again safely: it is applied exactly once, or (a conflict) not at all.
- ``removed`` / ``added``: the statements of the world state it changes.
- ``basis``: the version of each object it depends on, as the client read it.
  Every statement of the world state belongs to one *object*, its subject
  or the instance that owns its subject (:func:`object_of`: the pose node
  ``w:stone.pose`` belongs to ``w:stone``). The store keeps, per object, the number of the last
  commit that touched it (graph :data:`VERSIONS_GRAPH`; ``0`` = never). A
  commit applies only if every object of its basis is still at the version
  read; then every object it touches gets the commit's number. Runs that
  change different objects do not conflict; a change to an object someone
  else changed since it was read is refused (HTTP 409, nothing written).
- records (failure facts, experience: the graphs of
  :data:`kb.world.STATE_GRAPHS` other than the default one) only grow: the
  client leaves statements it *adds* to records out of the basis, so identical
  records from concurrent runs merge into one node (set union) with the
  evidence of each.
"""

from __future__ import annotations

import json
import threading
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Iterable, Mapping

import pyoxigraph as ox

from .errors import RemoteError
from .namespaces import CORE, WORLD
from .world import STATE_GRAPHS
from .worldnodes import owner

if TYPE_CHECKING:
    from .knowledge import KnowledgeBase

__all__ = ["CommitRequest", "TX_GRAPH", "VERSIONS_GRAPH", "WorldStore", "object_of", "quad_text", "term_value"]

#: named graph of the world's commit count, the ontology's fingerprint and the log of commits
TX_GRAPH = WORLD + "transactions"
#: named graph of the per-object versions: ``<object> pc:version N``
VERSIONS_GRAPH = WORLD + "versions"
STATE = ox.NamedNode(WORLD + "state")
VERSION = ox.NamedNode(CORE + "version")
FINGERPRINT = ox.NamedNode(CORE + "ontologyFingerprint")
TRANSACTION = ox.NamedNode(CORE + "Transaction")
_TX, _VERSIONS = ox.NamedNode(TX_GRAPH), ox.NamedNode(VERSIONS_GRAPH)
_STATE_GRAPHS = frozenset(STATE_GRAPHS)


def term_value(term: object) -> str:
    """The IRI, blank node id or lexical value of a term (a quoted triple: its N-Triples text)."""
    return term.value if isinstance(term, (ox.NamedNode, ox.BlankNode, ox.Literal)) else str(term)


def object_of(quad: ox.Quad) -> str:
    """The object a statement of the world state belongs to: its subject's IRI, or the instance that owns
    the subject (``w:stone`` for ``w:stone.pose``, :func:`kb.worldnodes.owner`): a pose is part of its object."""
    return owner(term_value(quad.subject))


def quad_text(quads: Iterable[ox.Quad]) -> str:
    """Quads as N-Quads text (what a commit request carries)."""
    return (ox.serialize(list(quads), format=ox.RdfFormat.N_QUADS) or b"").decode("utf-8")


def _nt(term: object) -> str:
    if isinstance(term, ox.BlankNode):
        raise RemoteError(f"cannot write the blank node {term} to a shared world (name it)", kind="rejected")
    return str(term)


def _block(quads: Iterable[ox.Quad]) -> str:
    """Quads as the body of ``INSERT DATA``/``DELETE DATA``: default-graph triples, then ``GRAPH`` blocks."""
    by_graph: dict[str, list[str]] = {}
    for q in quads:
        g = "" if isinstance(q.graph_name, ox.DefaultGraph) else str(q.graph_name)
        by_graph.setdefault(g, []).append(f"{_nt(q.subject)} {_nt(q.predicate)} {_nt(q.object)} .")
    parts = by_graph.pop("", [])
    parts += [f"GRAPH {g} {{ {' '.join(lines)} }}" for g, lines in sorted(by_graph.items())]
    return "\n".join(parts)


@dataclass(frozen=True)
class CommitRequest:
    """One commit as the client sends it (JSON): see the module docstring."""

    tx: str
    client: str
    basis: Mapping[str, int]
    removed: tuple[ox.Quad, ...]
    added: tuple[ox.Quad, ...]
    touched: frozenset[str] = field(default_factory=frozenset)

    def to_json(self) -> bytes:
        return json.dumps({"tx": self.tx, "client": self.client, "basis": dict(self.basis),
                           "touched": sorted(self.touched), "removed": quad_text(self.removed),
                           "added": quad_text(self.added)}).encode("utf-8")

    @classmethod
    def from_json(cls, raw: bytes) -> "CommitRequest":
        """:raises ValueError: for a body that is not a well-formed commit (naming what is wrong)."""
        try:
            data = json.loads(raw)
        except (UnicodeDecodeError, json.JSONDecodeError) as e:
            raise ValueError(f"the commit is not JSON: {e}") from None
        if not isinstance(data, dict):
            raise ValueError("the commit is not a JSON object")
        tx, client, basis = data.get("tx"), data.get("client", ""), data.get("basis", {})
        if not isinstance(tx, str) or not tx.isalnum() or not 8 <= len(tx) <= 64:
            raise ValueError(f"the commit's tx must be 8 to 64 letters or digits, not {tx!r}")
        if not isinstance(basis, dict) or not all(isinstance(k, str) and type(v) is int and v >= 0
                                                  for k, v in basis.items()):
            raise ValueError("the commit's basis must map object IRIs to versions (whole numbers >= 0)")
        touched = data.get("touched", [])
        if not isinstance(touched, list) or not all(isinstance(k, str) for k in touched):
            raise ValueError("the commit's touched must be a list of object IRIs")
        quads = {}
        for name in ("removed", "added"):
            text = data.get(name, "")
            if not isinstance(text, str):
                raise ValueError(f"the commit's {name} must be N-Quads text")
            try:
                qs = tuple(ox.parse(text.encode("utf-8"), format=ox.RdfFormat.N_QUADS))
            except SyntaxError as e:
                raise ValueError(f"the commit's {name} statements do not parse: {e}") from None
            for q in qs:
                if q.graph_name not in _STATE_GRAPHS:
                    raise ValueError(f"the commit writes {q.graph_name}, which is not part of the world state")
                if any(isinstance(t, ox.BlankNode) for t in (q.subject, q.object)):
                    raise ValueError(f"the commit holds a blank node ({q}): name it")
            quads[name] = qs
        return cls(tx, str(client), dict(basis), quads["removed"], quads["added"],
                   frozenset(touched) | set(basis))


class WorldStore:
    """The serving process's store of the shared world: reads at any time, commits one at a time.

    :param store: a pyoxigraph store (on disk, or in memory) that this object alone writes.
    :param fault: called with ``"commit"`` inside the mutex before a commit is applied (a
        fault-injection hook for tests: e.g. stop the process there).
    """

    def __init__(self, store: ox.Store, *, fault: Callable[[str], None] | None = None) -> None:
        self.store = store
        self.fault = fault
        self._mutex = threading.Lock()
        self.version = 0
        self.versions: dict[str, int] = {}
        self.log: dict[str, int] = {}
        for q in store.quads_for_pattern(None, VERSION, None, _TX):
            if q.subject == STATE:
                self.version = int(term_value(q.object))
            else:
                self.log[term_value(q.subject)[len(WORLD) + 3:]] = int(term_value(q.object))
        for q in store.quads_for_pattern(None, VERSION, None, _VERSIONS):
            self.versions[term_value(q.subject)] = int(term_value(q.object))

    def fingerprint(self) -> str | None:
        """The fingerprint of the ontology the store holds (``None``: none yet)."""
        found = list(self.store.quads_for_pattern(STATE, FINGERPRINT, None, _TX))
        return term_value(found[0].object) if found else None

    def initialize(self, kb: "KnowledgeBase", fingerprint: str) -> bool:
        """Put ``kb``'s ontology and its fingerprint into an empty store; ``False`` if it holds it already.

        :raises RemoteError: kind ``mismatch`` if the store holds another ontology.
        """
        found = self.fingerprint()
        if found is not None:
            if found != fingerprint:
                raise RemoteError(f"the database holds a knowledge base with another ontology (fingerprint "
                                  f"{found[:12]}, local {fingerprint[:12]}): serve it with the ontology it was "
                                  f"made with, or use a new --location", kind="mismatch")
            return False
        state = set(STATE_GRAPHS)
        quads = [q for q in kb.store.quads() if q.graph_name not in state]
        self.store.extend([*quads, ox.Quad(STATE, FINGERPRINT, ox.Literal(fingerprint), _TX)])  # one transaction
        return True

    def world_is_empty(self) -> bool:
        return next(iter(self.store.quads_for_pattern(None, None, None, ox.DefaultGraph())), None) is None

    def commit(self, req: CommitRequest) -> tuple[int, dict[str, Any]]:
        """Apply ``req`` as one compare-and-set; ``(HTTP status, answer)``.

        200 ``{"version": N, "replayed": bool}`` (``replayed``: the key was committed before, nothing
        was applied now); 409 ``{"conflicts": [[object, expected, found], ...]}`` (nothing written).
        """
        with self._mutex:
            if req.tx in self.log:
                return 200, {"tx": req.tx, "version": self.log[req.tx], "replayed": True}
            stale = [[k, v, self.versions.get(k, 0)] for k, v in sorted(req.basis.items())
                     if self.versions.get(k, 0) != v]
            if stale:
                return 409, {"tx": req.tx, "conflicts": stale, "version": self.version}
            if self.fault is not None:
                self.fault("commit")
            new = self.version + 1
            node = ox.NamedNode(f"{WORLD}tx_{req.tx}")
            removed = [q for q in req.removed if q in self.store]  # DELETE DATA of absent quads is a no-op anyway
            drop = [ox.Quad(STATE, VERSION, ox.Literal(str(self.version), datatype=_INT), _TX)] if self.version else []
            put = [ox.Quad(STATE, VERSION, ox.Literal(str(new), datatype=_INT), _TX),
                   ox.Quad(node, ox.NamedNode(_RDF_TYPE), TRANSACTION, _TX),
                   ox.Quad(node, VERSION, ox.Literal(str(new), datatype=_INT), _TX),
                   ox.Quad(node, ox.NamedNode(CORE + "client"), ox.Literal(req.client), _TX),
                   ox.Quad(node, ox.NamedNode(CORE + "added"), ox.Literal(str(len(req.added)), datatype=_INT), _TX),
                   ox.Quad(node, ox.NamedNode(CORE + "removed"), ox.Literal(str(len(req.removed)), datatype=_INT),
                           _TX)]
            for k in sorted(req.touched):
                if k in self.versions:
                    drop.append(ox.Quad(ox.NamedNode(k), VERSION, ox.Literal(str(self.versions[k]), datatype=_INT),
                                        _VERSIONS))
                put.append(ox.Quad(ox.NamedNode(k), VERSION, ox.Literal(str(new), datatype=_INT), _VERSIONS))
            text = f"DELETE DATA {{\n{_block([*drop, *removed])}\n}} ;\nINSERT DATA {{\n{_block([*put, *req.added])}\n}}"
            self.store.update(text)  # one transaction: all of it or nothing
            self.version = new
            self.log[req.tx] = new
            for k in req.touched:
                self.versions[k] = new
            return 200, {"tx": req.tx, "version": new, "replayed": False}


_INT = ox.NamedNode("http://www.w3.org/2001/XMLSchema#integer")
_RDF_TYPE = "http://www.w3.org/1999/02/22-rdf-syntax-ns#type"
