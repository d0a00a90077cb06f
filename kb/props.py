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
from pathlib import Path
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


#: node types of typed structured numbers (docs/typed-knowledge.md) and their components, in order;
#: an absent component is 0
VALUE_NODES: dict[str, tuple[str, ...]] = {"Pose": ("x", "y", "z", "roll", "pitch", "yaw"),
                                           "Extent": ("x", "y", "z"), "Vector": ("x", "y", "z"),
                                           "Bounds": ("xmin", "ymin", "xmax", "ymax"),
                                           "Speed": ("linear", "angular")}


@dataclass(frozen=True)
class Components:
    """A typed structured number read from a node (``[ a pc:Extent ; pc:x 0.14 ; pc:y 0.055 ]``)."""

    kind: str  # a key of VALUE_NODES
    values: tuple[tuple[str, Any], ...]  # (component, value as read), in the node's order

    def get(self, name: str) -> Any:
        return next((v for k, v in self.values if k == name), 0.0)

    def numbers(self, names: tuple[str, ...], what: str) -> tuple[float, ...]:
        """The components ``names`` as finite floats; :class:`ValueError_` for text or a stray component."""
        stray = sorted(k for k, _ in self.values if k not in names)
        if stray:
            raise ValueError_(f"{what}: a pc:{self.kind} here has {', '.join('pc:' + k for k in names)} only, "
                              f"not {', '.join('pc:' + k for k in stray)}")
        try:
            return tuple(limits.number(self.get(k), f"{what}: pc:{k}") for k in names)
        except ValueError as e:
            raise ValueError_(str(e)) from None


def _components(store: Any, node: Any, kind: str) -> Components:
    vals = []
    for q in store.quads(node, None, None, None):
        pred = q.predicate.value
        if pred.startswith(CORE):
            vals.append((pred[len(CORE):], literal_value(q.object) if isinstance(q.object, ox.Literal) else q.object))
    return Components(kind, tuple(sorted(vals, key=lambda kv: VALUE_NODES[kind].index(kv[0])
                                         if kv[0] in VALUE_NODES[kind] else 99)))


def numbers(text: Any, n: int, what: str) -> tuple[float, ...]:
    """Exactly ``n`` numbers from a typed node (``pc:Extent``, ``pc:Vector``: x, y[, z]) or ``"x y z"`` text;
    :class:`ValueError_` naming ``what`` otherwise."""
    if isinstance(text, Components):
        if text.kind not in ("Extent", "Vector"):
            raise ValueError_(f"{what} takes a pc:Extent or pc:Vector, not a pc:{text.kind}")
        return text.numbers(("x", "y", "z")[:n], what)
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
    return pose_value(vals[0], f"pc:{key}")


def pose_value(v: Any, what: str) -> Pose:
    """A pose from a ``pc:Pose`` node's :class:`Components` (or old ``"x y z [roll pitch yaw]"`` text)."""
    try:
        if isinstance(v, Components):
            if v.kind != "Pose":
                raise ValueError_(f"{what} takes a pc:Pose, not a pc:{v.kind}")
            xyz = [limits.coordinate(c, f"{what}: pc:{k}") for k, c in zip("xyz", v.numbers(VALUE_NODES["Pose"], what))]
            rpy = [limits.angle(v.get(k), f"{what}: pc:{k}") for k in VALUE_NODES["Pose"][3:]]
            return Pose.from_xyz_rpy(xyz, rpy)
        if not isinstance(v, (str, int, float)):
            raise ValueError_(f"{what} takes a pc:Pose ([ a pc:Pose ; pc:x ... ; pc:y ... ; pc:z ... ])")
        return limits.parse_pose(v, what)
    except ValueError as e:
        raise ValueError_(str(e)) from None


def components(store: Any, node: Any) -> "Components | None":
    """The :class:`Components` of a typed value node (``pc:Pose``, ``pc:Extent``, ...), ``None`` for any other."""
    if not isinstance(node, (ox.BlankNode, ox.NamedNode)):
        return None
    kind = _value_node(store, node)
    return None if kind is None else _components(store, node, kind)


