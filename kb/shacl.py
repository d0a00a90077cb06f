"""Validate ontology files against pragmata's SHACL shapes, each violation at its file and line.

The shapes (``kb/shapes/pragmata.ttl``, package data) are the one schema of the
typed knowledge: the value kinds (a coordinate, a length, a mass: datatype and
range), the structured values (``pc:Pose``, ``pc:Extent``, ``pc:Vector``,
``pc:JointValue``), which kind of node each property takes, and what a
template's ``pc:requires`` and ``pc:needs`` nodes must say. pyshacl-turbo (a
Rust engine with pySHACL's API, tested against pySHACL's conformance suite)
does the validation: on the packaged ontology it gave the same 131 results as
pySHACL 0.40 in 0.4 s instead of 1.9 s, and imports in 0.07 s instead of 1.0 s
(docs/typed-knowledge.md). This module only reads the files, hands them over as one graph
(a shape such as ``sh:class pc:Shape`` needs the vocabulary's subclass
statements), and turns each result into a :class:`ShapeViolation`: the file
and line of the offending statement (found with :mod:`kb.locate` from the
named subject down the chain of properties to the value), the chain itself
(``u:brick pc:shape pc:size pc:x``), the value, the sentence of the shape,
and a ``kind`` for callers:

- ``out_of_range``, ``not_a_number``, ``not_a_flag``, ``not_text``, ``bad_parameter``: a literal
  that is not of its value kind (the kind's own name: see the shapes);
- ``wrong_value_kind``: another kind of node where a node belongs (a pose where a size belongs);
- ``text_form``: text where a typed node belongs (``pc:size "0.14 0.055 0.20"``), the form the files had
  before the typed form (lint leaves it to the readers, whose error shows the new form);
- ``missing``, ``too_many``: a component or field stated too few or too many times;
- ``unknown_component``: a component a closed node does not have (``pc:w`` on a ``pc:Pose``);
- ``not_allowed``: a value outside a fixed list (a joint type, a comparison);
- ``bad_requirement``, ``bad_need``, ``bad_template``: a malformed template requirement, need or header link.

:func:`bounds` gives a value kind's range, which :mod:`kb.limits` reads, so a bound is stated once.
"""

from __future__ import annotations

import importlib.resources
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Iterable, Sequence

import pyoxigraph as ox

from .errors import where
from .locate import statement_line, text_line

__all__ = ["SHAPES_NS", "ShapeViolation", "bounds", "literal_kinds", "shapes_text", "validate_files"]

SHAPES_NS = "https://w3id.org/pragmata/shapes#"
_SH = "http://www.w3.org/ns/shacl#"
_XSD = "http://www.w3.org/2001/XMLSchema#"
#: SHACL constraint component (local name) -> kind, where the shape itself names none
_COMPONENT_KINDS = {"MinCountConstraintComponent": "missing", "MaxCountConstraintComponent": "too_many",
                    "ClosedConstraintComponent": "unknown_component", "InConstraintComponent": "not_allowed",
                    "ClassConstraintComponent": "wrong_value_kind", "NodeKindConstraintComponent": "wrong_value_kind",
                    "DatatypeConstraintComponent": "wrong_datatype", "OrConstraintComponent": "not_a_number"}


def shapes_text() -> str:
    """The shapes file's Turtle text (package data)."""
    return importlib.resources.files("kb").joinpath("shapes/pragmata.ttl").read_text(encoding="utf-8")


@lru_cache(maxsize=1)
def _shapes_store() -> ox.Store:
    store = ox.Store()
    store.load(shapes_text().encode("utf-8"), format=ox.RdfFormat.TURTLE)
    return store


def bounds(kind: str) -> tuple[float | None, float | None, bool, bool]:
    """The range of the value kind ``pcs:<kind>``: ``(low, high, low_inclusive, high_inclusive)``.

    ``None`` where the shape states no bound on that side.

    :raises KeyError: when the shapes define no such value kind with a bound.
    """
    store = _shapes_store()
    node = ox.NamedNode(SHAPES_NS + kind)
    out: dict[str, float] = {}
    for name in ("minInclusive", "minExclusive", "maxInclusive", "maxExclusive"):
        for q in store.quads_for_pattern(node, ox.NamedNode(_SH + name), None):
            out[name] = float(getattr(q.object, "value", "nan"))
    if not out:
        raise KeyError(f"the shapes state no range for pcs:{kind}")
    low = out.get("minInclusive", out.get("minExclusive"))
    high = out.get("maxInclusive", out.get("maxExclusive"))
    return low, high, "minExclusive" not in out, "maxExclusive" not in out


