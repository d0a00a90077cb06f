"""Failure facts as RDF structure in the failure graph, with provenance and a geometry fingerprint.

A failure fact such as ``(unreachable small_bottle right_arm)`` is one
``pc:Failure`` node in the named graph :data:`~kb.namespaces.FAILURES_GRAPH`
(the vocabulary is declared in ``ontology/core.ttl``, the user's guide with
SPARQL examples is ``docs/failure-facts.md``)::

    w:failure_3f2a… a pc:Failure ;
        pc:factPredicate p:unreachable ; pc:arg1 w:small_bottle ; pc:arg2 w:right_arm ;
        pc:status "active" ;                       # or "expired" (then pc:changed w:cubby ...)
        pc:reason w:failure_3f2a…_reason ;         # pc:kind "collision" ; pc:pairA ; pc:pairB ; pc:obstacle w:cubby
        pc:step 1 ; pc:template p:_object.pick ; pc:alternativesTried 8 ;
        pc:triedAlternative w:failure_3f2a…_tried_1 , … ;   # pc:attempt, pc:alternative, pc:outcome, pc:reason
        pc:dependsOn w:failure_3f2a…_dep1 , … ;   # pc:instance w:cubby ; pc:position w:failure_3f2a…_dep1_pose
        pc:robot "justin" ; pc:basePose w:failure_3f2a…_base ;   # rounded pose nodes (a pc:Pose, xsd:decimal)
        pc:fingerprint "…" ; pc:run "…" ; pc:seed 0 ; pc:recordedAt "…"^^xsd:dateTime .

Every node has an IRI of its own (no blank nodes), so a saved world round-trips
quad for quad and a SPARQL server can take the same quads in one update.

**Fingerprint.** When a fact is written, the poses of the instances it depends
on (:attr:`~kb.records.FailureRecord.depends_on`), the robot acting and the
robot's base pose are recorded, each pose rounded to 1 mm and 0.1° (so float
noise does not matter; the rounded text is what is compared). ``pc:fingerprint``
is the SHA-256 of those rounded values: the identity of the geometry a plan was
based on. A fact *holds* while every recorded value equals the current world's
rounded value; otherwise it is *expired*: it no longer constrains planning
(:meth:`kb.World.facts` leaves it out) and stays in the graph, queryable with its
provenance. :func:`refresh` writes the status (``pc:status``, ``pc:changed``)
for SPARQL users; the world calls it after loading, before saving and before
building a planning task. A fact whose geometry matches again holds again.
"""

from __future__ import annotations

import hashlib
import math
import uuid
from dataclasses import replace
from datetime import datetime, timezone
from typing import TYPE_CHECKING, Any, Iterable, Mapping

import pyoxigraph as ox

from . import worldnodes
from .namespaces import CORE, FAILURES_GRAPH, OBJ, RDF, WORLD, XSD
from .pose import Pose
from .records import Dependency, Evidence, FailureFact, FailureReason, FailureRecord, TriedAlternative

if TYPE_CHECKING:
    from .world import World

__all__ = ["MAX_ARGS", "fact_quads", "fingerprint", "new_run_id", "read_failures", "refresh", "round_pose", "write_failure"]

GRAPH = ox.NamedNode(FAILURES_GRAPH)
#: failure predicates have at most this many arguments (``pc:arg1`` .. ``pc:arg4``)
MAX_ARGS = 4
ACTIVE, EXPIRED = "active", "expired"
#: rounding of recorded poses: metres to 1 mm, degrees to 0.1°
POSITION_DIGITS, ANGLE_DIGITS = 3, 1


def _pc(name: str) -> ox.NamedNode:
    return ox.NamedNode(CORE + name)


