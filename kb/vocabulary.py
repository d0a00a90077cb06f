"""The terms a file uses: every ``pc:`` property the vocabulary declares, literals of known datatypes only,
a structured node wherever one is needed, and (in a saved world) no class knowledge.

A knowledge base runs :func:`check_terms` over its ontology files when it loads (and after an update of
the ontology); :meth:`kb.worldfile.WorldFiles.load` runs :func:`check_world_terms` over a saved world
before anything of it is added. Each is an error at the file and line, never a silent default:

- **an unknown property in the project's vocabulary namespace** (``pc:mas`` for ``pc:mass``): a term
  is known when a loaded file declares it (``pc:mass a owl:AnnotationProperty`` in ``core.ttl``);
  the error names the nearest known ones. A file may declare a term of its own on purpose;
- **a literal of an unknown datatype** as the value of a ``pc:`` property (``"500"^^unit:GM`` would
  otherwise be read as 500 kilograms): the datatypes :data:`kb.props.DATATYPES` converts;
- **a literal where a structured value is needed** (``pc:shape "cylinder"``): the properties of
  :data:`NODE_VALUED` on a class, the patterns and grasps of a grasp set, a robot's manipulators;
- **a value in the old text form** (``pc:size "0.14 0.055 0.20"``, ``pc:hand "two_finger"``): the terms of
  :data:`kb.typedform.TERMS` take a typed node and those of :data:`kb.typedform.REFERENCES` an IRI; the error
  (:class:`~kb.errors.OldFormError`, kind ``old_form``) shows the new form computed from the old value, as
  ``pragmata migrate`` would write it;
- **class statements in a saved world** (``p:small_bottle pc:mass -1000``): a saved world holds
  instances, failure facts and experience; what a class is belongs in an ontology folder
  (``--ontology``), where it is checked like every other class.
"""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import TYPE_CHECKING, Iterable

import pyoxigraph as ox

from .errors import OldFormError, OntologyError, WorldError, where
from .locate import statement_line, term_line
from .namespaces import CORE, OBJ, ONTOLOGY_GRAPH, RDF, shorten
from .ontology import graph_file
from .props import DATATYPES
from .typedform import REFERENCES, TERMS, OldForm, old_form, old_forms_read, refusal

if TYPE_CHECKING:
    from .knowledge import KnowledgeBase

__all__ = ["NODE_VALUED", "NODE_VALUED_ANYWHERE", "check_terms", "check_world_terms", "declared_terms"]

#: properties whose value on a class must be a node (``[ a pc:Cylinder ; ... ]``), never a literal
NODE_VALUED = ("shape", "footprint", "supportArea", "graspSet", "taskFrame", "joint", "articulation", "manipulator")
#: properties whose value must be a node wherever they are stated (inside a grasp set)
NODE_VALUED_ANYWHERE = ("pattern", "grasp")

_TYPE = ox.NamedNode(RDF + "type")


def declared_terms(store: object) -> frozenset[str]:
    """The local names of every ``pc:`` term some loaded file declares (gives an ``rdf:type``)."""
    return frozenset(q.subject.value[len(CORE):] for q in store.quads(None, _TYPE, None, None)  # type: ignore[attr-defined]
                     if isinstance(q.subject, ox.NamedNode) and q.subject.value.startswith(CORE))


def _nearest(name: str, known: Iterable[str]) -> str:
    found = difflib.get_close_matches(name, sorted(known), n=3, cutoff=0.6)
    return f" (nearest known: {', '.join(f'pc:{n}' for n in found)})" if found else ""


def _subject_text(s: object) -> str:
    """``p:cup `` for a named subject, nothing for a structured value (its line says where it is)."""
    return f"{shorten(s.value)} " if isinstance(s, ox.NamedNode) else ""  # type: ignore[attr-defined]


def _line(file: Path | None, subject: object, term: str, contains: str | None = None) -> int | None:
    """The line of ``subject pc:term`` in ``file`` (the first line naming ``pc:term`` for a blank node)."""
    if file is None:
        return None
    if isinstance(subject, ox.NamedNode):
        line = statement_line(file, shorten(subject.value), f"pc:{term}")
        if line is not None:
            return line
    return term_line(file, f"pc:{term}", contains) or term_line(file, f"{CORE}{term}", contains)


def _problem(q: ox.Quad, known: frozenset[str]) -> tuple[str, str | None] | None:
    """What is wrong with one statement (and a text its line contains), or ``None``."""
    term = q.predicate.value[len(CORE):]
    if term not in known:
        return f"unknown property pc:{term} in the pragmata vocabulary{_nearest(term, known)}", None
    o = q.object
    if isinstance(o, ox.Literal):
        dt = o.datatype.value if o.datatype is not None else ""
        if dt not in DATATYPES:
            return (f"{_subject_text(q.subject)}pc:{term}: value {o.value!r} has the datatype <{dt}>, which "
                    f"pragmata does not read (numbers are xsd:double, xsd:decimal or xsd:integer; text is a plain "
                    f"string)", "^^")
        on_class = isinstance(q.subject, ox.NamedNode) and q.subject.value.startswith(OBJ)
        if term in NODE_VALUED_ANYWHERE or (on_class and term in NODE_VALUED):
            return (f"{_subject_text(q.subject)}pc:{term}: {o.value!r} is a literal, but pc:{term} takes a "
                    f"structured value ([ a pc:... ; ... ], see ontology/core.ttl)", None)
    return None


