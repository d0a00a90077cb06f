"""A world that must be physically true: checks run when a scene or a saved world is loaded.

Before anything plans with a world, :func:`check_physical` refuses one that
cannot be (``docs/physical-checks.md``):

* ``self_support``: an object that stands on itself, ``(on x x)``;
* ``not_touching``: an ``(on x s)`` whose object does not rest on ``s``'s
  support surface: the lowest point of ``x`` lies more than the tolerance
  above (it floats) or below (it sinks into ``s``) the top of ``s``'s
  ``pc:supportArea`` (of its collision shapes when it has none);
* ``outside_area``: an ``(on x s)`` whose object's frame (the centre of its
  footprint) lies more than the tolerance outside both ``s``'s support area and
  the top faces of ``s``'s shapes at the area's height (an object may stand
  at a table's edge, beyond the area where placements are sampled);
* ``contradiction``: an ``(on x s)`` that the geometry refutes while another
  ``(on x t)`` of the same object holds: ``x`` stands on ``t``, not on ``s``;
* ``penetration``: two bodies of different objects that overlap deeper than
  the tolerance (signed distance below ``-tolerance``). The robot's links
  fixed to its base count as bodies (:mod:`kb.robot_bodies`); its moving links
  need the kinematics and are checked where grounding starts
  (:mod:`grounding.start_check`).

Geometry is the collision geometry grounding uses: each object's
``pc:shape`` values posed at their links (joint values applied), a mesh as
its convex parts (:mod:`kb.convex`), distances by FCL through
:mod:`kb.collide`. A broad phase on exact world bounding boxes decides most
pairs without FCL: two bodies whose boxes overlap by no more than the
tolerance along some axis cannot penetrate deeper (moving one by that overlap
separates the boxes), so FCL (and the import of mplib) is needed only for
pairs that nearly overlap.

Contact is allowed: objects rest on their supports, stand inside trays and
cubbies, touch their neighbours, all within the tolerance
(:data:`CONTACT_TOLERANCE`, the setting ``contact_tolerance``). Objects
without a pose (contents, a cut ribbon) or without geometry have no body.
"""

from __future__ import annotations

import functools
import math
import re
import weakref
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np

from .errors import PhysicalError as PhysicalError
from .pose import Pose
from .values import Shape

if TYPE_CHECKING:  # pragma: no cover
    from .knowledge import KnowledgeBase
    from .world import World

__all__ = ["CONTACT_TOLERANCE", "KINDS", "TOLERANCE_RANGE", "Body", "PhysicalError", "bodies", "check_physical",
           "contact_tolerance", "saved_world_lines", "source_of"]

#: metres: the default of the setting ``contact_tolerance`` (gaps and overlaps up to this count as contact)
CONTACT_TOLERANCE = 0.005
#: the range of ``contact_tolerance``: (lowest, highest, whether the lowest is allowed, what it takes in words)
TOLERANCE_RANGE: tuple[float, float, bool, str] = (0.0, 0.05, False, "a positive number of metres up to 0.05")
#: what a :class:`PhysicalError` can say, in the order the checks run
KINDS = ("self_support", "not_touching", "outside_area", "contradiction", "penetration")
MANIPULATOR = "_manipulator"
#: where each checked world came from (file and lines), for the robot's check when grounding starts
_SOURCES: "weakref.WeakKeyDictionary[World, tuple[Path | None, dict[Any, int]]]" = weakref.WeakKeyDictionary()