TYPE = ox.NamedNode(RDF + "type")
FAILURE = _pc("Failure")
P = {name: _pc(name) for name in (
    "factPredicate", "status", "changed", "robotChanged", "reason", "kind", "text", "pairA", "pairB", "obstacle",
    "measure", "name", "value", "step", "template", "alternativesTried", "triedAlternative", "attempt",
    "alternative", "outcome", "op", "dependsOn", "instance", "position", "robot", "basePose", "fingerprint", "run",
    "seed", "recordedAt", "rank", "fromExperience", "blocker")}
ARG = [_pc(f"arg{i}") for i in range(1, MAX_ARGS + 1)]


def _fmt(x: float, digits: int) -> str:
    text = f"{round(x, digits) + 0.0:.{digits}f}"
    return text[1:] if text.startswith("-") and float(text) == 0 else text


def _rounded_text(values: Iterable[float]) -> str:
    """Six numbers as the rounded lexical pose: metres to 1 mm, degrees to 0.1°."""
    nums = list(values)
    return " ".join([*(_fmt(c, POSITION_DIGITS) for c in nums[:3]), *(_fmt(a, ANGLE_DIGITS) for a in nums[3:])])


def round_pose(pose: Pose) -> str:
    """A pose as ``"x y z roll pitch yaw"`` rounded to 1 mm and 0.1° (``-0.0`` is ``0.0``, ``-180`` is ``180``)."""
    angles = []
    for a in pose.rpy_deg():
        r = round(a, ANGLE_DIGITS)
        angles.append(180.0 if math.isclose(r, -180.0) else r)
    return _rounded_text([*pose.p, *angles])


def _rounded_quads(owner: ox.NamedNode, pred: ox.NamedNode, node: ox.NamedNode, text: str) -> list[ox.Quad]:
    """``owner pred node`` and ``node`` as a pc:Pose whose decimals are the rounded pose ``text``."""
    g = GRAPH
    nums = [float(t) for t in text.split()]
    digits = [POSITION_DIGITS] * 3 + [ANGLE_DIGITS] * 3
    return [ox.Quad(owner, pred, node, g), ox.Quad(node, TYPE, _pc("Pose"), g),
            *(ox.Quad(node, _pc(c), worldnodes.decimal(v, d), g) for c, v, d in zip(worldnodes.COMPONENTS, nums, digits))]


def _rounded_read(nodes: Mapping[str, Mapping[str, list[Any]]], term: Any) -> str:
    """The rounded lexical pose a pose node gives (text of the older form as it is; ``""`` for none)."""
    if term is None:
        return ""
    if isinstance(term, ox.Literal):
        return term.value
    comps = nodes.get(_value(term), {})
    return _rounded_text(float(_one(comps, c, "0")) for c in worldnodes.COMPONENTS)


def fingerprint(robot: str, base: str, deps: Iterable[Dependency]) -> str:
    """SHA-256 (hex) of the robot, its rounded base pose and the rounded poses of the dependencies."""
    lines = [f"robot {robot}", f"base {base}", *sorted(f"{d.instance} {d.pose}" for d in deps)]
    return hashlib.sha256("\n".join(lines).encode("utf-8")).hexdigest()


def new_run_id() -> str:
    """An id for one run's writes (provenance only: nothing is decided by it)."""
    return uuid.uuid4().hex[:12]


def _lit(value: Any) -> ox.Literal:
    if isinstance(value, bool):
        return ox.Literal("true" if value else "false", datatype=ox.NamedNode(XSD + "boolean"))
    if isinstance(value, int):
        return ox.Literal(str(value), datatype=ox.NamedNode(XSD + "integer"))
    if isinstance(value, float):
        return worldnodes.decimal(value) if math.isfinite(value) else ox.Literal(repr(value), datatype=ox.NamedNode(XSD + "double"))
    return ox.Literal(str(value))


