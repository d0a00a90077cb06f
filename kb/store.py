"""The triple store: one pyoxigraph store holding the ontology and the world.

Layout: each ontology file is loaded into a named graph of its own (so every
statement knows the file it came from); the world graph is the store's default
graph; failure facts written by grounding live in :data:`FAILURES_GRAPH`.
Statements about ``w:`` individuals found in ontology files (instances an
ontology folder adds) go to the world graph. Queries see the union of all
graphs; an UPDATE without ``GRAPH`` edits the world. Why pyoxigraph: see
docs/design.md ("SPARQL engine") and ``bench/kb_bench.py``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence, TypeVar

import pyoxigraph as ox

from .errors import OntologyError, QueryError
from .namespaces import ONTOLOGY_GRAPH, PREFIXES, WORLD, shorten

Term = ox.NamedNode | ox.BlankNode | ox.Literal | ox.Triple
#: a result row: one term (or ``None`` when unbound) per variable
Row = tuple[Any, ...]
_T = TypeVar("_T")

__all__ = ["LAYOUTS", "QueryResult", "Row", "Store", "Term", "graph_of", "guess_layout", "is_update", "term_text"]

#: how a file goes into the store: ``graph`` (pyoxigraph loads it into the file's named graph),
#: ``world`` (pyoxigraph loads it into the world graph), ``split`` (quad by quad: blank nodes
#: renamed in written order, ``w:`` subjects to the world graph, the rest to the file's graph)
LAYOUTS = ("graph", "world", "split")
#: Turtle's blank node syntax (``[``, a collection's ``(``, ``_:``); it may also match inside a
#: string, which only costs the slower ``split`` load
_BLANK_SYNTAX = re.compile(rb"[\[(]|_:")
_PREFIX_DECL = re.compile(rb"(?im)^[ \t]*@?prefix[ \t]+([A-Za-z][\w.-]*)?:[ \t]*<([^>]*)>")
#: subjects of the world graph outside ``w:`` (only a file guessed ``world`` can have put them there; a blank
#: node there is one a world individual owns, moved by a ``split`` load: a file guessed ``world`` has none)
_NOT_WORLD = f'SELECT DISTINCT ?s {{ ?s ?p ?o FILTER(isIRI(?s) && !STRSTARTS(STR(?s), "{WORLD}")) }} LIMIT 256'
_WORLD_IN_GRAPHS = f'SELECT DISTINCT ?g {{ GRAPH ?g {{ ?s ?p ?o FILTER(isIRI(?s) && STRSTARTS(STR(?s), "{WORLD}")) }} }}'


def graph_of(path: Path, *, resolved: bool = False) -> ox.NamedNode:
    """The named graph an ontology file is loaded into (``resolved``: ``path`` is resolved already)."""
    return ox.NamedNode(ONTOLOGY_GRAPH + (path if resolved else path.resolve()).as_posix().lstrip("/"))


def _may_state(data: bytes | None, subjects: set[str]) -> bool:
    """Whether Turtle text may state something about one of ``subjects`` (IRIs): it names one's local
    name (a prefixed name or an IRI contains it verbatim unless escaped) or escapes characters."""
    if data is None or b"\\" in data or len(subjects) >= 256:
        return True
    for iri in subjects:
        local = iri[max(iri.rfind("#"), iri.rfind("/")) + 1:].encode()
        if not local or local in data:
            return True
    return False


def guess_layout(data: bytes) -> str:
    """The layout (:data:`LAYOUTS`) a Turtle file's text suggests: ``split`` if it may hold blank nodes
    (their written order must be kept), ``world`` if a line starts with a ``w:`` name (a statement about
    a world individual, as the files are written), else ``graph``. A wrong guess costs a second load
    (:meth:`Store.misplaced`), never a statement in the wrong graph."""
    if _BLANK_SYNTAX.search(data):
        return "split"
    world = WORLD.encode()
    if world not in data:
        return "graph"
    heads = [b"<" + world] + [(m.group(1) or b"") + b":" for m in _PREFIX_DECL.finditer(data) if m.group(2) == world]
    starts = re.compile(rb"(?m)^[ \t]*(?:" + b"|".join(re.escape(h) for h in heads) + rb")")
    return "world" if starts.search(data) else "graph"


@dataclass(frozen=True)
class QueryResult:
    """The answer of :meth:`Store.query`.

    ``kind`` is ``select`` (``variables`` and ``rows`` of terms or ``None``),
    ``ask`` (``boolean``) or ``construct`` (``triples``).
    """

    kind: str
    variables: tuple[str, ...] = ()
    rows: tuple[Row, ...] = ()
    boolean: bool | None = None
    triples: tuple[tuple[Term, Term, Term], ...] = ()
    #: the prefixes readable values use (the store's: the project's and users' class namespaces)
    prefixes: dict[str, str] | None = None

    def values(self) -> list[dict[str, str | None]]:
        """Rows as dicts from variable to a readable value (``p:bowl``, ``0.2``)."""
        return [{v: term_text(t, self.prefixes) for v, t in zip(self.variables, row)} for row in self.rows]

    def column(self, var: str) -> list[str | None]:
        """The readable values of one variable, in row order.

        :raises QueryError: if the query has no such variable.
        """
        if var not in self.variables:
            raise QueryError(f"no variable ?{var} in the result (variables: {', '.join(self.variables) or 'none'})")
        i = self.variables.index(var)
        return [term_text(row[i], self.prefixes) for row in self.rows]

    def turtle(self) -> str:
        """A CONSTRUCT result as Turtle text with the project's prefixes."""
        triples = [ox.Triple(s, p, o) for s, p, o in self.triples]  # type: ignore[arg-type]
        data = ox.serialize(triples, format=ox.RdfFormat.TURTLE, prefixes=self.prefixes or PREFIXES)
        return (data or b"").decode("utf-8")


