"""Grasps generated from an object's own geometry for a parallel two-finger hand.

Two patterns (declared in Turtle like ``pc:RingGrasps``, expanded by
:func:`kb.props.expand_pattern`):

* ``pc:BoxGrasps`` — top and side grasps on the faces of the object's largest
  box shape: the fingers close across a box dimension that fits the hand, the
  tool frame sits as deep between the fingers as the finger depth allows.
* ``pc:AntipodalGrasps`` — ``pc:samples`` surface points drawn from the
  object's triangles (seeded, ``pc:seed``); from each a ray goes into the
  object inside the friction cone; where it leaves, the two contacts form an
  antipodal pair if both surface normals lie within the friction cone
  (half-angle ``atan(pc:friction)``) of the closing axis. Each pair is tried
  with approach directions around its axis; a candidate is kept if the pair
  fits the hand's opening, the object does not reach the palm (finger depth),
  and the hand does not come from below the support.

Frame convention (both patterns, and every ``pc:Grasp``; docs/grasps.md):
the grasp frame is the pose of the hand's tool frame in the object frame;
its ``+z`` is the approach direction (out of the palm, towards the object),
``+y`` the closing axis (the line through both finger pads), ``x = y × z``.
The approach frame is the grasp frame moved back along its ``-z`` by
``pc:approachDistance``.

Quality, by which grasps are ranked (lower is better, stated so it can be
checked): for antipodal grasps ``angle / cone + distance / size`` — the larger
of the two contact angles to the closing axis over the cone half-angle, plus
the distance of the closing axis from the centre of mass over the object's
largest extent. Box grasps: the distance of the closing axis from the box
centre, then the width (narrower first). Ties keep generation order.

Fit (:func:`grasp_misfit`): whether a grasp, written or generated, fits a hand's
opening, closed gap (:func:`closed_gap`, the one accessor) and finger depth;
:mod:`kb.graspsets` drops those that do not.

Why ray casting is done by trimesh (with ``rtree``) and sampling by
trimesh's seeded surface sampler: both are library code; only the antipodal
test and the hand filters are written here.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .pose import Pose
from .values import Geometry, Grasp

if TYPE_CHECKING:  # pragma: no cover
    import trimesh

__all__ = ["HandSpec", "MISFITS", "Misfit", "NoFit", "antipodal_grasps", "box_grasps", "closed_gap", "grasp_misfit",
           "grasp_widths", "object_mesh"]

#: clearance between the object and the palm (metres)
PALM_CLEARANCE = 0.005
#: extra opening on each side before closing (pre-grasp = width + 2 * this, at most the hand's opening)
PRE_MARGIN = 0.006
#: the least extra opening on each side for a grasp to be made at all (a 7 cm box in the Panda's 8 cm hand)
MIN_PRE_MARGIN = 0.004
#: narrowest antipodal pair kept (a thin wall pinched at its rim is fine; scan noise is not)
MIN_WIDTH = 0.001
#: how far the fingers stand out beyond the opening (finger thickness, with margin), metres
FINGER_THICKNESS = 0.015


@dataclass(frozen=True)
class HandSpec:
    """What grasp generation knows of a hand type (its ``p:<name>`` class, a subclass of ``p:_hand``).

    ``closed_gap``: the gap between the pads with the hand closed (0 when they touch): nothing thinner
    can be held.
    """

    name: str
    max_opening: float
    finger_depth: float
    tcp_inset: float = 0.02
    finger_width: float = 0.02
    closed_gap: float = 0.0

    def __post_init__(self) -> None:
        if self.max_opening <= 0 or self.finger_depth <= 0 or self.tcp_inset < 0:
            raise ValueError(f"hand type {self.name!r}: pc:maxOpening and pc:fingerDepth must be positive, "
                             f"pc:tcpInset not negative")
        if not 0.0 <= self.closed_gap < self.max_opening:
            raise ValueError(f"hand type {self.name!r}: closed gap {self.closed_gap} must be at least 0 and less "
                             f"than the opening {self.max_opening}")
        if self.tcp_inset >= self.finger_depth:
            raise ValueError(f"hand type {self.name!r}: pc:tcpInset {self.tcp_inset} must be less than "
                             f"pc:fingerDepth {self.finger_depth}")

    @property
    def widest(self) -> float:
        """The widest object the hand can take with the least pre-grasp margin (:data:`MIN_PRE_MARGIN`)."""
        return self.max_opening - 2 * MIN_PRE_MARGIN

    @property
    def reach(self) -> float:
        """How far the object may extend from the tool frame towards the palm."""
        return self.finger_depth - self.tcp_inset - PALM_CLEARANCE


def closed_gap(hand: HandSpec) -> float:
    """The gap the fingers leave when closed (m): the one place grasp fit reads it (measured from the URDF
    where the hand type says ``pc:measuredOn``, else ``pc:closedGap``, else 0: fingers that close to touching)."""
    return hand.closed_gap


#: kinds of :class:`Misfit`: the object is wider than the hand opens, no wider than the gap the
#: closed fingers leave, or reaches the palm
MISFITS = ("too_wide", "too_narrow", "too_deep")


@dataclass(frozen=True)
class Misfit:
    """Why a grasp does not fit a hand: ``kind`` (:data:`MISFITS`), the grasp's ``value`` and the hand's
    ``limit`` (metres) and ``what`` they measure."""

    kind: str
    value: float
    limit: float
    what: str

    def text(self) -> str:
        verb = {"too_wide": "more than", "too_narrow": "not more than", "too_deep": "more than"}[self.kind]
        return f"{self.what} {self.value:.4f} m is {verb} the hand's {self._limit_name()} {self.limit:.4f} m"

    def _limit_name(self) -> str:
        return {"too_wide": "opening" if self.what == "pre-grasp opening" else "widest grasp (opening - 2 x "
                f"{MIN_PRE_MARGIN * 1000:g} mm)", "too_narrow": "closed gap",
                "too_deep": "finger depth behind the tool frame (fingerDepth - tcpInset)"}[self.kind]


class NoFit(ValueError):
    """A generated pattern that applies to the object but gives no grasp the hand can make (``misfit``: why)."""

    def __init__(self, message: str, misfit: Misfit) -> None:
        super().__init__(message)
        self.misfit = misfit


def grasp_misfit(grasp: Grasp, hand: HandSpec) -> Misfit | None:
    """Why ``grasp`` does not fit ``hand``, or ``None`` if it does.

    With the object's width known (generated grasps): it must be at most :attr:`HandSpec.widest`
    and more than the closed gap (:func:`closed_gap`). A written grasp states no width, only its
    openings: the hand must open to its pre-grasp opening, and that opening (more than the object's
    width) must be more than the closed gap of a hand whose fingers stop apart (a pre-grasp opening of 0
    on a hand that closes fully is a contact grasp, such as a suction cup's). With the object's depth behind the tool frame known,
    it must not reach the palm (``fingerDepth - tcpInset``).
    """
    eps = 1e-9
    gap = closed_gap(hand)
    if grasp.width is not None:
        if grasp.width > hand.widest + eps:
            return Misfit("too_wide", grasp.width, hand.widest, "object width")
        if grasp.width <= gap + eps:
            return Misfit("too_narrow", grasp.width, gap, "object width")
    else:
        if grasp.pre_grasp > hand.max_opening + eps:
            return Misfit("too_wide", grasp.pre_grasp, hand.max_opening, "pre-grasp opening")
        if gap > eps and grasp.pre_grasp <= gap + eps:  # gap 0 and pre-grasp 0: a contact grasp (suction)
            return Misfit("too_narrow", grasp.pre_grasp, gap, "pre-grasp opening")
    palm = hand.finger_depth - hand.tcp_inset
    if grasp.depth is not None and grasp.depth > palm + eps:
        return Misfit("too_deep", grasp.depth, palm, "object depth behind the tool frame")
    return None


def grasp_widths(width: float, hand: HandSpec) -> tuple[float, float, float]:
    """Approach, pre-grasp and closing openings for an object ``width`` across the closing axis."""
    return (min(width + 0.04, hand.max_opening), min(width + 2 * PRE_MARGIN, hand.max_opening),
            max(0.0, width - 0.01))


def _frame(x: np.ndarray, y: np.ndarray, z: np.ndarray, p: np.ndarray) -> Pose:
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, y, z, p
    return Pose.from_matrix(m)


def _grasp(name: str, x: np.ndarray, y: np.ndarray, z: np.ndarray, p: np.ndarray, width: float, hand: HandSpec,
           approach: float, tags: frozenset[str], rank: int, source: str, depth: float) -> Grasp:
    g = _frame(x, y, z, p)
    widths = grasp_widths(width, hand)
    return Grasp(name, g, g * Pose((0.0, 0.0, -approach)), widths[0], widths[1], widths[2], "base", tags, rank,
                 source, float(width), max(0.0, float(depth)))


# --- boxes ------------------------------------------------------------------------------
def box_grasps(geo: Geometry, hand: HandSpec, *, faces: tuple[str, ...] = ("top", "side"),
               height_fraction: float = 0.5, approach: float = 0.1, tags: frozenset[str] = frozenset(),
               rank0: int = 0, source: str = "") -> list[Grasp]:
    """Top and side grasps on the largest box of the base link.

    :raises ValueError: if the object has no box shape, or no face fits the hand.
    """
    boxes = [s for s in geo.shapes if s.kind == "box" and s.link == "base"]
    if not boxes:
        raise ValueError("grasp pattern pc:BoxGrasps needs a pc:Box shape on the base link")
    box = max(boxes, key=lambda s: float(np.prod(s.size)))
    rot = box.offset.rotation()
    centre = np.asarray(box.offset.p)
    axes = [rot[:, i] for i in range(3)]
    up_i = int(np.argmax([abs(a[2]) for a in axes]))
    up = axes[up_i] * (1.0 if axes[up_i][2] > 0 else -1.0)
    su = box.size[up_i]
    horiz = [(axes[i], box.size[i]) for i in range(3) if i != up_i]
    found: list[tuple[float, float, int, str, tuple[np.ndarray, ...], float, float]] = []

    def add(name: str, x: np.ndarray, y: np.ndarray, z: np.ndarray, p: np.ndarray, w: float, dist: float,
            depth: float) -> None:
        found.append((dist, w, len(found), name, (x, y, z, p), w, depth))

    if "top" in faces:
        s = min(su / 2, hand.reach, su - hand.tcp_inset - 0.005)
        if s > 0.005:
            p = centre + up * (su / 2 - s)
            z = -up
            for k, (c, w) in enumerate(horiz):
                if w > hand.widest:
                    continue
                for sign, tag in ((1.0, "a"), (-1.0, "b")):
                    y = c * sign
                    add(f"box_top_{k}{tag}", np.cross(y, z), y, z, p, w, su / 2 - s, s)
    if "side" in faces:
        for k, (n, depth) in enumerate(horiz):
            other, w = horiz[1 - k]
            if w > hand.widest:
                continue
            s = min(depth / 2, hand.reach)
            h = su * height_fraction
            for sign, tag in ((1.0, "a"), (-1.0, "b")):
                normal = n * sign
                z = -normal
                x = up
                y = np.cross(z, x)
                p = centre + normal * (depth / 2 - s) + up * (h - su / 2)
                add(f"box_side_{k}{tag}", x, y, z, p, w, abs(h - su / 2) + (depth / 2 - s), s)
    if not found:
        narrowest = min(w for _, w in horiz)
        text = (f"pc:BoxGrasps: no face of the box {tuple(round(v, 3) for v in box.size)} fits hand "
                f"{hand.name!r} (widest {hand.widest:.3f} m)")
        if narrowest > hand.widest:
            raise NoFit(text, Misfit("too_wide", narrowest, hand.widest, "object width"))
        raise ValueError(text)
    found.sort(key=lambda f: (round(f[0], 6), round(f[1], 6), f[2]))
    return [_grasp(name, frame[0], frame[1], frame[2], frame[3], w, hand, approach, tags, rank0 + i, source, d)
            for i, (_, _, _, name, frame, w, d) in enumerate(found)]


# --- any shape --------------------------------------------------------------------------
def object_mesh(geo: Geometry, *, as_collides: bool = True) -> "trimesh.Trimesh":
    """The base link's shapes as one triangle mesh in the object frame.

    :param as_collides: a mesh that collides as its convex hull is taken as that hull (grasps are
        generated against what the fingers will touch in the simulation).
    """
    import trimesh

    from .meshes import primitive_mesh, shape_mesh

    parts = []
    for s in geo.shapes:
        if s.link != "base":
            continue
        if s.kind != "mesh":
            parts.append(primitive_mesh(s))
            continue
        mesh = shape_mesh(s)
        parts.append(mesh.convex_hull if as_collides and s.collision == "hull" else mesh)
    if not parts:
        raise ValueError("the object has no shapes on its base link")
    joined: trimesh.Trimesh = parts[0] if len(parts) == 1 else trimesh.util.concatenate(parts)  # type: ignore[assignment]
    return joined


def _perpendicular(a: np.ndarray, prefer: np.ndarray) -> np.ndarray:
    v = prefer - float(prefer @ a) * a
    if np.linalg.norm(v) < 1e-6:
        v = np.array([1.0, 0.0, 0.0]) - a[0] * a
    return v / np.linalg.norm(v)


def antipodal_grasps(geo: Geometry, hand: HandSpec, *, samples: int = 200, count: int = 16, seed: int = 0,
                     friction: float = 0.5, approaches: int = 8, approach: float = 0.1,
                     tags: frozenset[str] = frozenset(), rank0: int = 0, source: str = "") -> list[Grasp]:
    """The best ``count`` antipodal grasps among ``samples`` seeded surface samples (see the module docstring).

    The outcome is a pure function of the arguments (seeded sampling; a mesh file is read once per process,
    :func:`kb.meshes.load_raw`), so it is computed once per process and argument set: every knowledge base
    loaded in one process (a server, a sweep, tests) shares it instead of casting the rays again.

    :raises ValueError: for bad parameters, or when no sample gives a grasp the hand can make
        (:class:`NoFit` when the object is wider than the hand opens).
    """
    outcome = _antipodal_outcome(geo, hand, samples, count, seed, friction, approaches, approach, tags, rank0,
                                 source)
    if isinstance(outcome, NoFit):
        raise NoFit(str(outcome), outcome.misfit)  # a new exception each time: a cached one would keep its traceback
    if isinstance(outcome, ValueError):
        raise ValueError(str(outcome))
    return list(outcome)


@functools.lru_cache(maxsize=256)
def _antipodal_outcome(geo: Geometry, hand: HandSpec, samples: int, count: int, seed: int, friction: float,
                       approaches: int, approach: float, tags: frozenset[str], rank0: int, source: str
                       ) -> tuple[Grasp, ...] | ValueError:
    """:func:`antipodal_grasps`' grasps, or the error it raises, as a value that can be cached."""
    try:
        return tuple(_antipodal(geo, hand, samples=samples, count=count, seed=seed, friction=friction,
                                approaches=approaches, approach=approach, tags=tags, rank0=rank0, source=source))
    except ValueError as e:
        return e


def _antipodal(geo: Geometry, hand: HandSpec, *, samples: int, count: int, seed: int, friction: float,
               approaches: int, approach: float, tags: frozenset[str], rank0: int, source: str) -> list[Grasp]:
    import trimesh
    from trimesh.ray.ray_triangle import RayMeshIntersector

    from .meshes import solid

    if samples < 1 or count < 1 or approaches < 1:
        raise ValueError(f"pc:samples {samples}, pc:count {count} must be at least 1")
    if friction <= 0:
        raise ValueError(f"pc:friction {friction} must be positive")
    mesh = object_mesh(geo)
    cone = math.atan(friction)
    rng = np.random.default_rng(seed)
    points, faces = trimesh.sample.sample_surface(mesh, samples, seed=rng)
    normals = np.asarray(mesh.face_normals)[faces]
    # ray directions: into the object, tilted at random inside half the friction cone
    tilt = rng.uniform(0.0, cone / 2, samples)
    turn = rng.uniform(0.0, 2 * math.pi, samples)
    dirs = np.empty_like(normals)
    for i in range(samples):
        n = -normals[i]
        u = _perpendicular(n, np.array([0.0, 0.0, 1.0]))
        v = np.cross(n, u)
        dirs[i] = math.cos(tilt[i]) * n + math.sin(tilt[i]) * (math.cos(turn[i]) * u + math.sin(turn[i]) * v)
    hits, ray_idx, tri_idx = RayMeshIntersector(mesh).intersects_location(points + dirs * 1e-6, dirs,
                                                                          multiple_hits=True)
    first: dict[int, tuple[float, np.ndarray, int]] = {}
    for h, r, t in zip(hits, ray_idx, tri_idx):
        d = float(np.linalg.norm(h - points[r]))
        if d > 1e-3 and (r not in first or d < first[r][0]):
            first[int(r)] = (d, h, int(t))
    com = np.asarray(solid(mesh).center_mass)
    size = float(max(mesh.extents))
    verts = np.asarray(mesh.vertices)
    bottom = float(mesh.bounds[0][2])
    up = np.array([0.0, 0.0, 1.0])
    cands: list[tuple[float, int, np.ndarray, np.ndarray, np.ndarray, np.ndarray, float, float]] = []
    for r in sorted(first):
        w, q, t = first[r]
        if not MIN_WIDTH <= w <= hand.widest:
            continue
        p = points[r]
        a = (q - p) / w  # closing axis, from the sampled contact into the object
        nq = np.asarray(mesh.face_normals)[t]
        ang_p = math.acos(max(-1.0, min(1.0, float(-normals[r] @ a))))
        ang_q = math.acos(max(-1.0, min(1.0, float(nq @ a))))
        if max(ang_p, ang_q) > cone:
            continue
        c = (p + q) / 2
        d_com = float(np.linalg.norm(np.cross(com - c, a)))
        quality = max(ang_p, ang_q) / cone + d_com / size
        u = _perpendicular(a, -up)  # the most top-down approach first
        v = np.cross(a, u)
        rel = verts - c
        ys = np.abs(rel @ a)
        app_w, pre_w, _ = grasp_widths(w, hand)
        lateral = ys <= app_w / 2 + FINGER_THICKNESS
        for k in range(approaches):
            phi = 2 * math.pi * k / approaches
            z = math.cos(phi) * u + math.sin(phi) * v
            if float(z @ up) > 0.5:  # from below the support
                continue
            x = np.cross(a, z)
            tips = c + z * hand.tcp_inset
            if min(float((tips + a * w / 2)[2]), float((tips - a * w / 2)[2])) < bottom + 0.005:
                continue  # a fingertip below the object's bottom (in the support)
            zs = rel @ z
            column = lateral & (np.abs(rel @ x) <= hand.finger_width / 2) & (zs <= hand.tcp_inset) & \
                (zs >= -(hand.finger_depth + approach))
            behind = 0.0
            if column.any():
                behind = -float(zs[column].min())
                if behind > hand.reach:
                    continue  # the object reaches the palm
                if float(ys[column].max()) > pre_w / 2:
                    continue  # wider than the pre-grasp opening somewhere along the finger pads
            cands.append((quality, len(cands), x, a, z, c, w, behind))
    cands.sort(key=lambda cd: (round(cd[0], 9), cd[1]))
    chosen: list[tuple[float, int, np.ndarray, np.ndarray, np.ndarray, np.ndarray, float, float]] = []
    for cd in cands:
        if any(np.linalg.norm(cd[5] - o[5]) < 0.01 and abs(float(cd[3] @ o[3])) > math.cos(math.radians(20))
               and float(cd[4] @ o[4]) > math.cos(math.radians(30)) for o in chosen):
            continue
        chosen.append(cd)
        if len(chosen) == count:
            break
    if not chosen:
        text = (f"pc:AntipodalGrasps: none of {samples} samples (seed {seed}) gives a grasp that fits "
                f"hand {hand.name!r} (widest {hand.widest:.3f} m, reach {hand.reach:.3f} m)")
        narrowest = float(min(mesh.extents))
        if narrowest > hand.widest:  # wider than the hand opens in every direction
            raise NoFit(text, Misfit("too_wide", narrowest, hand.widest, "object width"))
        raise ValueError(text)
    return [_grasp(f"antipodal_{i}", x, y, z, c, w, hand, approach, tags, rank0 + i, source, d)
            for i, (_, _, x, y, z, c, w, d) in enumerate(chosen)]


def quality_of(grasp: Grasp, geo: Geometry) -> dict[str, Any]:
    """Distance of a grasp's closing axis from the centre of mass (for reports and tests)."""
    from .meshes import solid

    com = np.asarray(solid(object_mesh(geo)).center_mass)
    rot = grasp.grasp_frame.rotation()
    c = np.asarray(grasp.grasp_frame.p)
    return {"axis_com_distance": float(np.linalg.norm(np.cross(com - c, rot[:, 1])))}
