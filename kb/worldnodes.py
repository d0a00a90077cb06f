"""Typed values of the world's graphs: poses, joint values and parameters as nodes with typed components.

The typed form of ``docs/typed-knowledge.md``, in the world graph and the record graphs::

    w:stone pc:position w:stone.pose .
    w:stone.pose a pc:Pose ; pc:x 0.6 ; pc:y -0.25 ; pc:z 0.75 ; pc:roll 0 ; pc:pitch 0 ; pc:yaw 0 .
    w:dispenser pc:jointValues w:dispenser.joint.pump_joint .
    w:dispenser.joint.pump_joint a pc:JointValue ; pc:joint "pump_joint" ; pc:value 0.01 .
    w:experience_3_ab12 pc:param w:experience_3_ab12_param1 .
    w:experience_3_ab12_param1 pc:name "grasp" ; pc:value "box_top_1a" .

Every number is an ``xsd:decimal`` (metres, degrees), written without an
exponent. A node an instance owns is named after it, ``<instance>.<part>``
(instance names have no dot): changing a pose rewrites the statements of one
subject, and :func:`owner` maps the node back to its instance (a shared
world's per-object versions count the pose as part of the object). Nodes
under a record (failure fact, experience) are named ``<record>_<part>``.
"""

from __future__ import annotations

import json
import math
import urllib.parse
from decimal import Decimal
from typing import Any, Iterable, Mapping

import pyoxigraph as ox

from .namespaces import CORE, RDF, WORLD, XSD
from .pose import Pose
from .typedform import old_forms_read, world_old_form

__all__ = ["COMPONENTS", "decimal", "joint_node", "joint_quads", "number", "owner", "param_quads", "pose_node",
           "owned", "pose_quads", "read_params", "read_pose", "read_pose_term", "value_literal"]

#: a pose node's components, in the order of the lexical form (metres, then degrees)
COMPONENTS = ("x", "y", "z", "roll", "pitch", "yaw")
TYPE = ox.NamedNode(RDF + "type")
POSE = ox.NamedNode(CORE + "Pose")
JOINT_VALUE = ox.NamedNode(CORE + "JointValue")
_C = {c: ox.NamedNode(CORE + c) for c in COMPONENTS}
_P = {n: ox.NamedNode(CORE + n) for n in ("joint", "value", "name", "index", "json", "param")}
_DECIMAL = ox.NamedNode(XSD + "decimal")
_INTEGER = ox.NamedNode(XSD + "integer")
_BOOLEAN = ox.NamedNode(XSD + "boolean")
_DEFAULT = ox.DefaultGraph()
_NUMERIC = {XSD + t for t in ("decimal", "double", "float", "integer", "int", "long", "short")}


def decimal(x: float, digits: int | None = None) -> ox.Literal:
    """``x`` as an ``xsd:decimal`` literal without exponent (rounded to ``digits`` decimals if given).

    :raises ValueError: for a value that is not finite (a decimal has no NaN or infinity).
    """
    if not math.isfinite(x):
        raise ValueError(f"{x!r} is not a finite number")
    if digits is not None:
        text = f"{round(x, digits) + 0.0:.{digits}f}"
    else:
        text = format(Decimal(repr(float(x))), "f")
    if "." in text:
        text = text.rstrip("0").rstrip(".") or "0"
    if text in ("-0", ""):
        text = "0"
    return ox.Literal(text, datatype=_DECIMAL)


def number(term: object, what: str) -> float:
    """The number a numeric literal states.

    :raises ValueError: for a term that is no numeric literal (text, an IRI), naming ``what``.
    """
    if isinstance(term, ox.Literal) and term.datatype is not None and term.datatype.value in _NUMERIC:
        try:
            return float(term.value)
        except ValueError:
            pass
    shown = term.value if isinstance(term, (ox.Literal, ox.NamedNode)) else str(term)
    raise ValueError(f"{what} {shown!r} is not a number (a typed literal such as 0.6)")


def owner(iri: str) -> str:
    """The world instance a node belongs to: ``w:stone`` for ``w:stone.pose``; any other IRI is its own."""
    if iri.startswith(WORLD) and "." in iri[len(WORLD):]:
        return iri[:len(WORLD) + iri[len(WORLD):].index(".")]
    return iri


def pose_node(subject: ox.NamedNode, part: str = "pose") -> ox.NamedNode:
    """The pose node an instance owns: ``w:stone.pose``."""
    return ox.NamedNode(f"{subject.value}.{part}")


def pose_quads(node: ox.NamedNode, pose: Pose, graph: ox.NamedNode | ox.DefaultGraph) -> list[ox.Quad]:
    """``node a pc:Pose`` with all six components (metres and degrees, 6 decimals, as ``Pose.lexical``)."""
    values = (*pose.p, *pose.rpy_deg())
    return [ox.Quad(node, TYPE, POSE, graph),
            *(ox.Quad(node, _C[c], decimal(v, 6), graph) for c, v in zip(COMPONENTS, values))]


def read_pose(statements: Mapping[str, Iterable[object]], what: str) -> Pose:
    """A pose from a node's statements (component name -> values; an absent component is 0).

    :raises ValueError: for a component that is no number or is stated twice.
    """
    nums = []
    for c in COMPONENTS:
        vals = list(statements.get(c, ()))
        if len(vals) > 1:
            raise ValueError(f"{what}: pc:{c} is stated {len(vals)} times")
        nums.append(number(vals[0], f"{what}: pc:{c}") if vals else 0.0)
    return Pose.from_xyz_rpy(nums[:3], nums[3:])


