"""The bridge to owlready2: OWL classes as Python classes, and the HermiT reasoner.

owlready2 cannot read Turtle, so the store's graphs are handed over as
N-Triples. The packaged ontology goes over as Protégé would open it: the root
``ontology/pragmata.ttl`` and its imports, resolved through
``ontology/catalog-v001.xml`` (:mod:`kb.imports`), one owlready2 ontology per
file with its own header, imported files loaded first (so owlready2 never
tries to download an import). Everything else the kb holds (files of extra
folders, files of the packaged folder the root does not import, the world and
failure graphs) goes into one more ontology that imports the root, without
``owl:imports`` and headers. :func:`owl_world` returns the object namespace of
the fresh owlready2 world: ``onto._squeeze_bottle`` is a Python class and
``issubclass`` works.
:func:`check_owl` runs HermiT (Java) and reports consistency, unsatisfiable
classes, inferred subclass relations and class memberships.
"""

from __future__ import annotations

import io
import shutil
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import owlready2
import pyoxigraph as ox

from .errors import ReasonerError
from .imports import ROOT_ONTOLOGY, import_closure
from .namespaces import OBJ, ONTOLOGY_GRAPH, OWL, RDF, WORLD

if TYPE_CHECKING:
    from .knowledge import KnowledgeBase

__all__ = ["JAVA_HINT", "OwlReport", "check_owl", "java_available", "owl_world", "to_ntriples"]

#: how to get Java where it is missing (Debian/Ubuntu)
JAVA_HINT = "install it with: apt-get install -y default-jre-headless"
KB_ONTOLOGY = "https://w3id.org/pragmata/kb#"
_IMPORTS = ox.NamedNode(OWL + "imports")
_TYPE = ox.NamedNode(RDF + "type")
_ONTOLOGY = ox.NamedNode(OWL + "Ontology")


def _root_graphs(kb: "KnowledgeBase") -> list[tuple[str, ox.NamedNode]]:
    """(ontology IRI, store graph) of the root's import closure, imported first; files the kb did not load are left out."""
    loaded = {f.resolve(): f for f in kb.files}
    out = []
    for header in import_closure(ROOT_ONTOLOGY):
        if header.path.resolve() in loaded:
            out.append((header.iri, ox.NamedNode(ONTOLOGY_GRAPH + header.path.resolve().as_posix().lstrip("/"))))
    return out


def to_ntriples(kb: "KnowledgeBase", *, include_world: bool = True,
                exclude: frozenset[ox.NamedNode] = frozenset()) -> bytes:
    """The ontology graphs (and the world and failure graphs) as one N-Triples document.

    ``owl:imports`` and ``owl:Ontology`` headers are left out, and so are the graphs in ``exclude``.
    """
    quads = kb.store.ox.quads_for_pattern(None, None, None, None)
    headers = {q.subject for q in kb.store.quads(None, _TYPE, _ONTOLOGY)}
    triples = [ox.Triple(q.subject, q.predicate, q.object) for q in quads
               if q.predicate != _IMPORTS and q.subject not in headers and q.graph_name not in exclude
               and (include_world or isinstance(q.graph_name, ox.NamedNode) and
                    q.graph_name.value.startswith("https://w3id.org/pragmata/graph/"))]
    return ox.serialize(triples, format=ox.RdfFormat.N_TRIPLES) or b""


def _graph_ntriples(kb: "KnowledgeBase", graph: ox.NamedNode) -> bytes:
    triples = [ox.Triple(q.subject, q.predicate, q.object) for q in kb.store.quads(g=graph)]
    return ox.serialize(triples, format=ox.RdfFormat.N_TRIPLES) or b""


def owl_world(kb: "KnowledgeBase", *, include_world: bool = True) -> Any:
    """The object namespace ``p:`` of a new owlready2 world holding the knowledge base.

    ``ns = owl_world(kb)``: ``ns._squeeze_bottle`` and ``ns["_object.pick"]``
    are owlready2 entities (classes are Python classes), ``ns.world`` the
    :class:`owlready2.World`, ``ns.ontology`` the kb's ontology (it imports the root), and
    ``ns.world.get_namespace(kb.namespaces.WORLD)`` the instances.

    :param include_world: also hand over the world and failure graphs (instances, facts).
    """
    world = owlready2.World()
    closure = _root_graphs(kb)
    for iri, graph in closure:  # imported files first: owlready2 finds each import loaded already
        world.get_ontology(iri).load(fileobj=io.BytesIO(_graph_ntriples(kb, graph)), format="ntriples")
    onto = world.get_ontology(KB_ONTOLOGY)
    rest = to_ntriples(kb, include_world=include_world, exclude=frozenset(g for _, g in closure))
    onto.load(fileobj=io.BytesIO(rest), format="ntriples")
    if closure:
        onto.imported_ontologies.append(world.get_ontology(closure[-1][0]))
    return onto.get_namespace(OBJ)


