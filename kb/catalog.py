"""Reading what the ontology declares beyond classes: action templates, predicates (robots: :mod:`kb.robots`).

:class:`~kb.knowledge.KnowledgeBase` exposes these as methods; the functions
here do the SPARQL and the validation (an unknown owner class, a malformed
manipulator) with the file and line of the offending statement.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import pyoxigraph as ox

from .errors import OntologyError
from .locate import statement_line, text_line
from .namespaces import OBJ
from .ontology import closest, graph_file

from .records import PredicateRecord, TemplateRecord, TemplateUse

if TYPE_CHECKING:
    from .knowledge import KnowledgeBase

__all__ = ["read_predicates", "read_templates", "templates_for"]

_TEMPLATES = """
SELECT ?t ?owner ?action ?body ?header ?g WHERE {
  GRAPH ?g { ?t a pc:ActionTemplate ; pc:templateOf ?owner ; pc:header ?header . }
  OPTIONAL { ?t pc:action ?action } OPTIONAL { ?t pc:body ?body }
} ORDER BY ?t
"""

_PREDICATES = """
SELECT ?prop ?sig ?g (GROUP_CONCAT(STR(?f); separator=" ") AS ?forbids)
       (GROUP_CONCAT(STR(?q); separator=" ") AS ?obstacleFor) (SAMPLE(?u) AS ?unless) WHERE {
  GRAPH ?g { ?prop pc:predicate ?sig }
  OPTIONAL { ?prop pc:forbids ?f }
  OPTIONAL { ?prop pc:obstacleFor ?q }
  OPTIONAL { ?prop pc:unless ?u }
} GROUP BY ?prop ?sig ?g ORDER BY ?prop
"""


def _local(iri: str) -> str:
    return iri[len(OBJ):] if iri.startswith(OBJ) else iri


def read_templates(kb: "KnowledgeBase") -> list[TemplateRecord]:
    """Every ``pc:ActionTemplate`` with its owner, action name, body name and header text.

    :raises OntologyError: if a template belongs to a class the ontology lacks.
    """
    out = []
    for t, owner, action, body, header, g in kb.store.query(_TEMPLATES).rows:
        file = graph_file(g)
        name = kb.names.local(t.value)
        subj = kb.names.curie(name)
        line = statement_line(file, subj, "pc:header") if file else None
        owner_name = kb.names.local(owner.value)
        if owner_name not in kb.classes:
            raise OntologyError(f"template {name} belongs to unknown class {owner_name!r}"
                                f"{closest(owner_name, kb.classes)}",
                                path=file, line=statement_line(file, subj, "pc:templateOf") if file else None)
        out.append(TemplateRecord(
            name=name, owner=owner_name,
            action=action.value if action is not None else name.rsplit(".", 1)[-1],
            body="" if body is None else body.value if isinstance(body, ox.Literal) else kb._reference(body),
            header=header.value, file=file, line=line, header_line=line,
        ))
    return out


def templates_for(kb: "KnowledgeBase", cls: str) -> list[TemplateUse]:
    """The templates a class has, inherits, and those its own or nearer ones override.

    For each action name the template of the most specific class in the
    ancestor chain wins; the others with that name are ``overridden``.
    Ordered by action name, the winner first.
    """
    chain = kb.ancestors(cls)
    mine = [t for t in kb.templates() if t.owner in chain]
    by_action: dict[str, list[TemplateRecord]] = {}
    for t in sorted(mine, key=lambda t: (chain.index(t.owner), t.name)):
        by_action.setdefault(t.action, []).append(t)
    out: list[TemplateUse] = []
    for action in sorted(by_action):
        winner, *hidden = by_action[action]
        status = "own" if winner.owner == cls else "inherited"
        out.append(TemplateUse(winner, status, overrides=tuple(h.name for h in hidden)))
        out.extend(TemplateUse(h, "overridden", overridden_by=winner.name) for h in hidden)
    return out


def read_predicates(kb: "KnowledgeBase") -> list[PredicateRecord]:
    """Every OWL property marked with a ``pc:predicate`` signature."""
    out = []
    for prop, sig, g, forbids, obstacle_for, unless in kb.store.query(_PREDICATES).rows:
        file = graph_file(g)
        if not prop.value.startswith(OBJ):
            raise OntologyError(f"predicate <{prop.value}>: predicates are declared in the object namespace "
                                f"p: <{OBJ}> (the world graph stores facts as p: triples); classes and templates "
                                "may use a namespace of their own", path=file,
                                line=text_line(file, prop.value.rsplit("#", 1)[-1].rsplit("/", 1)[-1]) if file else None)
        name = _local(prop.value)
        fb = tuple(sorted({_local(f) for f in (forbids.value.split() if forbids is not None else [])}))
        ob = tuple(sorted({_local(f) for f in (obstacle_for.value.split() if obstacle_for is not None else [])}))
        derived = unless.value.rsplit("#", 1)[-1] if unless is not None else None
        out.append(PredicateRecord(name, sig.value, fb, file,
                                   statement_line(file, f"p:{name}", "pc:predicate") if file else None, ob, derived))
    return out