def _reason_quads(node: ox.NamedNode, reason: FailureReason) -> list[ox.Quad]:
    g = GRAPH
    out = [ox.Quad(node, P["kind"], _lit(reason.kind), g), ox.Quad(node, P["text"], _lit(reason.text), g)]
    if reason.pair:
        out += [ox.Quad(node, P["pairA"], _lit(reason.pair[0]), g), ox.Quad(node, P["pairB"], _lit(reason.pair[1]), g)]
    if reason.obstacle:
        out.append(ox.Quad(node, P["obstacle"], ox.NamedNode(WORLD + reason.obstacle), g))
    if reason.blocker:
        out.append(ox.Quad(node, P["blocker"], ox.NamedNode(WORLD + reason.blocker), g))
    for k, (name, value) in enumerate(reason.numbers, start=1):
        m = ox.NamedNode(f"{node.value}_m{k}")
        out += [ox.Quad(node, P["measure"], m, g), ox.Quad(m, P["name"], _lit(name), g),
                ox.Quad(m, P["value"], _lit(float(value)), g)]
    return out


def current_pose(world: "World", name: str) -> str | None:
    """The rounded pose of instance ``name`` now: ``""`` if it has none, ``None`` if it is gone."""
    if not world.has(name):
        return None
    return round_pose(world.pose(name)) if world.has_pose(name) else ""


def write_failure(world: "World", rec: FailureRecord, *, recorded: datetime | None = None) -> str:
    """Write ``rec`` into the failure graph in one batch; returns the node's IRI.

    The fingerprint is taken from the current world: the rounded poses of ``rec.depends_on``
    (and of the fact's arguments), the robot and its base pose.
    """
    if not 1 <= len(rec.args) <= MAX_ARGS:
        raise ValueError(f"a failure fact has 1 to {MAX_ARGS} arguments, not {len(rec.args)}")
    names = list(dict.fromkeys((*rec.args, *rec.depends_on)))
    deps = []
    for n in names:
        now = current_pose(world, n)
        if now is None:
            raise ValueError(f"failure ({rec.predicate} {' '.join(rec.args)}) depends on {n!r}, which is not in the world")
        deps.append(Dependency(n, now, now))
    robot = world.robot() or ""
    base = round_pose(world.base_pose())
    fp = fingerprint(robot, base, deps)
    run = rec.run or new_run_id()
    key = "\n".join([rec.predicate, *rec.args, fp, run, str(rec.step), rec.template])
    node = ox.NamedNode(f"{WORLD}failure_{hashlib.sha256(key.encode()).hexdigest()[:16]}")
    g = GRAPH
    when = (recorded or datetime.now(timezone.utc)).replace(microsecond=0).isoformat()
    quads = [ox.Quad(node, TYPE, FAILURE, g),
             ox.Quad(node, P["factPredicate"], ox.NamedNode(OBJ + rec.predicate), g),
             *(ox.Quad(node, ARG[i], ox.NamedNode(WORLD + a), g) for i, a in enumerate(rec.args)),
             ox.Quad(node, P["status"], _lit(ACTIVE), g),
             ox.Quad(node, P["robot"], _lit(robot), g),
             *_rounded_quads(node, P["basePose"], ox.NamedNode(f"{node.value}_base"), base),
             ox.Quad(node, P["fingerprint"], _lit(fp), g),
             ox.Quad(node, P["run"], _lit(run), g),
             ox.Quad(node, P["recordedAt"], ox.Literal(when, datatype=ox.NamedNode(XSD + "dateTime")), g),
             ox.Quad(node, P["step"], _lit(int(rec.step)), g),
             ox.Quad(node, P["alternativesTried"], _lit(len(rec.tried)), g)]
    if rec.template:
        quads.append(ox.Quad(node, P["template"], ox.NamedNode(world.kb.names.iri(rec.template)), g))
    if rec.seed is not None:
        quads.append(ox.Quad(node, P["seed"], _lit(int(rec.seed)), g))
    if rec.from_experience:
        quads.append(ox.Quad(node, P["fromExperience"], _lit(True), g))
    reason = ox.NamedNode(f"{node.value}_reason")
    quads += [ox.Quad(node, P["reason"], reason, g), *_reason_quads(reason, rec.reason)]
    for k, d in enumerate(deps, start=1):
        dn = ox.NamedNode(f"{node.value}_dep{k}")
        quads += [ox.Quad(node, P["dependsOn"], dn, g), ox.Quad(dn, P["instance"], ox.NamedNode(WORLD + d.instance), g)]
        if d.pose:  # an instance without a pose (a content) has no pc:position
            quads += _rounded_quads(dn, P["position"], ox.NamedNode(f"{dn.value}_pose"), d.pose)
    for k, t in enumerate(rec.tried, start=1):
        tn = ox.NamedNode(f"{node.value}_tried{k}")
        quads += [ox.Quad(node, P["triedAlternative"], tn, g), ox.Quad(tn, P["rank"], _lit(k), g),
                  ox.Quad(tn, P["attempt"], _lit(t.attempt), g), ox.Quad(tn, P["alternative"], _lit(t.alternative), g),
                  ox.Quad(tn, P["outcome"], _lit(t.outcome), g)]
        if t.op:
            quads.append(ox.Quad(tn, P["op"], _lit(t.op), g))
        if t.reason is not None:
            rn = ox.NamedNode(f"{tn.value}_reason")
            quads += [ox.Quad(tn, P["reason"], rn, g), *_reason_quads(rn, t.reason)]
    world.kb.store.add(quads)
    return node.value


