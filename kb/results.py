"""SPARQL results in the W3C formats, written by pyoxigraph.

- SELECT and ASK: SPARQL 1.1 Query Results JSON, XML, CSV and TSV
  (:data:`RESULTS_FORMATS`). CSV and TSV define no form for a boolean, so an
  ASK result is only written as JSON or XML (``{"head": {}, "boolean": true}``).
- CONSTRUCT (and DESCRIBE): RDF, as Turtle (with the project's prefixes) or
  N-Triples (:data:`RDF_FORMATS`).

Every term keeps its kind: an IRI is ``{"type": "uri", "value": <full IRI>}``,
a string is a literal, an unbound variable is absent from its binding, a
number keeps its datatype and a string its language tag.
"""

from __future__ import annotations

from typing import Any

import pyoxigraph as ox

from .errors import QueryError
from .namespaces import PREFIXES
from .store import Store

__all__ = ["FORMATS", "RDF_FORMATS", "RESULTS_FORMATS", "ResultFormatError", "write_results"]

#: name -> pyoxigraph format of SELECT/ASK results
RESULTS_FORMATS: dict[str, ox.QueryResultsFormat] = {
    "json": ox.QueryResultsFormat.JSON,
    "xml": ox.QueryResultsFormat.XML,
    "csv": ox.QueryResultsFormat.CSV,
    "tsv": ox.QueryResultsFormat.TSV,
}
#: name -> pyoxigraph format of CONSTRUCT results
RDF_FORMATS: dict[str, ox.RdfFormat] = {"turtle": ox.RdfFormat.TURTLE, "ntriples": ox.RdfFormat.N_TRIPLES}
FORMATS = tuple(RESULTS_FORMATS) + tuple(RDF_FORMATS)
_BOOLEAN_FORMATS = ("json", "xml")


class ResultFormatError(QueryError):
    """The query's kind of result has no form in the format asked for.

    :param kind: ``select``, ``ask`` or ``construct``
    :param fmt: the format asked for
    :param valid: the formats that would do
    """

    def __init__(self, kind: str, fmt: str, valid: tuple[str, ...]) -> None:
        self.kind, self.fmt, self.valid = kind, fmt, valid
        what = {"select": "SELECT results", "ask": "an ASK result (a boolean)",
                "construct": "CONSTRUCT results (RDF)"}[kind]
        super().__init__(f"{what} cannot be written as {fmt}; use --format {' or '.join(valid)}")


def write_results(store: Store, text: str, fmt: str) -> bytes:
    """Run ``text`` on ``store`` and return its result in the format ``fmt`` (a key of :data:`FORMATS`).

    :raises ResultFormatError: when the result's kind has no form in ``fmt``
    :raises QueryError: for a bad query or an unknown format
    """
    if fmt not in FORMATS:
        raise QueryError(f"unknown result format {fmt!r}; valid formats: {', '.join(FORMATS)}")

    def write(res: Any) -> bytes:
        if isinstance(res, ox.QueryBoolean):
            if fmt not in _BOOLEAN_FORMATS:
                raise ResultFormatError("ask", fmt, _BOOLEAN_FORMATS)
            return res.serialize(format=RESULTS_FORMATS[fmt]) or b""
        if isinstance(res, ox.QuerySolutions):
            if fmt not in RESULTS_FORMATS:
                raise ResultFormatError("select", fmt, tuple(RESULTS_FORMATS))
            return res.serialize(format=RESULTS_FORMATS[fmt]) or b""
        if fmt not in RDF_FORMATS:
            raise ResultFormatError("construct", fmt, tuple(RDF_FORMATS))
        prefixes = PREFIXES if fmt == "turtle" else None
        return ox.serialize(list(res), format=RDF_FORMATS[fmt], prefixes=prefixes) or b""

    return store.run_query(text, write)