def vector_value(fields: Fields, key: str, default: Any = ...) -> Any:
    """The value of ``pc:key`` for :func:`numbers`: a typed node's components or text (``default`` if absent)."""
    vals = fields.get(key, [])
    if vals and isinstance(vals[0], Components):
        return vals[0]
    return scalar(fields, key, str, default)


def node_type(fields: Fields) -> str | None:
    """The ``rdf:type`` of a structured value, as a ``pc:`` local name (``Box``)."""
    types = fields.get("@type", [])
    return types[0] if types else None


# --- converters --------------------------------------------------------------------
#: a mesh whose largest extent is at most this (metres) collides as its convex hull unless its class says otherwise
HULL_UP_TO = 0.30


def check_mesh_fields(fields: Fields, base: Path | None) -> tuple[Path, float, str, str | None]:
    """The checked fields of a ``pc:Mesh`` value without reading the mesh: file, scale, anchor, collision.

    Loading the knowledge base validates mesh shapes with this alone, so that a
    command that never looks at geometry does not read (or import trimesh for)
    every mesh file; the mesh itself is read when the shape is first needed.
    ``collision`` is ``None`` when the class leaves it to the mesh's size.
    """
    from .meshes import UNITS, MeshFileError, resolve_mesh_path

    unit = scalar(fields, "unit", str, "m")
    if unit not in UNITS:
        raise ValueError_(f"pc:unit {unit!r} must be one of {', '.join(UNITS)}")
    scale = scalar(fields, "scale", float, 1.0) * UNITS[unit]
    if scale <= 0:
        raise ValueError_(f"pc:scale {scale} must be positive")
    try:
        path = resolve_mesh_path(scalar(fields, "mesh", str), base)
    except MeshFileError as e:
        raise ValueError_(str(e)) from None
    anchor = scalar(fields, "anchor", str, "file")
    if anchor not in ("file", "bottom"):
        raise ValueError_(f"pc:anchor {anchor!r} must be 'file' or 'bottom'")
    collision = scalar(fields, "collision", str, None)
    if collision is not None and collision not in ("hull", "decomposition"):
        raise ValueError_(f"pc:collision {collision!r} must be 'hull' or 'decomposition'")
    return path, scale, anchor, collision


def to_mesh_shape(fields: Fields, offset: Pose, link: str, base: Path | None) -> Shape:
    """A ``pc:Mesh`` shape: file (relative to the Turtle file ``base``), unit and scale, anchor, collision.

    ``pc:anchor "bottom"`` moves the mesh so that the centre of its bounding
    box's bottom lies at the shape's offset (scanned meshes rarely sit at the
    object frame, the bottom centre); ``pc:collision`` is ``hull`` or
    ``decomposition`` (default: ``hull`` for meshes up to :data:`HULL_UP_TO`).
    """
    from .meshes import MeshFileError, load_raw

    path, scale, anchor, collision = check_mesh_fields(fields, base)
    try:
        raw = load_raw(str(path))
    except MeshFileError as e:
        raise ValueError_(str(e)) from None
    lo, hi = raw.bounds * scale
    if anchor == "bottom":
        offset = offset * Pose((-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, -lo[2]))
    if collision is None:
        collision = "hull" if float(max(hi - lo)) <= HULL_UP_TO else "decomposition"
    placed = (offset.rotation() @ (np.asarray(raw.vertices) * scale).T).T + np.asarray(offset.p)
    bounds = (tuple(float(v) for v in placed.min(axis=0)), tuple(float(v) for v in placed.max(axis=0)))
    return Shape("mesh", offset, mesh=str(path), scale=scale, link=link, collision=collision,
                 bounds=bounds)  # type: ignore[arg-type]