def _collect(res: Any, prefixes: dict[str, str] | None = None) -> QueryResult:
    if isinstance(res, ox.QueryBoolean):
        return QueryResult("ask", boolean=bool(res), prefixes=prefixes)
    if isinstance(res, ox.QuerySolutions):
        variables = tuple(v.value for v in res.variables)
        rows = tuple(tuple(sol[v] for v in variables) for sol in res)
        return QueryResult("select", variables=variables, rows=rows, prefixes=prefixes)
    return QueryResult("construct", triples=tuple((t.subject, t.predicate, t.object) for t in res), prefixes=prefixes)


def term_text(t: Any, prefixes: dict[str, str] | None = None) -> str | None:
    """A readable form of an RDF term: prefixed IRIs (``prefixes``, default the project's), plain literal values."""
    if t is None:
        return None
    if isinstance(t, ox.NamedNode):
        return shorten(t.value, prefixes)
    if isinstance(t, ox.BlankNode):
        return f"_:{t.value}"
    if isinstance(t, ox.Literal):
        return t.value
    return str(t)


_POS = re.compile(r"(?:error at|at line|line) (\d+)(?::| column )(\d+):?\s*")
_UPDATE_WORDS = {"INSERT", "DELETE", "LOAD", "CLEAR", "CREATE", "DROP", "COPY", "MOVE", "ADD", "WITH"}
_PROLOGUE = re.compile(r"\s*(?:#[^\n]*\n|PREFIX\s+[\w.-]*:\s*<[^>]*>|BASE\s*<[^>]*>)", re.IGNORECASE)


def is_update(text: str) -> bool:
    """Whether SPARQL ``text`` is an UPDATE (its first keyword after the prologue)."""
    pos = 0
    while True:
        m = _PROLOGUE.match(text, pos)
        if not m or m.end() == pos:
            break
        pos = m.end()
    word = re.match(r"\s*([A-Za-z]+)", text[pos:])
    return bool(word) and word.group(1).upper() in _UPDATE_WORDS  # type: ignore[union-attr]


def _expected(msg: str) -> str:
    """Shorten the parser's 'expected one of ...' list to its keywords (no character classes)."""
    m = re.search(r"expected one of (.*)$", msg, re.DOTALL)
    if not m:
        return msg.strip() or "unexpected text"
    items = [i.strip() for i in re.split(r",\s*(?![^\[]*\])", m.group(1).replace("\n", " "))]
    words = [i for i in items if re.fullmatch(r"[A-Za-z]{2,}", i) and i.upper() == i]
    return "unexpected text" + (f" (the parser expected e.g. {', '.join(words[:8])})" if words else "")


