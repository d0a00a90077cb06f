"""The project's IRIs and the prefixes bound by default in every SPARQL query."""

from __future__ import annotations

CORE = "https://w3id.org/pragmata/core#"
OBJ = "https://w3id.org/pragmata/object#"
WORLD = "https://w3id.org/pragmata/world#"
RDF = "http://www.w3.org/1999/02/22-rdf-syntax-ns#"
RDFS = "http://www.w3.org/2000/01/rdf-schema#"
OWL = "http://www.w3.org/2002/07/owl#"
XSD = "http://www.w3.org/2001/XMLSchema#"

#: bound in every query and update unless the text declares the prefix itself
PREFIXES: dict[str, str] = {
    "pc": CORE,
    "p": OBJ,
    "w": WORLD,
    "rdf": RDF,
    "rdfs": RDFS,
    "owl": OWL,
    "xsd": XSD,
}

#: named graph holding failure facts written by grounding (with provenance)
FAILURES_GRAPH = WORLD + "failures"
#: named graph of the parameters that worked, per template and object class (written by runs)
EXPERIENCE_GRAPH = WORLD + "experience"
#: prefix of the named graphs that hold one ontology file each
ONTOLOGY_GRAPH = "https://w3id.org/pragmata/graph/"


def local(iri: str) -> str:
    """The local name of an IRI in one of the project's namespaces (else the IRI)."""
    for ns in (OBJ, WORLD, CORE):
        if iri.startswith(ns):
            return iri[len(ns):]
    return iri


def shorten(iri: str) -> str:
    """``p:bowl`` style for the known namespaces, ``<iri>`` otherwise."""
    for prefix, ns in PREFIXES.items():
        if iri.startswith(ns):
            return f"{prefix}:{iri[len(ns):]}"
    return f"<{iri}>"