def to_shapes(fields: Fields, base: Path | None = None) -> list[Shape]:
    """The collision shapes of one ``pc:shape`` value (a ring wall is several boxes).

    :param base: folder of the Turtle file stating the value (mesh paths are relative to it).
    """
    kind = node_type(fields)
    offset = pose(fields, "offset", Pose())
    link = scalar(fields, "link", str, "base")
    if kind == "Box":
        size = numbers(vector_value(fields, "size"), 3, "pc:size")
        return [Shape("box", offset, size=size, link=link)]  # type: ignore[arg-type]
    if kind == "Cylinder":
        return [Shape("cylinder", offset, radius=scalar(fields, "radius"), height=scalar(fields, "height"), link=link)]
    if kind == "Sphere":
        return [Shape("sphere", offset, radius=scalar(fields, "radius"), link=link)]
    if kind == "Mesh":
        return [to_mesh_shape(fields, offset, link, base)]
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
        return Footprint("rectangle", size=numbers(vector_value(fields, "size"), 2, "pc:size"))  # type: ignore[arg-type]
    raise ValueError_(f"a pc:footprint must be a pc:Circle or pc:Rectangle, got {kind!r}")


def to_support(fields: Fields) -> SupportArea:
    """A support area: a rectangle at an offset (the top surface)."""
    size = numbers(vector_value(fields, "size"), 2, "pc:size")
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
            axis=numbers(vector_value(fields, "axis", "0 0 1"), 3, "pc:axis"),  # type: ignore[arg-type]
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


#: the values of ``pc:forShape`` on a grasp pattern and the shape kinds (:class:`~kb.values.Shape`) they name
SHAPE_KINDS = {"Box": "box", "Cylinder": "cylinder", "Sphere": "sphere", "Mesh": "mesh"}


def for_shape(fields: Fields) -> tuple[str, ...]:
    """The shape kinds a pattern's ``pc:forShape`` restricts it to (empty: any object)."""
    out = []
    for v in fields.get("forShape", []):
        name = str(getattr(v, "value", v)).rsplit("#", 1)[-1]
        if name not in SHAPE_KINDS:
            raise ValueError_(f"pc:forShape {name!r} must be one of {', '.join('pc:' + k for k in SHAPE_KINDS)}")
        out.append(SHAPE_KINDS[name])
    return tuple(out)


def check_pattern(fields: Fields) -> tuple[int, float, float]:
    """The checked numbers of a grasp pattern: count, approach distance, start angle (radians).

    Also checks the numbers a pattern kind reads, so a bad pattern on an abstract class is found
    before any physical class expands it.
    """
    generated = node_type(fields) in ("BoxGrasps", "AntipodalGrasps")  # count optional: how many to keep
    try:
        n = limits.count(scalar(fields, "count", int, 16 if generated else ...), "pc:count")
        if generated:
            limits.count(scalar(fields, "samples", int, 200), "pc:samples")
            limits.nonnegative(scalar(fields, "friction", float, 0.5), "pc:friction")
        d = limits.nonnegative(scalar(fields, "approachDistance", float, 0.1), "pc:approachDistance")
        a0 = math.radians(limits.angle(scalar(fields, "startAngle", float, 0.0), "pc:startAngle"))
        frac = scalar(fields, "heightFraction", float, 0.5)
        if not 0.0 <= frac <= 1.0:
            raise ValueError(f"pc:heightFraction {frac:g} must be within 0..1")
        for key, default in (("depth", 0.02),):
            limits.nonnegative(scalar(fields, key, float, default), f"pc:{key}")
        for_shape(fields)
    except ValueError as e:
        raise ValueError_(str(e)) from None
    scalar(fields, "rank", int, 0)
    return n, d, a0