def literal_kinds() -> dict[str, str]:
    """Class-knowledge literal properties and the value kind their value passes (``{"mass": "Mass", ...}``),
    from the ``pcs:checks`` of the property shapes of ``pcs:ClassKnowledge``."""
    rows = _shapes_store().query(
        f"SELECT ?p ?k WHERE {{ <{SHAPES_NS}ClassKnowledge> <{_SH}property> ?s . ?s <{_SH}path> ?p ; "
        f"<{SHAPES_NS}checks> ?k }}")
    assert isinstance(rows, ox.QuerySolutions)
    core = "https://w3id.org/pragmata/core#"
    return {r["p"].value[len(core):]: r["k"].value[len(SHAPES_NS):] for r in rows}


@dataclass(frozen=True)
class ShapeViolation:
    """One statement that does not fit the shapes, located in its file."""

    file: Path | None
    line: int | None
    subject: str  # the chain from the named subject to the value: "u:brick pc:shape pc:size pc:x"
    message: str
    kind: str
    value: str | None = None

    def __str__(self) -> str:
        return f"{where(self.file, self.line)}: {self.subject}: {self.message}"


def _term(term: Any) -> Any:
    """A pyoxigraph term as an rdflib term."""
    import rdflib

    if isinstance(term, ox.NamedNode):
        return rdflib.URIRef(term.value)
    if isinstance(term, ox.BlankNode):
        return rdflib.BNode(term.value)
    dt = term.datatype.value if term.datatype is not None else None
    if term.language:
        return rdflib.Literal(term.value, lang=term.language)
    return rdflib.Literal(term.value, datatype=None if dt == _XSD + "string" else dt)


def _graph(file: Path) -> Any:
    """One file as an rdflib graph with its own prefixes (parsed by pyoxigraph: rdflib's Turtle parser took
    five times as long)."""
    import rdflib

    parser = ox.parse(path=str(file), format=ox.RdfFormat.TURTLE)
    g = rdflib.Graph(bind_namespaces="none")
    for q in parser:
        g.add((_term(q.subject), _term(q.predicate), _term(q.object)))
    for prefix, ns in parser.prefixes.items():
        g.bind(prefix, ns, override=True, replace=True)
    return g


def validate_files(files: Sequence[Path]) -> list[ShapeViolation]:
    """Every violation of the shapes by the statements of ``files`` (Turtle), sorted by file and line.

    The files are validated together (one file's class may refine another's), as the knowledge base
    loads them. A file that does not parse is left to the loader, which reports it at its line. The
    answer is kept per process for the same files unchanged (path, size and modification time).
    """
    stamp = []
    for f in files:
        try:
            st = Path(f).stat()
        except OSError:
            continue
        stamp.append((str(Path(f).resolve()), st.st_size, st.st_mtime_ns))
    return list(_validate(tuple(stamp)))


@lru_cache(maxsize=8)
def _validate(stamp: tuple[tuple[str, int, int], ...]) -> tuple[ShapeViolation, ...]:
    files = [Path(s[0]) for s in stamp]
    import pyshacl_turbo
    import rdflib

    per_file = []
    for f in files:
        try:
            per_file.append((f, _graph(f)))
        except (SyntaxError, OSError, ValueError):  # the loader says where the syntax breaks
            continue
    data = rdflib.Graph()
    for _, g in per_file:
        data += g
    shapes = rdflib.Graph().parse(data=shapes_text(), format="turtle")
    _, report, _ = pyshacl_turbo.validate(data, shacl_graph=shapes, inference="none", allow_warnings=True)
    focus, detail = rdflib.URIRef(_SH + "focusNode"), rdflib.URIRef(_SH + "detail")
    results = set(report.subjects(rdflib.RDF.type, rdflib.URIRef(_SH + "ValidationResult")))
    # the engine also reports a value shape's inner checks on their own: the result with details says them
    covered = {report.value(r, rdflib.URIRef(_SH + "value")) for r in results if (r, detail, None) in report}
    found = {_violation(report, shapes, r, per_file) for r in results
             if (None, detail, r) not in report  # a detail belongs to its result
             and _in(data, report.value(r, focus))
             and ((r, detail, None) in report or report.value(r, focus) not in covered)}
    return tuple(sorted(found, key=lambda v: (str(v.file), v.line or 0, v.subject, v.message)))