def _sparql_error(kind: str, text: str, err: Exception) -> QueryError:
    msg = str(err)
    m = _POS.search(msg)
    if m:
        msg = msg[: m.start()] + msg[m.end():]
    lines = text.splitlines()
    where = ""
    pointer = ""
    undefined = None
    if m:
        n, col = int(m.group(1)), int(m.group(2))
        where = f" at line {n}, column {col}"
        if 1 <= n <= len(lines):
            src = lines[n - 1]
            pointer = f"\n    {src}\n    {' ' * max(0, col - 1)}^"
            if "Prefix not found" in msg:
                pm = re.search(r"([A-Za-z][\w.-]*|):[\w.-]*$", src[: max(0, col - 1)])
                undefined = pm.group(1) if pm else None
    if undefined is not None:
        known = ", ".join(f"{k}:" for k in PREFIXES)
        detail = f"undefined prefix '{undefined}:' (bound by default: {known}; declare others with PREFIX)"
    else:
        detail = _expected(msg)
    return QueryError(f"SPARQL {kind} error{where}: {detail}{pointer}")


class Store:
    """A pyoxigraph store with the project's prefixes and error messages."""

    def __init__(self) -> None:
        self.ox = ox.Store()
        self.files: list[Path] = []
        #: the resolved paths of :attr:`files`
        self.resolved: list[Path] = []
        #: how each file was loaded (:data:`LAYOUTS`), in the order of :attr:`files`
        self.layouts: list[str] = []
        self._world_sources: dict[str, Path] = {}
        self._prefixes: dict[Path, dict[str, str]] = {}
        self._world_data: dict[Path, bytes] = {}
        #: bound in every query and update: the project's prefixes and those of users' class namespaces
        self.prefixes: dict[str, str] = dict(PREFIXES)

    # loading -------------------------------------------------------------
    @staticmethod
    def read_file(path: Path) -> bytes:
        """The bytes of an ontology file.

        :raises OntologyError: naming the file when it cannot be read.
        """
        try:
            return path.read_bytes()
        except OSError as e:
            raise OntologyError(f"cannot read ontology file: {e.strerror}", path=path) from None

    def load_file(self, path: Path, data: bytes | None = None, layout: str | None = None) -> ox.NamedNode:
        """Load a Turtle file into its own named graph (``w:`` subjects into the world graph).

        Files without blank nodes are parsed and stored by pyoxigraph alone: a file that never
        names the world namespace goes into its named graph, one that does into the world graph
        (:data:`LAYOUTS`). Whether that guess held is checked once all files are loaded
        (:meth:`misplaced`). Files with blank nodes, and files a check found mixed, go through
        the parser quad by quad (``split``).

        :param data: the file's bytes, if already read (:meth:`read_file`).
        :param layout: one of :data:`LAYOUTS`, as found by an earlier load of the same bytes;
            guessed from the text when ``None``.
        :raises OntologyError: naming the file and line of a syntax error or an undefined prefix.
        """
        real = path.resolve()
        graph = graph_of(real, resolved=True)
        data = self.read_file(path) if data is None else data
        guessed = layout is None
        layout = layout or guess_layout(data)
        if layout not in LAYOUTS:
            raise ValueError(f"layout {layout!r} is not one of {', '.join(LAYOUTS)}")
        if layout == "split":
            self._load_split(path, real, data, graph)
        else:
            try:
                self.ox.load(data, format=ox.RdfFormat.TURTLE, base_iri=real.as_uri(),
                             to_graph=graph if layout == "graph" else None)
            except SyntaxError as e:
                raise turtle_error(path, e) from None
        self.files.append(path)
        self.resolved.append(real)
        self.layouts.append(layout)
        if layout == "world" and guessed:
            self._world_data[path] = data  # for :meth:`misplaced`
        return graph

    @classmethod
    def filled(cls, files: Sequence[Path], data: Sequence[bytes], layouts: Sequence[str] | None) -> "Store":
        """A store holding ``files``: in the ``layouts`` an earlier load found, or guessed and checked.

        A guess that put a file whole into one graph when its statements belong in two
        (:meth:`misplaced`) is undone by loading again, that file ``split``.
        """
        store = cls()
        given: Sequence[str | None] = layouts if layouts is not None else [None] * len(files)
        for f, d, lay in zip(files, data, given):
            store.load_file(f, d, lay)
        wrong = store.misplaced() if layouts is None else []
        if not wrong:
            return store
        again = cls()
        for f, d, lay in zip(files, data, store.layouts):
            again.load_file(f, d, "split" if f in wrong else lay)
        return again

    def _load_split(self, path: Path, real: Path, data: bytes, graph: ox.NamedNode) -> None:
        # Blank nodes get ids unique to this file that sort in file order (values keep their written
        # order); statements about w: individuals go to the world graph. The loop is the hot path of
        # loading such files, hence the local names.
        bnodes: dict[ox.BlankNode, ox.BlankNode] = {}
        tag = f"f{len(self.files):04d}n"
        blank, named, quad, default = ox.BlankNode, ox.NamedNode, ox.Quad, ox.DefaultGraph()
        world_subject: dict[Any, bool] = {}
        out: list[ox.Quad] = []
        add = out.append
        parser = ox.parse(data, format=ox.RdfFormat.TURTLE, base_iri=real.as_uri())
        try:
            for q in parser:
                subj, obj = q.subject, q.object
                if type(subj) is blank:
                    subj = bnodes.get(subj) or bnodes.setdefault(subj, blank(f"{tag}{len(bnodes):08d}"))
                    add(quad(subj, q.predicate, bnodes.get(obj) or bnodes.setdefault(
                        obj, blank(f"{tag}{len(bnodes):08d}")) if type(obj) is blank else obj, graph))
                    continue
                if type(obj) is blank:
                    obj = bnodes.get(obj) or bnodes.setdefault(obj, blank(f"{tag}{len(bnodes):08d}"))
                is_world = world_subject.get(subj)
                if is_world is None:
                    is_world = world_subject[subj] = type(subj) is named and subj.value.startswith(WORLD)
                    if is_world:
                        self._world_sources.setdefault(subj.value, path)
                add(quad(subj, q.predicate, obj, default if is_world else graph))
        except SyntaxError as e:
            raise turtle_error(path, e) from None
        if world_subject and any(world_subject.values()):
            out = _world_nodes_to_world(out, default)
        self.ox.extend(out)
        self._prefixes[real] = dict(parser.prefixes)

    def misplaced(self) -> list[Path]:
        """The files loaded whole into one graph whose statements belong in two (:meth:`load_file`).

        Called once after loading: a file guessed ``world`` that states something about a subject
        outside ``w:``, a file guessed ``graph`` that states something about a ``w:`` individual.
        Reload those ``split``; the others' layouts are then known for their bytes.
        """
        out: list[Path] = []
        if "world" in self.layouts:
            strays = {s.value if isinstance(s, ox.NamedNode) else ""  # "": may be anywhere
                      for (s,) in self.ox.query(_NOT_WORLD)}  # type: ignore[misc, union-attr]
            out += [f for f, lay in zip(self.files, self.layouts)
                    if lay == "world" and strays and _may_state(self._world_data.get(f), strays)]
        self._world_data.clear()
        if "graph" in self.layouts:
            graphs = {g.value for (g,) in self.ox.query(_WORLD_IN_GRAPHS)}  # type: ignore[misc, union-attr]
            out += [f for f, real, lay in zip(self.files, self.resolved, self.layouts)
                    if lay == "graph" and graph_of(real, resolved=True).value in graphs]
        return out

    def prefixes_of(self, file: Path | None) -> dict[str, str]:
        """The ``@prefix`` declarations of a loaded ontology file (its resolved path): prefix -> namespace
        IRI; empty for any other file. Read from the file when first asked for one pyoxigraph loaded whole."""
        if file is None:
            return {}
        if file not in self._prefixes:
            whole = [f for f, lay in zip(self.resolved, self.layouts) if lay != "split" and f == file]
            if not whole:
                return {}
            parser = ox.parse(path=file, format=ox.RdfFormat.TURTLE, base_iri=file.as_uri())
            for _ in parser:
                pass
            self._prefixes[file] = dict(parser.prefixes)
        return self._prefixes[file]

    def world_source(self, iri: str) -> Path | None:
        """The ontology file that describes the world individual ``iri`` (the first, in load order), or
        ``None``. Files pyoxigraph loaded whole are read again here: only messages ask."""
        node = ox.NamedNode(iri)
        for f, real, lay in zip(self.files, self.resolved, self.layouts):
            if lay == "split" and self._world_sources.get(iri) == f:
                return f
            if lay == "world" and any(t.subject == node for t in ox.parse(
                    path=real, format=ox.RdfFormat.TURTLE, base_iri=real.as_uri())):
                return f
        return None

    # SPARQL ----------------------------------------------------------------
    def query(self, text: str, *, substitutions: dict[str, Term] | None = None) -> QueryResult:
        """Run a SELECT, ASK or CONSTRUCT over all graphs with the default prefixes.

        :raises QueryError: on a syntax error (with line, column and a pointer) or a failed evaluation.
        """
        prefixes = self.prefixes if len(self.prefixes) > len(PREFIXES) else None
        return self.run_query(text, lambda res: _collect(res, prefixes), substitutions=substitutions)

    def run_query(self, text: str, consume: Callable[[Any], _T], *,
                  substitutions: dict[str, Term] | None = None) -> _T:
        """Run a query as :meth:`query` does and hand pyoxigraph's raw result to ``consume``.

        ``consume`` gets a :class:`pyoxigraph.QueryBoolean`, ``QuerySolutions`` or
        ``QueryTriples``; evaluation errors while it reads the result are reported like
        those of :meth:`query` (e.g. :mod:`kb.results` serializes it in a W3C format).

        :raises QueryError: on a syntax error (with line, column and a pointer) or a failed evaluation.
        """
        subs = {ox.Variable(k): v for k, v in (substitutions or {}).items()}
        try:
            res = self.ox.query(text, prefixes=self.prefixes, use_default_graph_as_union=True,
                                substitutions=subs or None)
            return consume(res)
        except SyntaxError as e:
            raise _sparql_error("syntax", text, e) from None
        except (OSError, ValueError, RuntimeError) as e:
            raise QueryError(f"SPARQL query failed: {e}") from None

    def update(self, text: str) -> None:
        """Run a SPARQL UPDATE; it is one transaction: on any failure nothing is changed.

        :raises QueryError: on a syntax error or a failed operation (e.g. a ``LOAD`` that cannot read).
        """
        try:
            self.ox.update(text, prefixes=self.prefixes)
        except SyntaxError as e:
            raise _sparql_error("update syntax", text, e) from None
        except (OSError, ValueError, RuntimeError) as e:
            hint = ("; LOAD reads only http(s) IRIs here (add files with --ontology)"
                    if re.search(r"\bLOAD\b", text, re.IGNORECASE) else "")
            raise QueryError(f"SPARQL update failed, nothing was changed: {e}{hint}") from None

    # direct access ----------------------------------------------------------
    def objects(self, s: Any, p: ox.NamedNode) -> list[Any]:
        """Objects of ``s p ?o`` in any graph."""
        return [q.object for q in self.ox.quads_for_pattern(s, p, None, None)]

    def quads(self, s: Any = None, p: Any = None, o: Any = None, g: Any = None) -> Iterator[ox.Quad]:
        """Quads matching a pattern (``None`` matches anything; ``g=None`` means every graph)."""
        return iter(self.ox.quads_for_pattern(s, p, o, g))

    def add(self, quads: Sequence[ox.Quad]) -> None:
        """Add quads (already present ones are ignored)."""
        self.ox.extend(quads)

    def remove(self, quads: Sequence[ox.Quad]) -> None:
        """Remove quads (absent ones are ignored)."""
        for q in list(quads):
            self.ox.remove(q)

    def __len__(self) -> int:
        return len(self.ox)


