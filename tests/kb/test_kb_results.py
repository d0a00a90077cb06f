"""SPARQL results in the W3C formats (:mod:`kb.results`): structure and round trip of every term kind."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pyoxigraph as ox
import pytest

from kb import KnowledgeBase, QueryError
from kb.results import RESULTS_FORMATS, ResultFormatError, write_results

SCHEMA = json.loads((Path(__file__).resolve().parent.parent / "fixtures" / "kb" / "schemas" /
                     "sparql-results-json.schema.json").read_text())

#: one row holding every kind of term: an IRI and a string that reads the same, unbound and empty,
#: typed numbers, a language-tagged string, a blank node
KINDS = """SELECT ?iri ?str ?unbound ?empty ?int ?dbl ?dec ?lang ?bnode WHERE {
  BIND(p:_bottle AS ?iri) BIND("p:_bottle" AS ?str) BIND("" AS ?empty)
  BIND(3 AS ?int) BIND(2.5e0 AS ?dbl) BIND(0.25 AS ?dec) BIND("Flasche"@de AS ?lang) BIND(BNODE() AS ?bnode)
  OPTIONAL { ?iri p:no_such_property ?unbound }
}"""
#: real data: classes with their labels and masses (OPTIONAL: some have none)
DATA = """SELECT ?c ?label ?mass WHERE { ?c rdfs:subClassOf* p:_container OPTIONAL { ?c rdfs:label ?label }
  OPTIONAL { ?c pc:mass ?mass } } ORDER BY ?c"""


def _terms(fmt: str, data: bytes) -> tuple[list[str], list[list[object]]]:
    parsed = ox.parse_query_results(data, format=RESULTS_FORMATS[fmt])
    assert isinstance(parsed, ox.QuerySolutions)
    names = [v.value for v in parsed.variables]
    return names, [[sol[v] for v in names] for sol in parsed]


def test_json_validates_against_the_w3c_structure(kb: KnowledgeBase) -> None:
    for query in (KINDS, DATA):
        jsonschema.validate(json.loads(write_results(kb.store, query, "json")), SCHEMA)
    doc = json.loads(write_results(kb.store, "ASK { p:_bottle rdfs:subClassOf* p:_container }", "json"))
    jsonschema.validate(doc, SCHEMA)
    assert doc == {"head": {}, "boolean": True}


def test_schema_rejects_what_is_not_the_format() -> None:
    bad = [
        {"head": {"vars": ["x"]}, "results": {"bindings": [{"x": "p:_bottle"}]}},           # a bare string
        {"head": {"vars": ["x"]}, "results": {"bindings": [{"x": {"type": "iri", "value": "a"}}]}},
        {"head": {"vars": ["x"]}, "results": {"bindings": [{"x": {"type": "literal", "value": "a",
                                                                 "xml:lang": "de", "datatype": "x"}}]}},
        {"head": {}, "boolean": "true"},
        [{"x": "p:_bottle"}],                                                                 # the old output
    ]
    for doc in bad:
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(doc, SCHEMA)


def test_json_keeps_every_term_kind(kb: KnowledgeBase) -> None:
    doc = json.loads(write_results(kb.store, KINDS, "json"))
    (row,) = doc["results"]["bindings"]
    assert doc["head"]["vars"] == ["iri", "str", "unbound", "empty", "int", "dbl", "dec", "lang", "bnode"]
    assert row["iri"] == {"type": "uri", "value": "https://w3id.org/pragmata/object#_bottle"}
    assert row["str"] == {"type": "literal", "value": "p:_bottle"}
    assert "unbound" not in row and row["empty"] == {"type": "literal", "value": ""}
    assert row["int"]["datatype"] == "http://www.w3.org/2001/XMLSchema#integer" and row["int"]["value"] == "3"
    assert row["dbl"]["datatype"] == "http://www.w3.org/2001/XMLSchema#double"
    assert row["dec"]["datatype"] == "http://www.w3.org/2001/XMLSchema#decimal"
    assert row["lang"] == {"type": "literal", "value": "Flasche", "xml:lang": "de"}
    assert row["bnode"]["type"] == "bnode"


@pytest.mark.parametrize("fmt", ["json", "xml", "tsv"])
def test_lossless_formats_round_trip_to_the_same_terms(kb: KnowledgeBase, fmt: str) -> None:
    for query in (KINDS, DATA):
        expected = kb.query(query)
        names, rows = _terms(fmt, write_results(kb.store, query, fmt))
        assert names == list(expected.variables)
        assert len(rows) == len(expected.rows)
        for got, want in zip(rows, expected.rows):
            for g, w in zip(got, want):
                if isinstance(w, ox.BlankNode):
                    assert isinstance(g, ox.BlankNode)  # a blank node's label is local to the document
                else:
                    assert g == w


def test_csv_is_the_lossy_w3c_csv(kb: KnowledgeBase) -> None:
    data = write_results(kb.store, KINDS, "csv")
    header, row, end = data.split(b"\r\n")
    assert header == b"iri,str,unbound,empty,int,dbl,dec,lang,bnode" and end == b""
    cells = row.split(b",")
    assert cells[:5] == [b"https://w3id.org/pragmata/object#_bottle", b"p:_bottle", b"", b"", b"3"]
    assert cells[7] == b"Flasche" and cells[8].startswith(b"_:")


def test_ask_is_a_boolean_document(kb: KnowledgeBase) -> None:
    xml = write_results(kb.store, "ASK { p:_bottle rdfs:subClassOf p:_bottle }", "xml")
    parsed = ox.parse_query_results(xml, format=ox.QueryResultsFormat.XML)
    assert isinstance(parsed, ox.QueryBoolean) and not bool(parsed)
    for fmt in ("csv", "tsv", "turtle"):
        with pytest.raises(ResultFormatError, match="use --format json or xml") as info:
            write_results(kb.store, "ASK {}", fmt)
        assert info.value.kind == "ask" and info.value.fmt == fmt


def test_construct_is_rdf(kb: KnowledgeBase) -> None:
    query = "CONSTRUCT { ?c rdfs:subClassOf p:_container ; rdfs:label ?l } WHERE { ?c rdfs:subClassOf p:_container ; " \
            "rdfs:label ?l }"
    expected = {ox.Triple(*t) for t in kb.query(query).triples}
    assert expected
    for fmt, rdf in (("turtle", ox.RdfFormat.TURTLE), ("ntriples", ox.RdfFormat.N_TRIPLES)):
        data = write_results(kb.store, query, fmt)
        assert {q.triple for q in ox.parse(data, format=rdf)} == expected
    assert b"@prefix p:" in write_results(kb.store, query, "turtle")
    with pytest.raises(ResultFormatError, match="use --format turtle or ntriples"):
        write_results(kb.store, query, "json")
    with pytest.raises(ResultFormatError, match="SELECT results cannot be written as turtle"):
        write_results(kb.store, KINDS, "turtle")


def test_errors_stay_query_errors(kb: KnowledgeBase) -> None:
    with pytest.raises(QueryError, match="line 1"):
        write_results(kb.store, "SELECT ?x WHERE { ?x ", "json")
    with pytest.raises(QueryError, match="unknown result format 'yaml'"):
        write_results(kb.store, "ASK {}", "yaml")