def expand_pattern(fields: Fields, dims: BodyDims | None, source: str, *,
                   geometry: Callable[[], Any] | None = None, hand: Callable[[], Any] | None = None) -> list[Grasp]:
    """Explicit grasps of a grasp pattern for an object of ``dims``.

    Ring, top and rim grasps size themselves from ``dims``; box and antipodal
    grasps (:mod:`kb.grasps`) are generated from the object's ``geometry()``
    for the ``hand()`` type (both called only when needed).
    """
    kind = node_type(fields)
    if kind not in ("RingGrasps", "TopGrasps", "RimGrasps", "BoxGrasps", "AntipodalGrasps"):
        raise ValueError_(f"a pc:pattern must be pc:RingGrasps, pc:TopGrasps, pc:RimGrasps, pc:BoxGrasps or "
                          f"pc:AntipodalGrasps, got {kind!r}")
    if kind in ("BoxGrasps", "AntipodalGrasps"):
        if geometry is None or hand is None:
            raise ValueError_(f"grasp pattern pc:{kind} needs the object's geometry and the hand type")
        return _generated(kind, fields, geometry(), hand(), source)
    if dims is None:
        raise ValueError_(f"grasp pattern pc:{kind} needs a cylinder or ring-wall shape to size itself")
    n, d, a0 = check_pattern(fields)
    rank0 = scalar(fields, "rank", int, 0)
    tags = frozenset(str(t) for t in fields.get("tag", []))
    r, h = dims.radius, dims.height
    out = []
    behind: float | None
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
            width, behind = 2 * r, r  # the closing axis through the body's axis
            name = f"ring_{deg}"
        elif kind == "TopGrasps":
            depth = scalar(fields, "depth", float, 0.02)
            p = (0.0, 0.0, h - depth)
            x = np.cross(tangent, -up)
            g = _frame(x, tangent, -up, p)
            app = _frame(x, tangent, -up, (p[0], p[1], p[2] + d))
            widths = (min(2 * r + 0.04, 0.12), 2 * r + 0.012, max(0.0, 2 * r - 0.01))
            width, behind = 2 * r, depth
            name = f"top_{deg}"
        elif kind == "RimGrasps":
            style = scalar(fields, "style", str, "top")
            depth = scalar(fields, "depth", float, 0.015)
            rm = r - dims.thickness / 2
            p = (rm * radial[0], rm * radial[1], h - depth)
            t = dims.thickness
            widths = (0.07, t + 0.03, max(0.0, t - 0.004))
            width, behind = t, depth if style == "top" else None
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
            raise ValueError_(f"a pc:pattern must be pc:RingGrasps, pc:TopGrasps, pc:RimGrasps, pc:BoxGrasps or "
                              f"pc:AntipodalGrasps, got {kind!r}")
        out.append(Grasp(name, g, app, widths[0], widths[1], widths[2], "base", tags, rank0 + i, source, width,
                         behind))
    return out


def _generated(kind: str, fields: Fields, geo: Any, hand: Any, source: str) -> list[Grasp]:
    from .grasps import NoFit, antipodal_grasps, box_grasps

    common = dict(approach=scalar(fields, "approachDistance", float, 0.1),
                  tags=frozenset(str(t) for t in fields.get("tag", [])), rank0=scalar(fields, "rank", int, 0),
                  source=source)
    try:
        if kind == "BoxGrasps":
            faces = tuple(scalar(fields, "faces", str, "top side").split())
            bad = sorted(set(faces) - {"top", "side"})
            if bad or not faces:
                raise ValueError_(f"pc:faces {' '.join(faces)!r} must name 'top' and/or 'side'")
            return box_grasps(geo, hand, faces=faces, height_fraction=scalar(fields, "heightFraction", float, 0.5),
                              **common)  # type: ignore[arg-type]
        return antipodal_grasps(geo, hand, samples=scalar(fields, "samples", int, 200),
                                count=scalar(fields, "count", int, 16), seed=scalar(fields, "seed", int, 0),
                                friction=scalar(fields, "friction", float, 0.5), **common)  # type: ignore[arg-type]
    except (ValueError_, NoFit):
        raise
    except ValueError as e:
        raise ValueError_(str(e)) from None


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


def _boolean(v: str) -> bool:
    if v not in ("true", "false", "1", "0"):
        raise ValueError(v)
    return v in ("true", "1")