# reading ---------------------------------------------------------------------------------------
def _value(t: Any) -> str:
    return t.value if isinstance(t, (ox.NamedNode, ox.Literal, ox.BlankNode)) else ""


def _local(t: Any, ns: str) -> str:
    v = _value(t)
    return v[len(ns):] if v.startswith(ns) else v


def _by_subject(world: "World") -> dict[str, dict[str, list[Any]]]:
    nodes: dict[str, dict[str, list[Any]]] = {}
    for q in world.kb.store.quads(None, None, None, GRAPH):
        nodes.setdefault(_value(q.subject), {}).setdefault(_local(q.predicate, CORE), []).append(q.object)
    return nodes


def _one(props: Mapping[str, list[Any]], name: str, default: str = "") -> str:
    vals = props.get(name)
    return _value(vals[0]) if vals else default


def _reason(nodes: Mapping[str, Mapping[str, list[Any]]], iri: str) -> FailureReason:
    r = nodes.get(iri, {})
    pair = tuple(x for x in (_one(r, "pairA"), _one(r, "pairB")) if x)
    numbers = []
    for m in r.get("measure", []):
        mp = nodes.get(_value(m), {})
        numbers.append((_one(mp, "name"), float(_one(mp, "value", "nan"))))
    kind = _one(r, "kind", "other")
    return FailureReason(kind, _one(r, "text"), pair, _local(r["obstacle"][0], WORLD) if r.get("obstacle") else "",
                         tuple(sorted(numbers)), _local(r["blocker"][0], WORLD) if r.get("blocker") else "")


def read_failures(world: "World") -> list[FailureFact]:
    """Every failure fact of the failure graph, with whether it still holds in the current world.

    Nodes of the same fact (predicate, arguments) that hold now, or that expired with the same geometry
    (fingerprint), are one fact: the oldest node gives its reason and what was tried, and every node is one run's
    :class:`~kb.records.Evidence` (:attr:`FailureFact.evidence`). Ordered by the time written (to the
    second), then by the fact.
    """
    merged: dict[tuple[object, ...], list[FailureFact]] = {}
    for f in _read_nodes(world):
        merged.setdefault((f.fact, f.fingerprint if f.expired else ""), []).append(f)
    out = []
    for same in merged.values():
        same.sort(key=lambda f: (f.recorded, f.node))
        ev = tuple(Evidence(f.node, f.run, f.seed, f.recorded, f.evidence[0].from_experience) for f in same)
        out.append(replace(same[0], evidence=ev))
    return sorted(out, key=lambda f: (f.recorded, f.fact, f.node))