def _in(data: Any, node: Any) -> bool:
    """Whether a result's focus node is a node of the data (the engine also reports the inner check of a value
    kind on a literal on its own, which the result about the statement holding the literal already says)."""
    import rdflib

    return not isinstance(node, rdflib.Literal) and ((node, None, None) in data or (None, None, node) in data)


def _one(graph: Any, s: Any, local: str, ns: str = _SH) -> Any:
    import rdflib

    return graph.value(s, rdflib.URIRef(ns + local))


def _details(report: Any, result: Any) -> list[Any]:
    """The result and all its details (a result may have several), outermost first."""
    import rdflib

    out = [result]
    for r in out:
        out.extend(d for d in sorted(report.objects(r, rdflib.URIRef(_SH + "detail")), key=str) if d not in out)
    return out


def _said(report: Any, shapes: Any, chain: list[Any], term: str, ns: str) -> Any:
    """The innermost result of ``chain`` whose shape states ``term`` (its sentence, its kind), else ``None``."""
    for r in reversed(chain):
        shape = _one(report, r, "sourceShape")
        if shape is not None and _owner(shapes, shape, term, ns) is not None:
            return r
    return None


def _owner(shapes: Any, shape: Any, term: str, ns: str) -> Any:
    """``shape`` if it states ``term``, else the node shape it is a property of when that one does."""
    import rdflib

    if _one(shapes, shape, term, ns) is not None:
        return shape
    return next((s for s in shapes.subjects(rdflib.URIRef(_SH + "property"), shape)
                 if _one(shapes, s, term, ns) is not None), None)


def _deepest(report: Any, shapes: Any, result: Any) -> Any:
    """The result whose shape has a sentence of its own (a value kind's), else the innermost detail."""
    chain = _details(report, result)
    return _said(report, shapes, chain, "message", _SH) or chain[-1]


def _kind(report: Any, shapes: Any, result: Any, inner: Any) -> str:
    r = _said(report, shapes, _details(report, result), "kind", SHAPES_NS)
    if r is not None:
        return str(_one(shapes, _owner(shapes, _one(report, r, "sourceShape"), "kind", SHAPES_NS), "kind", SHAPES_NS))
    comp = str(_one(report, inner, "sourceConstraintComponent") or "")
    return _COMPONENT_KINDS.get(comp.rsplit("#", 1)[-1], "shape")


def _violation(report: Any, shapes: Any, result: Any, per_file: list[tuple[Path, Any]]) -> ShapeViolation:
    import rdflib

    inner = _deepest(report, shapes, result)
    located = result  # the innermost result about a statement (a value kind's result is about a literal alone)
    while (d := _one(report, located, "detail")) is not None and _one(report, d, "resultPath") is not None \
            and not isinstance(_one(report, d, "focusNode"), rdflib.Literal):
        located = d
    focus = _one(report, located, "focusNode")
    path = _one(report, located, "resultPath")
    value = _one(report, located, "value")
    if not isinstance(path, rdflib.URIRef) and not any((focus, None, None) in g for _, g in per_file):
        # a check of a value node itself (a hand type's superclasses): about the statement holding the value
        holder = next((sp for _, g in per_file for sp in g.subject_predicates(focus)), None)
        if holder is not None:
            focus, path, value = holder[0], holder[1], focus
    kind = _kind(report, shapes, result, inner)
    file, graph = _home(per_file, focus, path)
    chain, root = _chain(graph, focus) if graph is not None else ([], focus)
    terms = [*chain, path] if path is not None else chain
    names = [_curie(graph, t) for t in terms]
    subject = " ".join([_curie(graph, root), *names]) if root is not None else " ".join(names)
    stated = terms if kind not in ("missing",) else chain  # a missing value is at the node that lacks it
    line = _line(file, graph, root, stated, value) if file is not None else None
    if kind in ("wrong_value_kind", "wrong_reference") and isinstance(value, rdflib.Literal):
        kind = "text_form"
    return ShapeViolation(file, line, subject, _message(report, shapes, result, inner, kind, path, value, graph),
                          kind, None if value is None else str(value))