def contact_tolerance(value: Any) -> float:
    """``value`` as a contact tolerance in metres, in :data:`TOLERANCE_RANGE`.

    :raises ValueError: naming the setting, what it takes and the value given.
    """
    low, high, _, what = TOLERANCE_RANGE
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or not low < value <= high:
        raise ValueError(f"setting contact_tolerance must be {what}, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class Body:
    """One collision shape of one object, at its link's world pose, with its exact world bounds."""

    obj: str
    link: str
    shape: Shape
    link_pose: Pose
    lo: np.ndarray
    hi: np.ndarray


def _half_extents(shape: Shape, rot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centre and half extents of the world-aligned box around ``shape`` rotated by ``rot`` (exact)."""
    if shape.kind == "box":
        return np.zeros(3), np.abs(rot) @ (np.asarray(shape.size) / 2)
    if shape.kind == "cylinder":
        axis = rot[:, 2]
        return np.zeros(3), np.abs(axis) * shape.height / 2 + shape.radius * np.sqrt(np.clip(1 - axis**2, 0, 1))
    return np.zeros(3), np.full(3, shape.radius)  # sphere


def _body(obj: str, link: str, shape: Shape, link_pose: Pose) -> Body:
    if shape.kind == "mesh":
        rot = link_pose.rotation()
        if shape.bounds is not None and abs(rot[2, 2]) > 1 - 1e-9:  # upright: its bounds' corners suffice
            lo, hi = shape.bounds  # in the link frame, offset applied: exact in z, a box around it in x y
            verts = np.array([(x, y, z) for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        else:  # tilted: its hull's vertices give its lowest point exactly
            from .meshes import shape_mesh

            verts = np.asarray(shape_mesh(shape).convex_hull.vertices, dtype=float)
        world = verts @ rot.T + np.asarray(link_pose.p)
        return Body(obj, link, shape, link_pose, world.min(axis=0), world.max(axis=0))
    centre_pose = link_pose * shape.offset
    _, half = _half_extents(shape, centre_pose.rotation())
    c = np.asarray(centre_pose.p, dtype=float)
    return Body(obj, link, shape, link_pose, c - half, c + half)


def bodies(kb: "KnowledgeBase", poses: dict[str, Pose] | None = None) -> dict[str, list[Body]]:
    """The collision bodies of every object of the world that has a pose and a geometry, by object.

    :param poses: filled with the world pose of each object that has bodies.
    """
    world = kb.world
    out: dict[str, list[Body]] = {}
    for name, cls in sorted(world.classes().items()):
        if MANIPULATOR in kb.ancestors(cls) or not world.has_pose(name):
            continue
        geometry = kb.get_prop(name, "geometry", default=None)
        if geometry is None:
            continue
        pose, values = world.pose(name), world.joint_values(name)
        if poses is not None:
            poses[name] = pose
        out[name] = [_body(name, s.link, s, pose * geometry.link_pose(s.link, values)) for s in geometry.shapes]
    return out


@dataclass(frozen=True)
class _Where:
    path: Path | None
    lines: Mapping[Any, int]

    def line(self, *keys: Any) -> int | None:
        for k in keys:
            if k in self.lines:
                return self.lines[k]
        return None


def check_physical(kb: "KnowledgeBase", *, tolerance: float = CONTACT_TOLERANCE, path: str | Path | None = None,
                   lines: Mapping[Any, int] | None = None) -> None:
    """Refuse a world that cannot be (the module docstring lists what is checked).

    :param tolerance: metres of gap or overlap that still count as contact (:func:`contact_tolerance`).
    :param path: the file the world came from, for the error.
    :param lines: line of each object (key: its name) and of each ``on`` fact (key: ``("on", x, s)``).
    :raises PhysicalError: the first problem, with its kind, objects, distance, file and line.
    """
    tol = contact_tolerance(tolerance)
    where = _Where(None if path is None else Path(path), dict(lines or {}))
    ons = sorted(_on_facts(kb), key=lambda f: (where.line(f, f[1]) or 0, f))  # the first problem in the file
    for _, x, s in ons:
        if x == s:
            raise PhysicalError(f"(on {x} {x}): {x!r} cannot stand on itself", kind="self_support", objects=(x,),
                                distance=0.0, path=where.path, line=where.line(("on", x, s), x))
    poses: dict[str, Pose] = {}
    bods = bodies(kb, poses)
    by_obj: dict[str, list[str]] = {}
    for _, x, s in ons:
        by_obj.setdefault(x, []).append(s)
    surfaces: dict[str, tuple[Pose, tuple[float, float]]] = {}
    contact = functools.partial(_contact, kb, bods, poses, tol=tol, surfaces=surfaces)
    for _, x, s in ons:
        problem = contact(x, s)
        if problem is None:
            continue
        kind, distance, text = problem
        line = where.line(("on", x, s), x)
        held = [t for t in by_obj[x] if t != s and contact(x, t) is None]
        if held:
            raise PhysicalError(f"(on {x} {s}) contradicts the geometry: {x!r} stands on {held[0]!r}, and {text}",
                                kind="contradiction", objects=(x, s), distance=distance, path=where.path, line=line)
        raise PhysicalError(f"(on {x} {s}) is no contact: {text}", kind=kind, objects=(x, s), distance=distance,
                            path=where.path, line=line)
    robot = _robot_bodies(kb, bods)
    _penetrations(bods, tol, where, robot)
    if path is not None:
        _SOURCES[kb.world] = (where.path, dict(where.lines))


def _on_facts(kb: "KnowledgeBase") -> list[tuple[str, str, str]]:
    """The ``on`` facts of the world graph, sorted (read from the store: failure facts do not matter here)."""
    import pyoxigraph as ox

    from .namespaces import OBJ, WORLD

    out = set()
    for q in kb.store.quads(None, ox.NamedNode(OBJ + "on"), None, ox.DefaultGraph()):
        if isinstance(q.subject, ox.NamedNode) and isinstance(q.object, ox.NamedNode) \
                and q.subject.value.startswith(WORLD) and q.object.value.startswith(WORLD):
            out.add(("on", q.subject.value[len(WORLD):], q.object.value[len(WORLD):]))
    return sorted(out)


def source_of(world: "World") -> tuple[Path | None, dict[Any, int]]:
    """The file a checked world was loaded from and the lines of its objects and ``on`` facts
    (``(None, {})`` for a world no file made)."""
    return _SOURCES.get(world, (None, {}))


def _surface(kb: "KnowledgeBase", bods: Mapping[str, list[Body]], pose: Pose,
             support: str) -> tuple[Pose, tuple[float, float]]:
    """The support surface of ``support`` (at ``pose``) in the world: its frame (centre, +z up) and extent x y."""
    area = kb.get_prop(support, "supportArea", default=None)
    if area is not None:
        return pose * area.offset, area.size
    lo = np.min([b.lo for b in bods[support]], axis=0)
    hi = np.max([b.hi for b in bods[support]], axis=0)  # no area: the top of its bounds
    return Pose(((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, hi[2])), (hi[0] - lo[0], hi[1] - lo[1])


def _contact(kb: "KnowledgeBase", bods: Mapping[str, list[Body]], poses: Mapping[str, Pose], x: str, s: str, *,
             tol: float, surfaces: dict[str, tuple[Pose, tuple[float, float]]]) -> tuple[str, float, str] | None:
    """Why ``x`` does not rest on ``s`` (kind, distance, words), or ``None`` when it does."""
    if x not in bods or s not in bods:
        return None  # no body (a content, an object without geometry): nothing to check
    if s not in surfaces:
        surfaces[s] = _surface(kb, bods, poses[s], s)
    top, (sx, sy) = surfaces[s]
    bottom = min(float(b.lo[2]) for b in bods[x])
    gap = bottom - float(top.p[2])
    if abs(gap) > tol:
        how = "above" if gap > 0 else "below"
        return ("not_touching", gap, f"the bottom of {x!r} is {abs(gap):.3f} m {how} the top of {s!r} "
                f"(z {bottom:.3f} m, the surface at z {top.p[2]:.3f} m; tolerance {tol:g} m)")
    centre = np.asarray(poses[x].p, dtype=float)
    local = top.inv().apply(centre)
    out = max(abs(float(local[0])) - sx / 2, abs(float(local[1])) - sy / 2)
    # the area is where placements go; the top faces at its height hold an object too (a table's edge)
    for b in bods[s]:
        if abs(float(b.hi[2]) - float(top.p[2])) <= tol:
            out = min(out, float(np.max(np.maximum(b.lo[:2] - centre[:2], centre[:2] - b.hi[:2]))))
    if out > tol:
        return ("outside_area", out, f"the centre of {x!r} is {out:.3f} m outside the support area of {s!r} "
                f"({sx:g} x {sy:g} m) and its top (tolerance {tol:g} m)")
    return None


def _robot_bodies(kb: "KnowledgeBase", bods: dict[str, list[Body]]) -> str | None:
    """Add the robot's links fixed to its base to ``bods`` (under the robot's name); the robot's name."""
    from .robot_bodies import robot_shapes

    found = robot_shapes(kb)
    if found is None or found[0] in bods or not found[1]:
        return None
    name, shapes = found
    bods[name] = [_body(name, link, shape, pose) for link, pose, shape in shapes]
    return name


def _penetrations(bods: Mapping[str, list[Body]], tol: float, where: _Where, robot: str | None = None) -> None:
    """Refuse the first pair of bodies of different objects (or an object and the robot's fixed links,
    under the name ``robot``) that overlap deeper than ``tol``."""
    names = sorted(bods, key=lambda n: (where.line(n) or 0, n))  # file order: the first problem in the file
    flat = [b for name in names for b in bods[name]]
    if not flat:
        return
    lo = np.array([b.lo for b in flat])
    hi = np.array([b.hi for b in flat])
    order = {name: i for i, name in enumerate(names)}
    for i, a in enumerate(flat):
        # the overlap of a's box with every later body's box, along each axis: all above tol -> a candidate
        overlap = np.minimum(hi[i], hi[i + 1:]) - np.maximum(lo[i], lo[i + 1:])
        for k in np.nonzero(np.all(overlap > tol, axis=1))[0]:
            b = flat[i + 1 + int(k)]
            if b.obj == a.obj:
                continue  # the links of one object touch at their joints
            from .collide import signed_distance  # FCL: only for bodies this close

            d = signed_distance((a.shape, a.link_pose), (b.shape, b.link_pose))
            if d < -tol and robot in (a.obj, b.obj):
                obj, link = (b.obj, a.link) if a.obj == robot else (a.obj, b.link)
                raise PhysicalError(f"{obj!r} and the robot {robot} (its link {link}) overlap by {-d:.3f} m at the "
                                    f"robot's start configuration (tolerance {tol:g} m)", kind="penetration",
                                    objects=(obj, robot), distance=-d, path=where.path, line=where.line(obj))
            if d < -tol:
                first, second = sorted((a.obj, b.obj), key=lambda n: (where.line(n) or 0, order[n]))
                raise PhysicalError(f"{second!r} and {first!r} overlap by {-d:.3f} m (their collision shapes "
                                    f"interpenetrate; tolerance {tol:g} m)", kind="penetration",
                                    objects=(second, first), distance=-d, path=where.path,
                                    line=where.line(second, first))


def saved_world_lines(kb: "KnowledgeBase", path: str | Path) -> dict[Any, int]:
    """Lines of a saved world's objects and ``on`` facts (for :func:`check_physical`), found in its text.

    TriG and Turtle start an object's block with ``w:NAME`` at the start of a line, its ``p:on`` inside
    the block; N-Quads write full IRIs, one statement a line.
    """
    from .namespaces import OBJ, WORLD

    text = Path(path).read_text(encoding="utf-8", errors="replace").splitlines()
    quads = Path(path).suffix.lower() == ".nq"
    out: dict[Any, int] = {}
    for name in kb.world.instances():
        head = f"<{WORLD}{name}> " if quads else f"w:{name} "
        line = next((i for i, t in enumerate(text, 1) if t.startswith(head)), None)
        if line is not None:
            out[name] = line
    for _, x, t in _on_facts(kb):
        start = out.get(x, 1)
        if quads:
            needle = f"<{WORLD}{x}> <{OBJ}on> <{WORLD}{t}>"
            found = next((i for i, s in enumerate(text, 1) if s.startswith(needle)), None)
        else:  # within the object's block: up to the next line that starts a subject
            found = None
            for i in range(start, len(text) + 1):
                s = text[i - 1]
                if i > start and s and not s[0].isspace():
                    break
                if "p:on " in s and re.search(rf"w:{re.escape(t)}(?![\w.-]*\w)", s.split("p:on ", 1)[1]):
                    found = i
                    break
        if found is not None:
            out[("on", x, t)] = found
    return out