_XSD = "http://www.w3.org/2001/XMLSchema#"
#: the literal datatypes pragmata reads, and how (:mod:`kb.vocabulary` refuses any other as a ``pc:`` value)
DATATYPES: dict[str, Callable[[str], Any]] = {
    **{_XSD + t: float for t in ("double", "decimal", "float")},
    **{_XSD + t: int for t in ("integer", "int", "long", "short", "nonNegativeInteger", "positiveInteger")},
    _XSD + "boolean": _boolean,
    _XSD + "string": str,
    _XSD + "dateTime": str,  # when a failure fact or experience was recorded (kept as its text)
    "http://www.w3.org/1999/02/22-rdf-syntax-ns#langString": str,
}


def literal_value(term: Any) -> Any:
    """Python value of a literal (float/int/bool/str); an ill-typed one (``"abc"^^xsd:double``) stays text,
    which the number checks then refuse naming it."""
    if not isinstance(term, ox.Literal):
        return term
    dt = term.datatype.value if term.datatype else ""
    v = term.value
    conv = DATATYPES.get(dt, str)
    try:
        return conv(v)
    except ValueError:
        return v


def _value_node(store: Any, node: Any) -> str | None:
    """The :data:`VALUE_NODES` kind of a node (``Extent``), or ``None`` for any other node."""
    for q in store.quads(node, _TYPE, None, None):
        t = q.object.value
        if t.startswith(CORE) and t[len(CORE):] in VALUE_NODES:
            return t[len(CORE):]
    return None


_TYPE = ox.NamedNode(RDF + "type")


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
            if isinstance(obj, (ox.BlankNode, ox.NamedNode)):
                kind = _value_node(store, obj)
                fields.setdefault(key, []).append(obj if kind is None else _components(store, obj, kind))
            else:
                fields.setdefault(key, []).append(literal_value(obj))
    return fields


# --- derived footprints and support areas ---------------------------------------------
def _upright(pose: Pose, tol_deg: float = 1.0) -> bool:
    return float(pose.rotation()[2, 2]) >= math.cos(math.radians(tol_deg))


def footprint_of(geo: Any) -> Footprint:
    """The footprint of a geometry whose class gives none.

    Upright cylinders and spheres on the z axis only: a circle of the largest
    radius. A mesh among the shapes: the smaller (by area) of the circle and
    the rectangle, centred on the object frame, around the convex hull of the
    base link's shapes seen from above. Otherwise the axis-aligned rectangle
    around the base link's shapes.

    :raises ValueError_: for a geometry without shapes on its base link.
    """
    base = [s for s in geo.shapes if s.link == "base"] or list(geo.shapes)
    if not base:
        raise ValueError_("cannot derive a footprint from no shapes")
    if all(s.kind in ("cylinder", "sphere") and abs(s.offset.p[0]) < 1e-6 and abs(s.offset.p[1]) < 1e-6
           and (s.kind == "sphere" or _upright(s.offset)) for s in base):
        return Footprint("circle", radius=max(s.radius for s in base))
    if any(s.kind == "mesh" for s in base):
        from .grasps import object_mesh

        xy = np.asarray(object_mesh(geo).convex_hull.vertices)[:, :2]
        r = float(np.max(np.hypot(xy[:, 0], xy[:, 1])))
        hx, hy = float(np.max(np.abs(xy[:, 0]))), float(np.max(np.abs(xy[:, 1])))
        if math.pi * r * r <= 4 * hx * hy:
            return Footprint("circle", radius=r)
        return Footprint("rectangle", size=(2 * hx, 2 * hy))
    xs: list[float] = []
    ys: list[float] = []
    for s in base:
        c = geo.link_pose(s.link) * s.offset
        if s.kind == "box":
            hx, hy = s.size[0] / 2, s.size[1] / 2
            rot = c.rotation()
            ex = abs(rot[0, 0]) * hx + abs(rot[0, 1]) * hy
            ey = abs(rot[1, 0]) * hx + abs(rot[1, 1]) * hy
        else:
            ex = ey = s.radius
        xs += [c.p[0] - ex, c.p[0] + ex]
        ys += [c.p[1] - ey, c.p[1] + ey]
    return Footprint("rectangle", size=(max(xs) - min(xs), max(ys) - min(ys)))


