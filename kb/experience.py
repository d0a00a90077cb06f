"""The experience graph: the alternatives tried, how they went, per template and object class.

One ``pc:Experience`` node per alternative a successful run tried — the ones
executed, and those that failed (``pc:outcome "failed"``, ``pc:op``) or led
nowhere (``pc:outcome "dead_end"``) — in the named graph
:data:`~kb.namespaces.EXPERIENCE_GRAPH`::

    w:experience_3_9f2c… a pc:Experience ; pc:template p:_object.pick ; pc:class p:small_bottle ;
        pc:alternative "grasp ring_180" ; pc:param w:experience_3_9f2c…_param1 ;
        pc:args "small_bottle right_arm table" ; pc:seed 0 ; pc:run "…" .
    w:experience_3_9f2c…_param1 pc:name "grasp" ; pc:value "ring_180" .

Parameters are nodes, one per parameter (:func:`kb.worldnodes.param_quads`: a
number is an ``xsd:decimal`` or ``xsd:integer``, a list one node per item with
``pc:index``); the seed is an ``xsd:integer``. :class:`~kb.records.ExperienceRecord`
still hands the parameters to Python as JSON text (sorted keys).

Nodes are numbered in the order written, and named by the number and the run
(``w:experience_3_<run>``): two robots that write at once make distinct nodes,
which a shared world merges (:mod:`kb.commits`). :func:`read` gives the most
recent first (by number, then name).
"""

from __future__ import annotations

import json
import uuid
from typing import TYPE_CHECKING

import pyoxigraph as ox

from . import worldnodes
from .namespaces import CORE, EXPERIENCE_GRAPH, RDF, WORLD, XSD
from .records import ExperienceRecord

if TYPE_CHECKING:
    from .world import World

__all__ = ["order_number", "read", "write"]

GRAPH = ox.NamedNode(EXPERIENCE_GRAPH)
TYPE = ox.NamedNode(RDF + "type")
KIND = ox.NamedNode(CORE + "Experience")
_P = {n: ox.NamedNode(CORE + n) for n in ("template", "class", "alternative", "args", "seed", "run",
                                           "outcome", "op", "attempt")}
PARAM = ox.NamedNode(CORE + "param")
_INTEGER = ox.NamedNode(XSD + "integer")


def order_number(iri: str) -> int:
    """The order number of ``w:experience_N`` or ``w:experience_N_RUN``."""
    parts = iri.rsplit("#", 1)[-1].rsplit("/", 1)[-1].split("_")
    return int(parts[1]) if len(parts) > 1 and parts[1].isdigit() else 0


def write(world: "World", records: list[ExperienceRecord]) -> None:
    """Add ``records`` as new ``pc:Experience`` nodes, in one batch."""
    store = world.kb.store
    n = max((order_number(q.subject.value) for q in store.quads(None, TYPE, KIND, GRAPH)
             if isinstance(q.subject, ox.NamedNode)), default=0)
    quads = []
    mark = uuid.uuid4().hex[:8]
    for k, r in enumerate(records, start=n + 1):
        run = "".join(c for c in r.run if c.isalnum())[:16] or mark
        node = ox.NamedNode(f"{WORLD}experience_{k}_{run}")
        lit = ox.Literal
        quads += [ox.Quad(node, TYPE, KIND, GRAPH),
                  ox.Quad(node, _P["template"], ox.NamedNode(world.kb.names.iri(r.template)), GRAPH),
                  ox.Quad(node, _P["class"], ox.NamedNode(world.kb.names.iri(r.cls)), GRAPH),
                  ox.Quad(node, _P["alternative"], lit(r.alternative), GRAPH),
                  *worldnodes.param_quads(node, json.loads(r.params or "{}"), GRAPH),
                  ox.Quad(node, _P["args"], lit(" ".join(r.args)), GRAPH)]
        if r.seed is not None:
            quads.append(ox.Quad(node, _P["seed"], lit(str(int(r.seed)), datatype=_INTEGER), GRAPH))
        if r.run:
            quads.append(ox.Quad(node, _P["run"], lit(r.run), GRAPH))
        if r.outcome != "ok":  # a record without pc:outcome is a success (older worlds have only those)
            quads.append(ox.Quad(node, _P["outcome"], lit(r.outcome), GRAPH))
        for name in ("op", "attempt"):
            if getattr(r, name):
                quads.append(ox.Quad(node, _P[name], lit(getattr(r, name)), GRAPH))
    store.add(quads)


def read(world: "World", template: str | None = None, cls: str | None = None) -> list[ExperienceRecord]:
    """The experience records (of ``template`` and ``cls`` if given), most recent first."""
    store = world.kb.store
    out: list[tuple[int, ExperienceRecord]] = []
    by_node: dict[str, dict[str, list[object]]] = {}
    for q in store.quads(None, None, None, GRAPH):
        if q.predicate.value.startswith(CORE) and isinstance(q.subject, (ox.NamedNode, ox.BlankNode)):
            by_node.setdefault(q.subject.value, {}).setdefault(q.predicate.value[len(CORE):], []).append(q.object)
    for q in store.quads(None, TYPE, KIND, GRAPH):
        node = q.subject
        if not isinstance(node, ox.NamedNode):
            continue
        props: dict[str, str] = {}
        mine = by_node.get(node.value, {})
        for name in _P:
            vals = mine.get(name, [])
            if vals and isinstance(vals[0], (ox.NamedNode, ox.Literal)):
                props[name] = vals[0].value
        params = worldnodes.read_params(by_node.get(p.value, {}) for p in mine.get("param", [])
                                        if isinstance(p, ox.NamedNode))
        names = world.kb.names
        t = names.name(props.get("template", "")) or ""
        c = names.name(props.get("class", "")) or ""
        if (template is not None and t != template) or (cls is not None and c != cls):
            continue
        seed = props.get("seed")
        rec = ExperienceRecord(t, c, props.get("alternative", ""), json.dumps(params, sort_keys=True),
                               tuple(props.get("args", "").split()),
                               int(seed) if seed and seed.lstrip("-").isdigit() else None, props.get("run", ""),
                               node.value, props.get("outcome", "ok"), props.get("op", ""),
                               props.get("attempt", ""))
        out.append((order_number(node.value), rec))
    return [r for _, r in sorted(out, key=lambda kv: (-kv[0], kv[1].node))]