def turtle_error(path: Path, e: SyntaxError) -> OntologyError:
    """An :class:`OntologyError` at the file and line of a Turtle parser error."""
    line = e.lineno if isinstance(e.lineno, int) else None
    msg = str(getattr(e, "msg", None) or e)
    msg = re.sub(r"^Parser error (?:at line \d+(?: column \d+)?|between line \d+ column \d+ and line \d+ column \d+)"
                 r"(?: between columns \d+ and \d+)?: ", "", msg)
    col = f" at column {e.offset}" if e.offset else ""
    m = re.match(r"The prefix (\S*): has not been declared", msg)
    if m:
        known = PREFIXES.get(m.group(1))
        hint = f" (add: @prefix {m.group(1)}: <{known}> .)" if known else ""
        return OntologyError(f"undefined prefix '{m.group(1)}:'{col}{hint}", path=path, line=line)
    return OntologyError(f"Turtle syntax error{col}: {msg[:1].lower() + msg[1:]}", path=path, line=line)


def _world_nodes_to_world(quads: list[ox.Quad], default: ox.DefaultGraph) -> list[ox.Quad]:
    """The statements of blank nodes a world individual owns (``w:cup pc:position [ a pc:Pose ; pc:x 0.5 ]``),
    moved to the world graph with their owner's statements, transitively (a node's own nodes too)."""
    owned = {q.object for q in quads if q.graph_name == default and isinstance(q.object, ox.BlankNode)}
    while True:
        more = {q.object for q in quads if q.subject in owned and isinstance(q.object, ox.BlankNode)} - owned
        if not more:
            break
        owned |= more
    return [ox.Quad(q.subject, q.predicate, q.object, default) if q.subject in owned else q for q in quads]

