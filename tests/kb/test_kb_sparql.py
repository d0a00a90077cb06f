"""SPARQL over ontology + world: the four query forms, default prefixes, subclass reasoning, updates."""

from __future__ import annotations

from typing import Callable

import pytest
from kbcases import KB_FIX

from kb import KnowledgeBase, QueryError
from kb.store import is_update


def test_subclass_closure_finds_squeeze_bottle_and_dispenser(kb: KnowledgeBase) -> None:
    text = (KB_FIX / "queries" / "containers.rq").read_text()
    found = kb.query(text).column("c")
    assert {"p:_squeeze_bottle", "p:_dispenser", "p:ketchup_bottle"} <= set(found)
    assert "p:tray" not in found


def test_select_with_default_prefixes(fresh_kb: Callable[..., KnowledgeBase]) -> None:
    k = fresh_kb("pick_and_place")
    res = k.query("SELECT ?o WHERE { ?o a/rdfs:subClassOf* p:_bottle ; p:on ?t . ?t a p:tray }")
    assert res.kind == "select" and res.variables == ("o",)
    assert res.values() == [{"o": "w:big_bottle"}]


def test_types_need_the_subclass_walk(fresh_kb: Callable[..., KnowledgeBase]) -> None:
    k = fresh_kb("pick_and_place")
    assert not k.query("ASK { w:small_bottle a p:_container }").boolean  # no store infers types
    assert k.query("ASK { w:small_bottle a/rdfs:subClassOf* p:_container }").boolean


def test_construct(fresh_kb: Callable[..., KnowledgeBase]) -> None:
    k = fresh_kb("pick_and_place")
    res = k.query("CONSTRUCT { ?t p:holds ?o } WHERE { ?o p:on ?t }")
    assert res.kind == "construct" and len(res.triples) == 3
    assert "w:tray p:holds w:big_bottle" in res.turtle()


def test_templates_are_queryable(kb: KnowledgeBase) -> None:
    res = kb.query("""SELECT ?t WHERE { ?t a pc:ActionTemplate ; pc:templateOf ?c ; pc:action "serve" .
                                        ?c rdfs:subClassOf* p:_container } ORDER BY ?t""")
    assert res.column("t") == ["p:_dispenser.serve", "p:_squeeze_bottle.serve"]


def test_update_edits_the_world(fresh_kb: Callable[..., KnowledgeBase]) -> None:
    k = fresh_kb("pick_and_place")
    gen = k.generation
    k.update("DELETE DATA { w:small_bottle p:on w:table } ; INSERT DATA { w:small_bottle p:on w:tray }")
    assert k.world.holds("on", "small_bottle", "tray") and not k.world.holds("on", "small_bottle", "table")
    assert k.generation == gen  # the ontology did not change


def test_failed_update_changes_nothing(fresh_kb: Callable[..., KnowledgeBase]) -> None:
    k = fresh_kb("pick_and_place")
    before = sorted(map(str, k.store.ox))
    with pytest.raises(QueryError, match="SPARQL update failed, nothing was changed"):
        k.update("INSERT DATA { w:extra a p:small_bottle } ; LOAD <file:///nonexistent>")
    assert sorted(map(str, k.store.ox)) == before and not k.world.has("extra")
    with pytest.raises(QueryError, match="SPARQL update rejected, nothing was changed"):
        k.update("DELETE DATA { w:tray p:on w:table } ; INSERT DATA { w:mug a p:smal_bottle }")
    assert sorted(map(str, k.store.ox)) == before


def test_update_of_a_named_graph_is_validated_and_rolled_back(fresh_kb: Callable[..., KnowledgeBase]) -> None:
    k = fresh_kb()
    # an ontology file's graph, one that names the object namespace p: (errors write IRIs with its prefixes)
    graph = next(q.graph_name for q in k.store.quads(None, None, None, None)
                 if q.graph_name.value.endswith("/ontology/families.ttl"))
    before = len(k.store)
    with pytest.raises(QueryError, match=r"rejected, nothing was changed: .*derives from unknown class p:_nothing"):
        k.update(f"INSERT DATA {{ GRAPH <{graph.value}> {{ p:cup a owl:Class ; rdfs:subClassOf p:_nothing }} }}")
    assert len(k.store) == before and "cup" not in k.classes
    gen = k.generation
    k.update(f"INSERT DATA {{ GRAPH <{graph.value}> {{ p:cup a owl:Class ; rdfs:subClassOf p:_vessel }} }}")
    assert k.is_subclass("cup", "_container") and k.generation > gen


@pytest.mark.parametrize("text, expected", [
    ("SELECT * WHERE { ?s ?p ?o }", False),
    ("PREFIX ex: <http://ex/>\n# comment\nINSERT DATA { ex:a ex:b ex:c }", True),
    ("  delete where { ?s ?p ?o }", True),
    ("ASK { ?s ?p ?o }", False),
    ("WITH <http://g> DELETE { ?s ?p ?o } WHERE { ?s ?p ?o }", True),
])
def test_is_update(text: str, expected: bool) -> None:
    assert is_update(text) is expected


def test_unknown_result_column(kb: KnowledgeBase) -> None:
    with pytest.raises(QueryError, match=r"no variable \?y in the result \(variables: x\)"):
        kb.query("SELECT ?x WHERE { ?x a owl:Class } LIMIT 1").column("y")