def _message(report: Any, shapes: Any, result: Any, inner: Any, kind: str, path: Any, value: Any,
             graph: Any) -> str:
    import rdflib

    name = _curie(graph, path) if path is not None else "it"
    if kind == "missing":
        return f"{name} is missing"
    if kind == "too_many":
        return f"{name} is stated more than once; it takes one value"
    if kind == "unknown_component":
        return f"{name} is not one of this node's components (a closed shape: see kb/shapes/pragmata.ttl)"
    shape = _one(report, inner, "sourceShape")
    owner = _owner(shapes, shape, "message", _SH) if shape is not None else None
    own = _one(shapes, owner, "message") if owner is not None else None
    text = str(own) if own is not None else str(_one(report, inner, "resultMessage") or "does not fit the shapes")
    if value is None or path is None:  # a constraint on the node itself: the shape's sentence says it
        return text
    shown = repr(str(value)) if isinstance(value, rdflib.Literal) and value.datatype is None else (
        _curie(graph, value) if isinstance(value, rdflib.URIRef) else
        _node(graph, value) if isinstance(value, rdflib.BNode) else _literal(value))
    return f"{shown} is not {text}"


def _node(graph: Any, node: Any) -> str:
    """``a pc:Extent node`` (its types), or ``a node``."""
    import rdflib

    types = sorted(_curie(graph, t) for t in graph.objects(node, rdflib.RDF.type)) if graph is not None else []
    return f"a {' '.join(types)} node" if types else "a node"


def _literal(value: Any) -> str:
    """A literal as written: a bare numeral or flag, else with its datatype (``1e+308^^xsd:double``)."""
    dt = str(value.datatype or "")
    if not dt or dt[len(_XSD):] in ("decimal", "integer", "boolean") and dt.startswith(_XSD):
        return str(value)
    return f"{value}^^xsd:{dt[len(_XSD):]}" if dt.startswith(_XSD) else f'"{value}"^^<{dt}>'


def _home(per_file: list[tuple[Path, Any]], focus: Any, path: Any) -> tuple[Path | None, Any]:
    """The file stating ``focus path ...`` (the last one, as the loader's last file wins), else one naming ``focus``."""
    best: tuple[Path | None, Any] = (None, None)
    for file, g in per_file:
        if path is not None and (focus, path, None) in g:
            best = (file, g)
    if best[0] is None:
        for file, g in per_file:
            if (focus, None, None) in g:
                best = (file, g)
    return best


def _chain(graph: Any, node: Any) -> tuple[list[Any], Any]:
    """The properties from the named subject down to the blank node ``node`` (and that subject)."""
    import rdflib

    chain: list[Any] = []
    seen = set()
    while isinstance(node, rdflib.BNode) and node not in seen:
        seen.add(node)
        up = next(iter(graph.subject_predicates(node)), None)
        if up is None:
            return chain, None
        node, pred = up
        chain.insert(0, pred)
    return chain, node


def _curie(graph: Any, term: Any) -> str:
    text = str(term)
    if graph is not None:
        best = ("", "")
        for prefix, ns in graph.namespace_manager.namespaces():
            if text.startswith(str(ns)) and len(str(ns)) > len(best[1]) and prefix:
                best = (prefix, str(ns))
        if best[1]:
            return f"{best[0]}:{text[len(best[1]):]}"
    return f"<{text}>"


def _line(file: Path, graph: Any, root: Any, terms: Iterable[Any], value: Any) -> int | None:
    """The line of the offending statement: the subject's statement of the first property, then each
    further property (and the value, when its text is found) on or after it."""
    terms = list(terms)
    if root is None:
        return None
    line = statement_line(file, _curie(graph, root), _curie(graph, terms[0]) if terms else None)
    if line is None:
        return None
    for t in terms[1:]:
        line = text_line(file, _curie(graph, t), after=line) or line
    if value is not None and terms:
        import rdflib

        if isinstance(value, rdflib.Literal):
            term = _curie(graph, terms[-1])
            line = text_line(file, f'{term} "{value}"', after=line) or text_line(file, f"{term} {value}", after=line) \
                or line
    return line