def check_terms(kb: "KnowledgeBase") -> None:
    """Every ``pc:`` statement of the ontology files uses a declared term, a known datatype, a node where needed.

    :raises OntologyError: at the file and line of the first statement that does not.
    """
    store = kb.store
    suspects = list(_core_quads(store))
    known = declared_terms(store) if suspects else frozenset()
    for q in suspects:
        _refuse_old_form(q)
        found = _problem(q, known)
        if found is not None:
            file = graph_file(q.graph_name) if isinstance(q.graph_name, ox.NamedNode) else None
            term = q.predicate.value[len(CORE):]
            raise OntologyError(found[0], path=file, line=_line(file, q.subject, term, found[1]))


def _refuse_old_form(q: ox.Quad) -> None:
    """An old text form (a literal where the typed form has a node or an IRI) is refused with its new form."""
    term = q.predicate.value[len(CORE):]
    if not isinstance(q.object, ox.Literal) or (term not in TERMS and term not in REFERENCES) or old_forms_read():
        return
    file = graph_file(q.graph_name) if isinstance(q.graph_name, ox.NamedNode) else None
    text = q.object.value
    found = _as_migrate_writes(file, term, text) or old_form(term, text)
    raise OldFormError(f"{_subject_text(q.subject)}{refusal(found)}", term=term, old=text, new=found.new,
                       path=file, line=_line(file, q.subject, term, f'"{text}"'))


def _as_migrate_writes(file: Path | None, term: str, text: str) -> "OldForm | None":
    """The old form as ``pragmata migrate`` finds it in ``file`` (a home's joints from the robot's URDF)."""
    if file is None:
        return None
    from .migrate import find_old_forms
    from .migrate_check import Context, Group
    try:
        ctx = Context(Group("", (file,), ()), verify=False)
        body = file.read_text(encoding="utf-8")
        hits = [f for f in find_old_forms(file, body, chains=ctx.chains(file), iri_of=ctx.iri_of(file, body))
                if f.term == term and f.old == text]
    except (OSError, UnicodeDecodeError):
        return None
    if not hits:
        return None
    return OldForm(term, text, " ".join(hits[0].new.split()), hits[0].reason)


def _core_quads(store: object) -> Iterable[ox.Quad]:
    """The ontology files' ``pc:`` statements that may be wrong (an undeclared term, a literal that is of an
    unread datatype or where a node is needed), in a stable order; the store's SPARQL does the scan, so a
    sound ontology costs one query that returns nothing. The world's own graphs (failure facts, experience,
    a shared world's bookkeeping) are not files and are not scanned."""
    datatypes = ", ".join(f"<{d}>" for d in DATATYPES)
    anywhere = ", ".join(f"pc:{t}" for t in NODE_VALUED_ANYWHERE)
    on_class = ", ".join(f"pc:{t}" for t in NODE_VALUED)
    typed = ", ".join(f"pc:{t}" for t in (*TERMS, *REFERENCES))
    rows = store.query(  # type: ignore[attr-defined]
        f"SELECT ?s ?p ?o ?g WHERE {{ GRAPH ?g {{ ?s ?p ?o }} "
        f"FILTER(STRSTARTS(STR(?g), \"{ONTOLOGY_GRAPH}\") && STRSTARTS(STR(?p), \"{CORE}\")) "
        f"FILTER(NOT EXISTS {{ ?p a ?type }} || (isLiteral(?o) && (DATATYPE(?o) NOT IN ({datatypes}) "
        f"|| ?p IN ({anywhere}) || ?p IN ({typed}) "
        f"|| (?p IN ({on_class}) && isIRI(?s) && STRSTARTS(STR(?s), \"{OBJ}\"))))) }}").rows
    for s, p, o, g in sorted(rows, key=lambda r: tuple(map(str, r))):
        yield ox.Quad(s, p, o, g)


def check_world_terms(kb: "KnowledgeBase", quads: Iterable[ox.Quad], path: Path) -> None:
    """A saved world about to load: no class knowledge, declared ``pc:`` terms, known datatypes.

    :raises WorldError: naming the file and line of the first statement that does not fit.
    """
    known = declared_terms(kb.store)
    for q in quads:
        s = q.subject
        if isinstance(s, ox.NamedNode) and (s.value.startswith(OBJ) or s.value.startswith(CORE)):
            name = shorten(s.value)
            line = term_line(path, name) or term_line(path, f"<{s.value}>")
            raise _located(path, line, f"a saved world states {name} {shorten(q.predicate.value)} "
                           f"{_object_text(q.object)}, a statement about a class or the vocabulary; a saved world "
                           "holds instances, failure facts and experience only: put class knowledge in an ontology "
                           "folder (--ontology DIR), where it is checked like every class")
        if q.predicate.value.startswith(CORE):
            found = _problem(q, known)
            if found is not None:
                term = q.predicate.value[len(CORE):]
                raise _located(path, _line(path, s, term, found[1]), found[0])


def _located(path: Path, line: int | None, message: str) -> WorldError:
    """A :class:`WorldError` whose ``located`` attribute holds ``(path, line, message)`` as data."""
    err = WorldError(f"{where(path, line)}: {message}")
    err.located = (str(path), line, message)  # type: ignore[attr-defined]
    return err


def _object_text(o: object) -> str:
    if isinstance(o, ox.Literal):
        return repr(o.value)
    if isinstance(o, ox.NamedNode):
        return shorten(o.value)
    return "[...]"
