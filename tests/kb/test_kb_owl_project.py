"""The ontology folder as an OWL project: headers, one root, a catalog, and every used entity declared.

Generic over every ``*.ttl`` under ``ontology/``: a file added later is checked the same way. For each
file, the entities it uses must be declared in the file or in what it imports (its closure through the
catalog), as Protégé reports undeclared entities when it opens that file alone.
"""

from __future__ import annotations

import io
import shutil
from pathlib import Path

import owlready2
import pytest
import rdflib
from rdflib.namespace import OWL, RDF, RDFS, XSD

from kb import KnowledgeBase, OntologyError
from kb.imports import CATALOG_NAME, ROOT_ONTOLOGY, import_closure, read_catalog, read_header
from kb.ontology import PACKAGED_ONTOLOGY

FILES = sorted(PACKAGED_ONTOLOGY.rglob("*.ttl"))
IDS = [str(f.relative_to(PACKAGED_ONTOLOGY)) for f in FILES]
BUILTIN = tuple(str(ns) for ns in (RDF, RDFS, OWL, XSD))
DECLARATIONS = {OWL.Class, OWL.ObjectProperty, OWL.DatatypeProperty, OWL.AnnotationProperty, OWL.NamedIndividual,
                RDFS.Datatype}


def _graph(path: Path) -> rdflib.Graph:
    g = rdflib.Graph()
    g.parse(path, format="turtle")
    return g


def _closure_graph(path: Path) -> tuple[rdflib.Graph, set[str]]:
    """The union of ``path`` and its imports (through the catalog), and the ontology IRIs in it."""
    g = rdflib.Graph()
    iris: set[str] = set()
    for header in import_closure(path, read_catalog(PACKAGED_ONTOLOGY)):
        g += _graph(header.path)
        iris.add(header.iri)
        if header.version_iri:
            iris.add(header.version_iri)
    return g, iris


@pytest.mark.parametrize("path", FILES, ids=IDS)
def test_every_file_has_a_versioned_header_in_the_catalog(path: Path) -> None:
    header = read_header(path)
    assert header.version_iri and header.version_iri.startswith("https://w3id.org/pragmata/")
    g = _graph(path)
    assert (rdflib.URIRef(header.iri), OWL.versionInfo, None) in g
    assert read_catalog(PACKAGED_ONTOLOGY)[header.iri] == path.resolve()


def test_the_root_imports_every_file() -> None:
    closure = [h.path for h in import_closure(ROOT_ONTOLOGY)]
    assert sorted(closure) == sorted(f.resolve() for f in FILES)
    assert closure[-1] == ROOT_ONTOLOGY.resolve()  # imported files come first
    assert len(read_catalog(PACKAGED_ONTOLOGY)) == len(FILES)


@pytest.mark.parametrize("path", FILES, ids=IDS)
def test_every_used_entity_is_declared_in_the_files_closure(path: Path) -> None:
    closure, ontology_iris = _closure_graph(path)
    declared = {str(s) for s, t in closure.subject_objects(RDF.type) if t in DECLARATIONS}
    annotations = {p for p, t in closure.subject_objects(RDF.type) if t == OWL.AnnotationProperty}
    used = set()
    for s, p, o in _graph(path):
        # the value of an annotation may be any IRI (OWL 2: an annotation value is an IRI, not an entity use):
        # pc:body <...body#object.pick>, pc:measuredOn p:panda
        for term in (s, p) if p in annotations else (s, p, o):
            if isinstance(term, rdflib.URIRef) and not str(term).startswith(BUILTIN):
                used.add(str(term))
    undeclared = sorted(used - declared - ontology_iris)
    assert not undeclared, f"{path.relative_to(PACKAGED_ONTOLOGY)} uses undeclared entities: {undeclared}"


def test_the_root_loads_in_rdflib_and_owlready2(kb: KnowledgeBase) -> None:
    closure = import_closure(ROOT_ONTOLOGY)
    g = rdflib.Graph()
    for header in closure:
        g += _graph(header.path)
    classes = {str(c) for c in g.subjects(RDF.type, OWL.Class)}
    obj = "https://w3id.org/pragmata/object#"
    assert {c[len(obj):] for c in classes if c.startswith(obj)} == set(kb.classes)
    world = owlready2.World()
    try:
        for header in closure:  # imported files first, so owlready2 never goes to the network for an import
            data = _graph(header.path).serialize(format="nt", encoding="utf-8")
            world.get_ontology(header.iri).load(fileobj=io.BytesIO(data), format="ntriples")
        root = world.get_ontology(closure[-1].iri)
        assert len(root.imported_ontologies) == len(read_header(ROOT_ONTOLOGY).imports)
        names = {c.name for c in world.classes() if c.iri.startswith(obj)}
        assert names == set(kb.classes)
        assert world[obj + "_squeeze_bottle"] in world[obj + "ketchup_bottle"].ancestors()
    finally:
        world.close()


def test_headers_do_not_disturb_the_kb(kb: KnowledgeBase) -> None:
    assert all("/" not in c and ":" not in c for c in kb.classes)
    assert "pragmata" not in kb.classes and "robots" not in kb.classes
    assert kb.query("ASK { <https://w3id.org/pragmata> a owl:Ontology }").boolean


def _copy(tmp_path: Path) -> Path:
    folder = tmp_path / "ontology"
    shutil.copytree(PACKAGED_ONTOLOGY, folder)
    return folder


def test_an_import_missing_from_the_catalog_is_located(tmp_path: Path) -> None:
    folder = _copy(tmp_path)
    robots = folder / "robots.ttl"
    robots.write_text(robots.read_text().replace("owl:imports <https://w3id.org/pragmata/object>",
                                                 "owl:imports <https://w3id.org/pragmata/object> ,\n"
                                                 "        <https://w3id.org/pragmata/grippers>"))
    line = robots.read_text().splitlines().index("        <https://w3id.org/pragmata/grippers> .") + 1
    with pytest.raises(OntologyError, match=rf"robots\.ttl:{line}: owl:imports <https://w3id.org/pragmata/grippers> "
                                            rf"is not in {CATALOG_NAME}"):
        import_closure(folder / "pragmata.ttl")


def test_a_file_without_header_is_an_error(tmp_path: Path) -> None:
    folder = _copy(tmp_path)
    (folder / "extra.ttl").write_text("@prefix owl: <http://www.w3.org/2002/07/owl#> .\n"
                                      "<https://w3id.org/pragmata/object#gizmo> a owl:Class .\n")
    with pytest.raises(OntologyError, match=r"extra\.ttl: no owl:Ontology header"):
        read_header(folder / "extra.ttl")


def test_a_catalog_entry_for_a_missing_file_is_an_error(tmp_path: Path) -> None:
    folder = _copy(tmp_path)
    (folder / "objects" / "tools.ttl").unlink()
    with pytest.raises(OntologyError, match=r"catalog-v001\.xml:\d+: catalog maps https://w3id.org/pragmata/objects/"
                                            r"tools to objects/tools\.ttl, which does not exist"):
        read_catalog(folder)