#: smallest side (metres) of a support area derived from a mesh's flat top
MIN_SUPPORT = 0.02


def support_of(geo: Any) -> tuple[SupportArea | None, str]:
    """The support area of a geometry whose class gives none, and how it was found (or why not).

    Only the base link's shape whose top is highest counts, and only if no
    other shape's top is within 1 mm of it (a tray with a rim has four wall
    tops and must say where its inside is): an upright box gives its top
    face, an upright cylinder the square inscribed in its top disc, a mesh
    the largest rectangle (of its top's proportions) inside the flat top face
    of its convex hull, if it has one.
    """
    base = [s for s in geo.shapes if s.link == "base"]
    tops: list[tuple[float, Any]] = []
    for s in base:
        if s.kind == "mesh" and s.bounds is not None:
            tops.append((s.bounds[1][2], s))
        else:
            half = {"box": s.size[2] / 2, "cylinder": s.height / 2, "sphere": s.radius}.get(s.kind, 0.0)
            tops.append((s.offset.p[2] + half, s))
    if not tops:
        return None, "it has no shapes on its base link"
    tops.sort(key=lambda t: -t[0])
    top, s = tops[0]
    if len(tops) > 1 and top - tops[1][0] < 1e-3:
        return None, f"{sum(1 for t, _ in tops if top - t < 1e-3)} of its shapes share the highest top"
    if s.kind == "box" and _upright(s.offset):
        return SupportArea((s.size[0], s.size[1]), s.offset * Pose((0, 0, s.size[2] / 2))), "the top of its box"
    if s.kind == "cylinder" and _upright(s.offset):
        side = s.radius * math.sqrt(2)
        return SupportArea((side, side), s.offset * Pose((0, 0, s.height / 2))), "the top of its cylinder"
    if s.kind == "mesh":
        from .meshes import shape_mesh

        hull = shape_mesh(s).convex_hull
        zmax = float(hull.bounds[1][2])
        flat = [i for i, n in enumerate(hull.face_normals) if n[2] > math.cos(math.radians(2))
                and float(hull.vertices[hull.faces[i]][:, 2].min()) > zmax - 2e-3]
        if flat:
            pts = np.asarray(hull.vertices[np.unique(hull.faces[flat])])[:, :2]
            area = _inscribed(pts)
            if area is not None and min(area[2], area[3]) >= MIN_SUPPORT:
                cx, cy, sx, sy = area
                return SupportArea((sx, sy), Pose((cx, cy, zmax))), "the flat top of its mesh's convex hull"
        return None, "its mesh's convex hull has no flat top"
    return None, f"its highest shape is a {s.kind} that is not upright" if s.kind != "sphere" else \
        "its highest shape is a sphere"


def _inscribed(pts: np.ndarray) -> tuple[float, float, float, float] | None:
    """The largest axis-aligned rectangle of the points' bounding-box proportions inside their convex hull."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = ConvexHull(pts)
    except (QhullError, ValueError):
        return None
    eq = hull.equations  # a x + b y + c <= 0 inside
    c = pts[hull.vertices].mean(axis=0)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    w, h = hi - lo

    def fits(k: float) -> bool:
        corners = np.array([[c[0] + sx * k * w / 2, c[1] + sy * k * h / 2] for sx in (-1, 1) for sy in (-1, 1)])
        return bool(np.all(corners @ eq[:, :2].T + eq[:, 2] <= 1e-9))

    lo_k, hi_k = 0.0, 1.0
    for _ in range(30):
        mid = (lo_k + hi_k) / 2
        lo_k, hi_k = (mid, hi_k) if fits(mid) else (lo_k, mid)
    if lo_k <= 0:
        return None
    return float(c[0]), float(c[1]), float(lo_k * w), float(lo_k * h)