def joint_node(subject: ox.NamedNode, joint: str) -> ox.NamedNode:
    """The node of one joint value an instance owns, keyed by the joint: ``w:dispenser.joint.pump_joint``."""
    return ox.NamedNode(f"{subject.value}.joint.{urllib.parse.quote(joint, safe='')}")


def joint_quads(subject: ox.NamedNode, link: ox.NamedNode, values: Mapping[str, float],
                graph: ox.NamedNode | ox.DefaultGraph) -> list[ox.Quad]:
    """``subject link node`` and ``node a pc:JointValue ; pc:joint "name" ; pc:value v`` per joint."""
    out = []
    for name, v in sorted(values.items()):
        node = joint_node(subject, name)
        out += [ox.Quad(subject, link, node, graph), ox.Quad(node, TYPE, JOINT_VALUE, graph),
                ox.Quad(node, _P["joint"], ox.Literal(name), graph), ox.Quad(node, _P["value"], decimal(v), graph)]
    return out


def value_literal(value: Any) -> ox.Literal | None:
    """A parameter's scalar value as a typed literal (``None`` for a value that is no scalar)."""
    if isinstance(value, bool):
        return ox.Literal("true" if value else "false", datatype=_BOOLEAN)
    if isinstance(value, int):
        return ox.Literal(str(value), datatype=_INTEGER)
    if isinstance(value, float) and math.isfinite(value):
        return decimal(value)
    if isinstance(value, str):
        return ox.Literal(value)
    return None


def param_quads(record: ox.NamedNode, params: Mapping[str, Any], graph: ox.NamedNode) -> list[ox.Quad]:
    """One ``pc:param`` node per parameter (``pc:name``, ``pc:value``); a list gives one node per item with
    ``pc:index``; any other value (a nested object) keeps its JSON text with ``pc:json true``."""
    out: list[ox.Quad] = []
    k = 0

    def node(name: str, value: ox.Literal, index: int | None = None, as_json: bool = False) -> None:
        nonlocal k
        k += 1
        n = ox.NamedNode(f"{record.value}_param{k}")
        out.extend([ox.Quad(record, _P["param"], n, graph), ox.Quad(n, _P["name"], ox.Literal(name), graph),
                    ox.Quad(n, _P["value"], value, graph)])
        if index is not None:
            out.append(ox.Quad(n, _P["index"], ox.Literal(str(index), datatype=_INTEGER), graph))
        if as_json:
            out.append(ox.Quad(n, _P["json"], ox.Literal("true", datatype=_BOOLEAN), graph))

    for name, value in sorted(params.items()):
        lit = value_literal(value)
        items = [value_literal(v) for v in value] if isinstance(value, (list, tuple)) else []
        if lit is not None:
            node(name, lit)
        elif isinstance(value, (list, tuple)) and all(i is not None for i in items):
            for i, item in enumerate(items):
                node(name, item, i)  # type: ignore[arg-type]
            if not items:
                node(name, ox.Literal("[]"), as_json=True)
        else:
            node(name, ox.Literal(json.dumps(value, sort_keys=True)), as_json=True)
    return out


def _plain(term: object) -> Any:
    """A literal's value in Python: a number, a flag or text."""
    if not isinstance(term, ox.Literal):
        return term.value if isinstance(term, ox.NamedNode) else ""
    dt = term.datatype.value if term.datatype is not None else ""
    if dt == _BOOLEAN.value:
        return term.value == "true"
    if dt in (_INTEGER.value, XSD + "int", XSD + "long"):
        return int(term.value)
    if dt in _NUMERIC:
        return float(term.value)
    return term.value


def read_params(nodes: Iterable[Mapping[str, list[object]]]) -> dict[str, Any]:
    """The parameters of a record from its ``pc:param`` nodes' statements (name -> values)."""
    out: dict[str, Any] = {}
    lists: dict[str, list[tuple[int, Any]]] = {}
    for n in nodes:
        name = _plain(n["name"][0]) if n.get("name") else ""
        value = _plain(n["value"][0]) if n.get("value") else None
        if n.get("json") and _plain(n["json"][0]) is True:
            out[name] = json.loads(str(value))
        elif n.get("index"):
            lists.setdefault(name, []).append((int(_plain(n["index"][0])), value))
        else:
            out[name] = value
    for name, items in lists.items():
        out[name] = [v for _, v in sorted(items, key=lambda kv: kv[0])]
    return out


def owned(store: object, node: ox.NamedNode, graph: ox.NamedNode | ox.DefaultGraph = _DEFAULT) -> list[ox.Quad]:
    """The statements of the nodes ``node`` owns (``<node>.pose``, ``<node>.joint.*``) that it links to."""
    out = []
    for q in store.quads(node, None, None, graph):  # type: ignore[attr-defined]
        o = q.object
        if isinstance(o, ox.NamedNode) and o.value.startswith(node.value + "."):
            out += list(store.quads(o, None, None, graph))  # type: ignore[attr-defined]
    return out


def read_pose_term(store: object, term: object, what: str, graph: ox.NamedNode | ox.DefaultGraph = _DEFAULT, *,
                   prop: str = "position") -> Pose:
    """The pose a ``pc:position``-like statement's object gives: a pose node, or text of the older form.

    :raises ValueError: naming ``what`` for a component that is no number, or text that is no pose.
    """
    if isinstance(term, ox.Literal):  # the older text form: refused, read only while migrate reads a file as it was
        if not old_forms_read():
            raise world_old_form(prop, term.value)
        return Pose.parse(term.value)
    found: dict[str, list[object]] = {}
    for q in store.quads(term, None, None, graph):  # type: ignore[attr-defined]
        if q.predicate.value.startswith(CORE):
            found.setdefault(q.predicate.value[len(CORE):], []).append(q.object)
    return read_pose(found, what)