def _read_nodes(world: "World") -> list[FailureFact]:
    """One :class:`FailureFact` per ``pc:Failure`` node (its own evidence only)."""
    nodes = _by_subject(world)
    robot_now = world.robot() or ""
    base_now = round_pose(world.base_pose())
    out = []
    for iri, props in nodes.items():
        if FAILURE not in props.get(RDF + "type", []):
            continue
        args = tuple(_local(props[f"arg{i}"][0], WORLD) for i in range(1, MAX_ARGS + 1) if props.get(f"arg{i}"))
        deps = []
        for d in props.get("dependsOn", []):
            dp = nodes.get(_value(d), {})
            name = _local(dp["instance"][0], WORLD) if dp.get("instance") else ""
            deps.append(Dependency(name, _rounded_read(nodes, (dp.get("position") or [None])[0]),
                                   current_pose(world, name) if name else None))
        tried = []
        for t in props.get("triedAlternative", []):
            tp = nodes.get(_value(t), {})
            tried.append((int(_one(tp, "rank", "0") or 0), TriedAlternative(
                _one(tp, "attempt"), _one(tp, "alternative"), _one(tp, "outcome"),
                _reason(nodes, _one(tp, "reason")) if tp.get("reason") else None, _one(tp, "op"))))
        robot = _one(props, "robot")
        base = _rounded_read(nodes, (props.get("basePose") or [None])[0])
        seed = _one(props, "seed")
        out.append(FailureFact(
            iri, _local(props["factPredicate"][0], OBJ) if props.get("factPredicate") else "", args,
            _reason(nodes, _one(props, "reason")), tuple(t for _, t in sorted(tried, key=lambda kv: kv[0])),
            tuple(sorted(deps, key=lambda d: d.instance)), robot, robot_now, base, base_now,
            _one(props, "fingerprint"), int(_one(props, "step", "0") or 0), world.kb.names.local(_value(props["template"][0]))
            if props.get("template") else "", _one(props, "run"), int(seed) if seed else None,
            _one(props, "recordedAt"), (Evidence(iri, _one(props, "run"), int(seed) if seed else None,
                                                 _one(props, "recordedAt"), _one(props, "fromExperience") == "true"),)))
    return out


def fact_quads(world: "World", fact: FailureFact) -> list[ox.Quad]:
    """Every quad of a failure fact: each of its evidence nodes with the nodes under it (reason, tried, ...)."""
    nodes = [e.node for e in fact.evidence] or [fact.node]
    return [q for q in world.kb.store.quads(None, None, None, GRAPH) if isinstance(q.subject, ox.NamedNode)
            and any(q.subject.value == n or q.subject.value.startswith(n + "_") for n in nodes)]


def refresh(world: "World") -> list[FailureFact]:
    """Write each failure fact's status (``pc:status``, ``pc:changed``) for the current world, in one batch.

    Every node of a fact gets the status (they share its geometry).

    :returns: the failure facts, as :func:`read_failures` gives them.
    """
    facts = _read_nodes(world)
    store = world.kb.store
    remove: list[ox.Quad] = []
    add: list[ox.Quad] = []
    for f in facts:
        node = ox.NamedNode(f.node)
        status = EXPIRED if f.expired else ACTIVE
        have = list(store.quads(node, P["status"], None, GRAPH))
        changed = list(store.quads(node, P["changed"], None, GRAPH)) + \
            list(store.quads(node, P["robotChanged"], None, GRAPH))
        want = [ox.Quad(node, P["status"], _lit(status), GRAPH)]
        want += [ox.Quad(node, P["changed"], ox.NamedNode(WORLD + n), GRAPH) for n in f.changed if n != "robot"]
        if "robot" in f.changed:
            want.append(ox.Quad(node, P["robotChanged"], _lit(True), GRAPH))
        if set(have + changed) != set(want):
            remove += have + changed
            add += want
    if remove:
        store.remove(remove)
    if add:
        store.add(add)
    return read_failures(world)
