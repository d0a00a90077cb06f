"""Typed class knowledge: turn the annotations of an OWL class into values.

Each property a class can carry has a spec here: its ``pc:`` term, whether it
takes several values, the key that selects among them (a grasp set's hand, a
task frame's name) and the converter to a :mod:`kb.values` type. Grasp
*patterns* (ring, top, rim grasps) expand into explicit grasps using the
object's own radius and height, so a new bottle of another size gets grasps
that fit it without anyone writing them.

Numbers are checked where they are read (finite, in the ranges of
:mod:`kb.limits`): a malformed value is a :class:`ValueError_` the loader
turns into an :class:`~kb.errors.OntologyError` at the file and line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
import pyoxigraph as ox

from . import limits
from .namespaces import CORE, RDF
from .pose import Pose
from .values import Articulation, Footprint, Grasp, Joint, Shape, SupportArea, TaskFrame

Fields = dict[str, list[Any]]  # local name of a pc: term -> values (python or nodes)


class ValueError_(ValueError):
    """A malformed value; the caller adds the file and line."""


def scalar(fields: Fields, key: str, kind: Callable[[Any], Any] = float, default: Any = ...) -> Any:
    """The first value of ``pc:key`` converted with ``kind``; ``default`` if absent (else :class:`ValueError_`)."""
    vals = fields.get(key, [])
    if not vals:
        if default is ...:
            raise ValueError_(f"missing pc:{key}")
        return default
    v = vals[0]
    if isinstance(v, dict):
        raise ValueError_(f"pc:{key} must be a literal, not a node")
    try:
        if kind is bool:
            if isinstance(v, bool) or str(v).lower() in ("true", "false", "1", "0"):
                return v if isinstance(v, bool) else str(v).lower() in ("true", "1")
            raise ValueError(v)
        if kind is float:
            return limits.number(v, f"pc:{key}")
        if kind is int and (isinstance(v, bool) or (isinstance(v, float) and not v.is_integer())):
            raise ValueError(v)
        return kind(v)
    except (TypeError, ValueError):
        raise ValueError_(f"pc:{key} = {v!r} is not a {_KINDS.get(kind, kind.__name__)}") from None


_KINDS: dict[Any, str] = {float: "finite number", int: "whole number", bool: "boolean (true or false)", str: "text"}


def numbers(text: Any, n: int, what: str) -> tuple[float, ...]:
    """Exactly ``n`` numbers from ``"x y z"`` text; :class:`ValueError_` naming ``what`` otherwise."""
    parts = str(text).replace(",", " ").split()
    try:
        nums = tuple(limits.number(s, what) for s in parts)
    except ValueError:
        raise ValueError_(f"{what} {text!r} is not {n} finite numbers") from None
    if len(nums) != n:
        raise ValueError_(f"{what} {text!r} has {len(nums)} numbers; expected {n}")
    return nums


def pose(fields: Fields, key: str, default: Pose | None = None) -> Pose:
    """The pose in ``pc:key`` (``default`` if absent and given, else :class:`ValueError_`)."""
    vals = fields.get(key, [])
    if not vals:
        if default is None:
            raise ValueError_(f"missing pc:{key}")
        return default
    try:
        return limits.parse_pose(vals[0], f"pc:{key}")
    except ValueError as e:
        raise ValueError_(str(e)) from None


def node_type(fields: Fields) -> str | None:
    """The ``rdf:type`` of a structured value, as a ``pc:`` local name (``Box``)."""
    types = fields.get("@type", [])
    return types[0] if types else None


# --- converters --------------------------------------------------------------------
def to_shapes(fields: Fields) -> list[Shape]:
    """The collision shapes of one ``pc:shape`` value (a ring wall is several boxes)."""
    kind = node_type(fields)
    offset = pose(fields, "offset", Pose())
    link = scalar(fields, "link", str, "base")
    if kind == "Box":
        size = numbers(scalar(fields, "size", str), 3, "pc:size")
        return [Shape("box", offset, size=size, link=link)]  # type: ignore[arg-type]
    if kind == "Cylinder":
        return [Shape("cylinder", offset, radius=scalar(fields, "radius"), height=scalar(fields, "height"), link=link)]
    if kind == "Sphere":
        return [Shape("sphere", offset, radius=scalar(fields, "radius"), link=link)]
    if kind == "Mesh":
        return [Shape("mesh", offset, mesh=scalar(fields, "mesh", str), scale=scalar(fields, "scale", float, 1.0),
                      link=link)]
    if kind == "RingWall":
        r, h = scalar(fields, "radius"), scalar(fields, "height")
        t = scalar(fields, "thickness", float, 0.005)
        n = limits.count(scalar(fields, "segments", int, 12), "pc:segments", low=3)
        if not 0 < t < r:
            raise ValueError_(f"pc:thickness {t:g} must be positive and less than the radius {r:g}")
        if not (0 < r <= limits.MAX_COORDINATE and 0 < h <= limits.MAX_COORDINATE):
            raise ValueError_(f"ring wall radius {r:g} and height {h:g} must be positive and at most "
                              f"{limits.MAX_COORDINATE:g} m")
        rm = r - t / 2
        chord = 2 * r * math.tan(math.pi / n) * 1.02
        shapes = []
        for i in range(n):
            a = 2 * math.pi * i / n
            local = Pose.from_xyz_rpy((rm * math.cos(a), rm * math.sin(a), h / 2), (0, 0, math.degrees(a)))
            shapes.append(Shape("box", offset * local, size=(t, chord, h), link=link))
        return shapes
    raise ValueError_(f"a pc:shape must be a pc:Box, pc:Cylinder, pc:Sphere, pc:Mesh or pc:RingWall, got {kind!r}")


def to_footprint(fields: Fields) -> Footprint:
    """A ``pc:Circle`` or ``pc:Rectangle`` footprint."""
    kind = node_type(fields)
    if kind == "Circle":
        return Footprint("circle", radius=scalar(fields, "radius"))
    if kind == "Rectangle":
        return Footprint("rectangle", size=numbers(scalar(fields, "size", str), 2, "pc:size"))  # type: ignore[arg-type]
    raise ValueError_(f"a pc:footprint must be a pc:Circle or pc:Rectangle, got {kind!r}")


def to_support(fields: Fields) -> SupportArea:
    """A support area: a rectangle at an offset (the top surface)."""
    size = numbers(scalar(fields, "size", str), 2, "pc:size")
    return SupportArea(size, pose(fields, "offset", Pose()))  # type: ignore[arg-type]


def to_task_frame(fields: Fields) -> TaskFrame:
    """A named task frame on a link."""
    return TaskFrame(scalar(fields, "name", str), pose(fields, "pose"), scalar(fields, "link", str, "base"))


def to_joint(fields: Fields) -> Joint:
    """A joint of an articulated object."""
    name = scalar(fields, "name", str)
    try:
        return Joint(
            name=name, kind=scalar(fields, "type", str), parent=scalar(fields, "parent", str, "base"),
            child=scalar(fields, "child", str), origin=pose(fields, "origin", Pose()),
            axis=numbers(scalar(fields, "axis", str, "0 0 1"), 3, "pc:axis"),  # type: ignore[arg-type]
            lower=scalar(fields, "lower", float, 0.0), upper=scalar(fields, "upper", float, 0.0),
            rest=scalar(fields, "rest", float, 0.0), stiffness=scalar(fields, "stiffness", float, 0.0),
        )
    except ValueError as e:
        raise ValueError_(str(e)) from None


def to_articulation(fields: Fields) -> Articulation:
    """How an articulated tool is driven (joint, task frame, open and closed values)."""
    return Articulation(scalar(fields, "joint", str), scalar(fields, "frame", str),
                        scalar(fields, "openValue"), scalar(fields, "closedValue"), scalar(fields, "steps", int, 10))


def to_grasp(fields: Fields, source: str) -> Grasp:
    """An explicit grasp; ``source`` is the class that defines it."""
    return Grasp(
        name=scalar(fields, "name", str),
        grasp_frame=pose(fields, "graspFrame"),
        approach_frame=pose(fields, "approachFrame"),
        approach_hand=scalar(fields, "approachHand"),
        pre_grasp=scalar(fields, "preGrasp"),
        grasp=scalar(fields, "graspWidth"),
        link=scalar(fields, "link", str, "base"),
        tags=frozenset(str(t) for t in fields.get("tag", [])),
        rank=scalar(fields, "rank", int, 0),
        source=source,
    )


@dataclass(frozen=True)
class BodyDims:
    """What grasp patterns need to know of an object: body radius, height, wall thickness."""

    radius: float
    height: float
    thickness: float = 0.005


def _frame(x: np.ndarray, y: np.ndarray, z: np.ndarray, p: tuple[float, float, float]) -> Pose:
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, y, z, p
    return Pose.from_matrix(m)


def check_pattern(fields: Fields) -> tuple[int, float, float]:
    """The checked numbers of a grasp pattern: count, approach distance, start angle (radians).

    Also checks the numbers a pattern kind reads, so a bad pattern on an abstract class is found
    before any physical class expands it.
    """
    try:
        n = limits.count(scalar(fields, "count", int), "pc:count")
        d = limits.nonnegative(scalar(fields, "approachDistance", float, 0.1), "pc:approachDistance")
        a0 = math.radians(limits.angle(scalar(fields, "startAngle", float, 0.0), "pc:startAngle"))
        frac = scalar(fields, "heightFraction", float, 0.5)
        if not 0.0 <= frac <= 1.0:
            raise ValueError(f"pc:heightFraction {frac:g} must be within 0..1")
        for key, default in (("depth", 0.02),):
            limits.nonnegative(scalar(fields, key, float, default), f"pc:{key}")
    except ValueError as e:
        raise ValueError_(str(e)) from None
    scalar(fields, "rank", int, 0)
    return n, d, a0


def expand_pattern(fields: Fields, dims: BodyDims | None, source: str) -> list[Grasp]:
    """Explicit grasps of a ring, top or rim grasp pattern for an object of ``dims``."""
    kind = node_type(fields)
    if kind not in ("RingGrasps", "TopGrasps", "RimGrasps"):
        raise ValueError_(f"a pc:pattern must be pc:RingGrasps, pc:TopGrasps or pc:RimGrasps, got {kind!r}")
    if dims is None:
        raise ValueError_(f"grasp pattern pc:{kind} needs a cylinder or ring-wall shape to size itself")
    n, d, a0 = check_pattern(fields)
    rank0 = scalar(fields, "rank", int, 0)
    tags = frozenset(str(t) for t in fields.get("tag", []))
    r, h = dims.radius, dims.height
    out = []
    for i in range(n):
        a = a0 + 2 * math.pi * i / n
        radial = np.array([math.cos(a), math.sin(a), 0.0])
        tangent = np.array([-math.sin(a), math.cos(a), 0.0])
        up = np.array([0.0, 0.0, 1.0])
        deg = round(math.degrees(a)) % 360
        if kind == "RingGrasps":
            p = (0.0, 0.0, h * scalar(fields, "heightFraction", float, 0.5))
            g = _frame(up, tangent, -radial, p)
            app = _frame(up, tangent, -radial, tuple(np.array(p) + d * radial))  # type: ignore[arg-type]
            widths = (min(2 * r + 0.04, 0.12), 2 * r + 0.012, max(0.0, 2 * r - 0.01))
            name = f"ring_{deg}"
        elif kind == "TopGrasps":
            depth = scalar(fields, "depth", float, 0.02)
            p = (0.0, 0.0, h - depth)
            x = np.cross(tangent, -up)
            g = _frame(x, tangent, -up, p)
            app = _frame(x, tangent, -up, (p[0], p[1], p[2] + d))
            widths = (min(2 * r + 0.04, 0.12), 2 * r + 0.012, max(0.0, 2 * r - 0.01))
            name = f"top_{deg}"
        elif kind == "RimGrasps":
            style = scalar(fields, "style", str, "top")
            depth = scalar(fields, "depth", float, 0.015)
            rm = r - dims.thickness / 2
            p = (rm * radial[0], rm * radial[1], h - depth)
            t = dims.thickness
            widths = (0.07, t + 0.03, max(0.0, t - 0.004))
            if style == "top":
                z = -up
                x = np.cross(radial, z)
                g = _frame(x, radial, z, p)
                app = _frame(x, radial, z, (p[0], p[1], p[2] + d))
            elif style == "side":
                z = tangent
                g = _frame(up, radial, z, p)
                app = _frame(up, radial, z, tuple(np.array(p) - d * z))  # type: ignore[arg-type]
            else:
                raise ValueError_(f"pc:style {style!r} of pc:RimGrasps must be 'top' or 'side'")
            name = f"rim_{style}_{deg}"
        else:
            raise ValueError_(f"a pc:pattern must be pc:RingGrasps, pc:TopGrasps or pc:RimGrasps, got {kind!r}")
        out.append(Grasp(name, g, app, widths[0], widths[1], widths[2], "base", tags, rank0 + i, source))
    return out


def body_dims(shapes: list[Shape], raw_shapes: list[Fields], joints: tuple[Joint, ...] = ()) -> BodyDims | None:
    """Radius and height of an object's main body (cylinder or ring wall on the base link)."""
    from .values import Geometry

    radius, thickness = 0.0, 0.005
    for f in raw_shapes:
        kind = node_type(f)
        if scalar(f, "link", str, "base") != "base":
            continue
        if kind in ("Cylinder", "RingWall"):
            r = scalar(f, "radius")
            if r > radius:
                radius = r
                thickness = scalar(f, "thickness", float, 0.005) if kind == "RingWall" else 0.005
    if radius <= 0 or not shapes:
        return None
    return BodyDims(radius, Geometry(tuple(shapes), joints).height(), thickness)


def literal_value(term: Any) -> Any:
    """Python value of a literal (float/int/bool/str)."""
    if not isinstance(term, ox.Literal):
        return term
    dt = term.datatype.value if term.datatype else ""
    v = term.value
    if dt.endswith(("#double", "#decimal", "#float")):
        return float(v)
    if dt.endswith(("#integer", "#int", "#long")):
        return int(v)
    if dt.endswith("#boolean"):
        return v == "true"
    return v


def read_fields(store: Any, node: Any) -> Fields:
    """The ``pc:`` fields of a structured value node (one level), with ``@type``."""
    fields: Fields = {}
    for q in store.quads(node, None, None, None):
        pred = q.predicate.value
        if pred == RDF + "type":
            t = q.object.value
            fields.setdefault("@type", []).append(t[len(CORE):] if t.startswith(CORE) else t)
        elif pred.startswith(CORE):
            key = pred[len(CORE):]
            obj = q.object
            fields.setdefault(key, []).append(obj if isinstance(obj, (ox.BlankNode, ox.NamedNode)) else literal_value(obj))
    return fields
