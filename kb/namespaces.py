"""The project's IRIs, the prefixes bound by default in every SPARQL query, and class names.

A functional object class of the packaged namespace ``p:`` is named by its local
name (``bowl``). A user's ontology may put its classes into a namespace of its
own (``@prefix my: <http://example.org/mylab#>``); such a class is named
``prefix.local`` (``my.squeezer``), with the prefix the declaring file binds.
Scenes, commands, PDDL and saved worlds use these names; :class:`ClassNames`
maps them to IRIs and back, so two namespaces may share a local name
(``mustard_bottle`` and ``my.mustard_bottle``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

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


def shorten(iri: str, prefixes: dict[str, str] | None = None) -> str:
    """``p:bowl`` style for the known namespaces (``prefixes``, default :data:`PREFIXES`), ``<iri>`` otherwise."""
    for prefix, ns in (PREFIXES if prefixes is None else prefixes).items():
        if iri.startswith(ns):
            return f"{prefix}:{iri[len(ns):]}"
    return f"<{iri}>"


#: namespaces that never hold functional object classes
RESERVED = (CORE, WORLD, RDF, RDFS, OWL, XSD)


@dataclass
class ClassNames:
    """Names of object classes (and of templates) to IRIs and back: ``p:`` and users' namespaces.

    :param prefixes: a user namespace's prefix -> its IRI (``{"my": "http://example.org/mylab#"}``)
    """

    prefixes: dict[str, str] = field(default_factory=dict)

    def name(self, iri: str) -> str | None:
        """``bowl`` for ``p:bowl``, ``my.squeezer`` for a user namespace's IRI, ``None`` for any other IRI."""
        if iri.startswith(OBJ):
            return iri[len(OBJ):]
        best = ""
        for prefix, ns in self.prefixes.items():
            if iri.startswith(ns) and len(ns) > len(self.prefixes.get(best, "")):
                best = prefix
        return f"{best}.{iri[len(self.prefixes[best]):]}" if best else None

    def iri(self, name: str) -> str:
        """The IRI of a class or template name (the inverse of :meth:`name`)."""
        head, dot, rest = name.partition(".")
        if dot and head in self.prefixes:
            return self.prefixes[head] + rest
        return OBJ + name

    def curie(self, name: str) -> str:
        """How a Turtle file writes the name: ``p:bowl``, ``my:squeezer``."""
        head, dot, rest = name.partition(".")
        if dot and head in self.prefixes:
            return f"{head}:{rest}"
        return f"p:{name}"

    def local(self, iri: str) -> str:
        """:meth:`name`, or the IRI itself when it is in no class namespace."""
        found = self.name(iri)
        return iri if found is None else found
