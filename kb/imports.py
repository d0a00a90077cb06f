"""The ontology folder as an OWL project: ontology headers, ``owl:imports`` and the XML catalog.

Every ontology file has an ``owl:Ontology`` header (IRI, version, the
``owl:imports`` of what it uses); ``ontology/pragmata.ttl`` is the root that
imports the rest; ``ontology/catalog-v001.xml`` (Protégé's format, OASIS XML
Catalogs) maps each ontology IRI to its file, so imports resolve offline.

:func:`import_closure` follows the imports from a root through the catalog,
as Protégé does, and returns the files in load order (imported before
importing). The kb itself still loads every ``*.ttl`` of a folder
(:func:`kb.ontology.ontology_files`); :mod:`kb.owl` uses the closure so that
``pragmata check`` reasons over the same root.

The catalog is read with the standard library's ElementTree: it is the
project's own packaged file, a few lines long.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import pyoxigraph as ox

from .errors import OntologyError
from .locate import text_line
from .namespaces import OWL, RDF
from .ontology import PACKAGED_ONTOLOGY

__all__ = ["CATALOG_NAME", "ROOT_ONTOLOGY", "Header", "import_closure", "read_catalog", "read_header"]

#: the root ontology of the packaged folder
ROOT_ONTOLOGY = PACKAGED_ONTOLOGY / "pragmata.ttl"
#: the catalog's file name, as Protégé writes and looks for it
CATALOG_NAME = "catalog-v001.xml"
_CATALOG_NS = "{urn:oasis:names:tc:entity:xmlns:xml:catalog}"
_TYPE = ox.NamedNode(RDF + "type")
_ONTOLOGY = ox.NamedNode(OWL + "Ontology")
_IMPORTS = ox.NamedNode(OWL + "imports")
_VERSION_IRI = ox.NamedNode(OWL + "versionIRI")


@dataclass(frozen=True)
class Header:
    """An ontology file's ``owl:Ontology`` header.

    :param path: the file
    :param iri: the ontology IRI
    :param version_iri: its ``owl:versionIRI`` (``None`` if absent)
    :param imports: the IRIs it imports, in sorted order
    """

    path: Path
    iri: str
    version_iri: str | None
    imports: tuple[str, ...]


def read_catalog(folder: Path = PACKAGED_ONTOLOGY) -> dict[str, Path]:
    """Ontology IRI -> file, from ``folder/catalog-v001.xml`` (``<uri name=IRI uri=FILE>`` entries).

    :raises OntologyError: if the catalog is missing or malformed, or names a file that does not exist
    """
    path = folder / CATALOG_NAME
    try:
        tree = ET.parse(path)
    except OSError as e:
        raise OntologyError(f"cannot read the ontology catalog: {e.strerror}", path=path) from None
    except ET.ParseError as e:
        raise OntologyError(f"malformed XML catalog: {e}", path=path, line=e.position[0]) from None
    out: dict[str, Path] = {}
    for el in tree.getroot().iter(f"{_CATALOG_NS}uri"):
        name, uri = el.get("name"), el.get("uri")
        if not name or not uri:
            raise OntologyError("a catalog <uri> entry needs both name= and uri=", path=path)
        file = (folder / uri).resolve()
        if not file.is_file():
            raise OntologyError(f"catalog maps {name} to {uri}, which does not exist", path=path,
                                line=text_line(path, f'name="{name}"'))
        out[name] = file
    return out


def read_header(path: Path) -> Header:
    """The ``owl:Ontology`` header of a Turtle file.

    :raises OntologyError: if the file has no header or more than one
    """
    try:
        triples = list(ox.parse(path=str(path), format=ox.RdfFormat.TURTLE, base_iri=path.resolve().as_uri()))
    except (OSError, SyntaxError) as e:
        raise OntologyError(f"cannot read ontology file: {e}", path=path) from None
    subjects = sorted({t.subject.value for t in triples if t.predicate == _TYPE and t.object == _ONTOLOGY
                       and isinstance(t.subject, ox.NamedNode)})
    if len(subjects) != 1:
        what = "no owl:Ontology header" if not subjects else f"{len(subjects)} owl:Ontology headers"
        raise OntologyError(f"{what} (each ontology file declares exactly one: <IRI> a owl:Ontology ; "
                            "owl:versionIRI ... ; owl:imports ...)", path=path)
    iri = subjects[0]
    node = ox.NamedNode(iri)
    imports = sorted(t.object.value for t in triples if t.subject == node and t.predicate == _IMPORTS)
    versions = [t.object.value for t in triples if t.subject == node and t.predicate == _VERSION_IRI]
    return Header(path, iri, versions[0] if versions else None, tuple(imports))


def import_closure(root: Path = ROOT_ONTOLOGY, catalog: dict[str, Path] | None = None) -> list[Header]:
    """The root and everything it imports, through the catalog, imported files first (depth-first).

    :raises OntologyError: for an import the catalog does not map (naming the importing file and line),
        a header that disagrees with the catalog, or an import cycle
    """
    cat = read_catalog(root.parent) if catalog is None else catalog
    done: dict[str, Header] = {}
    order: list[Header] = []
    visiting: list[str] = []

    def visit(path: Path) -> Header:
        header = read_header(path)
        if header.iri in done:
            return done[header.iri]
        if header.iri in visiting:
            raise OntologyError(f"import cycle: {' -> '.join([*visiting, header.iri])}", path=path)
        mapped = cat.get(header.iri)
        if mapped is not None and mapped != path.resolve():
            raise OntologyError(f"the catalog maps {header.iri} to {mapped}, but this file declares it", path=path)
        visiting.append(header.iri)
        for iri in header.imports:
            target = cat.get(iri)
            if target is None:
                raise OntologyError(f"owl:imports <{iri}> is not in {CATALOG_NAME} (add a <uri name=... uri=...> "
                                    "entry for the file that declares it)", path=path,
                                    line=text_line(path, f"<{iri}>"))
            child = visit(target)
            if child.iri != iri:
                raise OntologyError(f"the catalog maps {iri} to {target}, whose header says {child.iri}",
                                    path=path, line=text_line(path, f"<{iri}>"))
        visiting.pop()
        done[header.iri] = header
        order.append(header)
        return header

    visit(root.resolve())
    return order
