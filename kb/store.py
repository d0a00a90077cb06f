"""The triple store: one pyoxigraph store holding the ontology and the world.

Layout: each ontology file is loaded into a named graph of its own (so every
statement knows the file it came from); the world graph is the store's default
graph; failure facts written by grounding live in :data:`FAILURES_GRAPH`.
Queries see the union of all graphs; an UPDATE without ``GRAPH`` edits the
world. Why pyoxigraph: see README ("SPARQL engine") and ``bench/kb_bench.py``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator, Sequence

import pyoxigraph as ox

from .errors import OntologyError, QueryError
from .namespaces import ONTOLOGY_GRAPH, PREFIXES, shorten

Term = ox.NamedNode | ox.BlankNode | ox.Literal


@dataclass(frozen=True)
class QueryResult:
    """The answer of :meth:`Store.query`.

    ``kind`` is ``select`` (``variables`` and ``rows`` of terms or ``None``),
    ``ask`` (``boolean``) or ``construct`` (``triples``).
    """

    kind: str
    variables: tuple[str, ...] = ()
    rows: tuple[tuple[Term | None, ...], ...] = ()
    boolean: bool | None = None
    triples: tuple[tuple[Term, Term, Term], ...] = ()

    def values(self) -> list[dict[str, str | None]]:
        """Rows as dicts from variable to a readable value (``p:bowl``, ``0.2``)."""
        return [{v: term_text(t) for v, t in zip(self.variables, row)} for row in self.rows]

    def column(self, var: str) -> list[str | None]:
        i = self.variables.index(var)
        return [term_text(row[i]) for row in self.rows]


def term_text(t: Any) -> str | None:
    """A readable form of an RDF term: prefixed IRIs, plain literal values."""
    if t is None:
        return None
    if isinstance(t, ox.NamedNode):
        return shorten(t.value)
    if isinstance(t, ox.BlankNode):
        return f"_:{t.value}"
    if isinstance(t, ox.Literal):
        return t.value
    return str(t)


_POS = re.compile(r"(?:at|line) (\d+)(?::| column )(\d+)")


def _sparql_error(kind: str, text: str, err: Exception) -> QueryError:
    msg = str(err)
    m = _POS.search(msg)
    where = f" at line {m.group(1)}, column {m.group(2)}" if m else ""
    line = ""
    if m:
        lines = text.splitlines()
        n = int(m.group(1))
        if 1 <= n <= len(lines):
            col = int(m.group(2))
            line = f"\n    {lines[n - 1]}\n    {' ' * max(0, col - 1)}^"
    return QueryError(f"SPARQL {kind} error{where}: {msg}{line}")


class Store:
    """A pyoxigraph store with the project's prefixes and error messages."""

    def __init__(self) -> None:
        self.ox = ox.Store()
        self.files: list[Path] = []

    # loading -------------------------------------------------------------
    def load_file(self, path: Path) -> ox.NamedNode:
        """Load a Turtle file into its own named graph; :class:`OntologyError` names file and line."""
        graph = ox.NamedNode(ONTOLOGY_GRAPH + path.resolve().as_posix().lstrip("/"))
        try:
            data = path.read_bytes()
        except OSError as e:
            raise OntologyError(f"cannot read ontology file: {e.strerror}", path=path) from None
        try:
            quads = list(ox.parse(data, format=ox.RdfFormat.TURTLE, base_iri=path.resolve().as_uri(),
                                  rename_blank_nodes=True))
        except SyntaxError as e:
            line = e.lineno if isinstance(e.lineno, int) else None
            msg = getattr(e, "msg", str(e))
            msg = re.sub(r"^Parser error at line \d+ column \d+: ", "", str(msg))
            col = f" (column {e.offset})" if e.offset else ""
            raise OntologyError(f"Turtle syntax error{col}: {msg}", path=path, line=line) from None
        self.ox.extend([ox.Quad(q.subject, q.predicate, q.object, graph) for q in quads])
        self.files.append(path)
        return graph

    # SPARQL ----------------------------------------------------------------
    def query(self, text: str, *, substitutions: dict[str, Term] | None = None) -> QueryResult:
        """Run a SELECT, ASK or CONSTRUCT over all graphs with the default prefixes."""
        subs = {ox.Variable(k): v for k, v in (substitutions or {}).items()}
        try:
            res = self.ox.query(text, prefixes=PREFIXES, use_default_graph_as_union=True,
                                substitutions=subs or None)
        except SyntaxError as e:
            raise _sparql_error("syntax", text, e) from None
        except (OSError, ValueError, RuntimeError) as e:
            raise QueryError(f"SPARQL query failed: {e}") from None
        if isinstance(res, ox.QueryBoolean):
            return QueryResult("ask", boolean=bool(res))
        if isinstance(res, ox.QuerySolutions):
            variables = tuple(v.value for v in res.variables)
            rows = tuple(tuple(sol[v] for v in variables) for sol in res)
            return QueryResult("select", variables=variables, rows=rows)
        triples = tuple((t.subject, t.predicate, t.object) for t in res)
        return QueryResult("construct", triples=triples)

    def update(self, text: str) -> None:
        """Run a SPARQL UPDATE; on any failure the store is left exactly as before."""
        before = list(self.ox)
        try:
            self.ox.update(text, prefixes=PREFIXES)
        except SyntaxError as e:
            raise _sparql_error("update syntax", text, e) from None
        except Exception as e:  # noqa: BLE001 - any failure must roll back
            self.ox.clear()
            self.ox.extend(before)
            raise QueryError(f"SPARQL update failed, nothing was changed: {e}") from None

    # direct access ----------------------------------------------------------
    def objects(self, s: Term, p: ox.NamedNode) -> list[Term]:
        return [q.object for q in self.ox.quads_for_pattern(s, p, None, None)]

    def quads(self, s: Term | None = None, p: Term | None = None, o: Term | None = None,
              g: Any = None) -> Iterator[ox.Quad]:
        return iter(self.ox.quads_for_pattern(s, p, o, g))

    def add(self, quads: Sequence[ox.Quad]) -> None:
        self.ox.extend(quads)

    def remove(self, quads: Sequence[ox.Quad]) -> None:
        for q in list(quads):
            self.ox.remove(q)

    def __len__(self) -> int:
        return len(self.ox)