def java_available() -> bool:
    """Whether the Java that owlready2 runs HermiT with can be found."""
    return shutil.which(owlready2.JAVA_EXE) is not None


@dataclass(frozen=True)
class OwlReport:
    """What HermiT said about the knowledge base (see :func:`check_owl`)."""

    consistent: bool
    classes: int
    individuals: int
    unsatisfiable: tuple[str, ...] = ()
    inferred_subclasses: tuple[tuple[str, str], ...] = ()  # (class, new superclass)
    inferred_types: tuple[tuple[str, str], ...] = ()  # (instance, new class)
    memberships: tuple[tuple[str, tuple[str, ...]], ...] = ()  # instance -> every class it belongs to
    explanation: str = ""
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        """Consistent and without unsatisfiable classes."""
        return self.consistent and not self.unsatisfiable


def _name(kb: "KnowledgeBase", entity: Any) -> str:
    """A class's pragmata name (``bowl``, ``my.pouch``), an instance's name, else the IRI."""
    iri = entity.iri
    if iri.startswith(WORLD):
        return iri[len(WORLD):]
    return kb.names.local(iri)


def _ours(kb: "KnowledgeBase", entity: Any) -> bool:
    """Whether ``entity`` is in a namespace of object classes (``p:`` or a user's)."""
    iri = getattr(entity, "iri", None)
    return isinstance(iri, str) and kb.names.name(iri) is not None


def _hermit(ns: Any) -> bool:
    """Run HermiT on the namespace's world; ``False`` if the world is inconsistent."""
    try:
        owlready2.sync_reasoner_hermit(ns.world, infer_property_values=False, debug=0)
    except owlready2.OwlReadyInconsistentOntologyError:
        return False
    except owlready2.OwlReadyJavaError as e:
        raise ReasonerError(f"HermiT failed: {str(e).strip()[:2000]}") from None
    except FileNotFoundError:
        raise ReasonerError(f"Java ({owlready2.JAVA_EXE!r}) is needed to run HermiT but was not found; "
                            f"{JAVA_HINT}") from None
    return True


def check_owl(kb: "KnowledgeBase", *, include_world: bool = True) -> OwlReport:
    """Classify the knowledge base with HermiT (through owlready2).

    Inconsistency and unsatisfiable classes are results, not exceptions.
    When the world makes an otherwise consistent ontology inconsistent, the
    report says so and names the instances of unsatisfiable classes.

    :raises ReasonerError: when Java is missing (with how to install it) or HermiT fails.
    """
    if not java_available():
        raise ReasonerError(f"Java ({owlready2.JAVA_EXE!r}) is needed to run HermiT but was not found; {JAVA_HINT}")
    t0 = time.perf_counter()
    ns = owl_world(kb, include_world=include_world)
    world = ns.world
    try:
        classes = [c for c in world.classes() if _ours(kb, c)]
        found = [world[WORLD + name] for name in kb.world.instances()] if include_world else []
        individuals = [i for i in found if i is not None]
        parents_before = {c: {p for p in c.is_a if _ours(kb, p)} for c in classes}
        types_before = {i: {t for t in i.is_a if _ours(kb, t)} for i in individuals}
        if not _hermit(ns):
            explanation = _explain(kb) if include_world else "the ontology itself is inconsistent"
            return OwlReport(False, len(classes), len(individuals), explanation=explanation,
                             seconds=time.perf_counter() - t0)
        unsat = sorted(_name(kb, c) for c in world.inconsistent_classes() if _ours(kb, c))
        new_parents = sorted((_name(kb, c), _name(kb, p)) for c in classes for p in c.is_a
                             if _ours(kb, p) and p not in parents_before[c])
        new_types = sorted((_name(kb, i), _name(kb, t)) for i in individuals for t in i.is_a
                           if _ours(kb, t) and t not in types_before[i])
        members = tuple(sorted((_name(kb, i), tuple(sorted(_name(kb, c) for c in i.INDIRECT_is_a if _ours(kb, c))))
                               for i in individuals))
        return OwlReport(True, len(classes), len(individuals), tuple(unsat), tuple(new_parents), tuple(new_types),
                         members, seconds=time.perf_counter() - t0)
    finally:
        world.close()


def _explain(kb: "KnowledgeBase") -> str:
    """Why the ontology + world is inconsistent: the ontology alone, or instances of unsatisfiable classes."""
    ns = owl_world(kb, include_world=False)
    try:
        if not _hermit(ns):
            return "the ontology itself is inconsistent (without the world)"
        unsat = {_name(kb, c) for c in ns.world.inconsistent_classes() if _ours(kb, c)}
    finally:
        ns.world.close()
    bad = [f"{i} (a {kb.world.class_of(i)})" for i in kb.world.instances()
           if unsat & set(kb.ancestors(kb.world.class_of(i)))]
    if bad:
        return f"instances of unsatisfiable classes: {', '.join(bad)}"
    return "the ontology alone is consistent; the world's instances or facts contradict it"
