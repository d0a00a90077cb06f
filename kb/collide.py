"""FCL collision geometry of the kb's shapes: the one mapping from :class:`~kb.values.Shape` to FCL.

Collision checking in grounding (:mod:`grounding.sim.collision`) and the
physical checks of a loaded world (:mod:`kb.physical`) build their FCL objects
here, so both see the same bodies: a box, cylinder or sphere as the FCL
primitive, a mesh as its convex parts (:func:`kb.convex.convex_parts`, the
same parts the physics scene uses). FCL is mplib's bundled copy; importing
this module costs the import of mplib's core (:mod:`kb.mplib_core`), so
:mod:`kb.physical` imports it only when a pair of bodies is close enough to
need it.
"""

from __future__ import annotations

import functools
from typing import Sequence

import numpy as np

from . import mplib_core as _mplib_core  # noqa: F401  (before mplib.pymp: mplib's planner is not imported)
from mplib.pymp import Pose as MPose
from mplib.pymp.collision_detection import fcl

from .convex import convex_parts
from .errors import GroundingError
from .pose import Pose
from .values import Shape

__all__ = ["fcl_geometry", "fcl_object", "fcl_parts", "mpose", "signed_distance"]


def mpose(pose: Pose) -> MPose:
    """A kb pose as an mplib pose (both ``w x y z``)."""
    return MPose(np.asarray(pose.p, dtype=float), np.asarray(pose.q, dtype=float))


def fcl_geometry(shape: Shape, padding: float = 0.0) -> fcl.CollisionGeometry:
    """An FCL geometry for ``shape``, grown by ``padding`` metres on every side."""
    if shape.kind == "box":
        return fcl.Box(*(s + 2 * padding for s in shape.size))
    if shape.kind == "cylinder":
        return fcl.Cylinder(shape.radius + padding, shape.height + 2 * padding)
    if shape.kind == "sphere":
        return fcl.Sphere(shape.radius + padding)
    raise GroundingError("a mesh shape is several convex parts: use fcl_parts")


def fcl_parts(shape: Shape, padding: float = 0.0) -> list[tuple[fcl.CollisionGeometry, Pose]]:
    """FCL geometries of ``shape`` with their offsets: one for a primitive, the convex parts of a mesh."""
    if shape.kind != "mesh":
        return [(fcl_geometry(shape, padding), shape.offset)]
    out: list[tuple[fcl.CollisionGeometry, Pose]] = []
    for part in convex_parts(shape):  # the same parts as in the physics scene, in the link frame
        verts, faces = _part(str(part), padding)
        out.append((fcl.Convex(verts, faces, True), Pose()))
    return out


@functools.lru_cache(maxsize=256)
def _part(path: str, padding: float) -> tuple[np.ndarray, np.ndarray]:
    import trimesh

    mesh = trimesh.load(path, force="mesh", process=False).convex_hull  # type: ignore[union-attr,attr-defined]
    verts = np.asarray(mesh.vertices, dtype=float)
    if padding > 0:  # grow the part along its vertex normals
        verts = verts + np.asarray(mesh.vertex_normals) * padding
    return verts, np.asarray(mesh.faces, dtype=np.int32)


def fcl_object(name: str, pose: Pose, shapes: Sequence[Shape], padding: float = 0.0) -> fcl.FCLObject:
    """One FCL object named ``name`` at ``pose`` made of ``shapes`` (offsets in that frame)."""
    parts = [gp for s in shapes for gp in fcl_parts(s, padding)]
    geoms = [fcl.CollisionObject(g) for g, _ in parts]
    return fcl.FCLObject(name, mpose(pose), geoms, [mpose(p) for _, p in parts])


def signed_distance(a: tuple[Shape, Pose], b: tuple[Shape, Pose]) -> float:
    """The signed distance between two shapes at their link's world poses (negative: penetration depth).

    A mesh counts part by part (the smallest distance over its convex parts).
    """
    request = fcl.DistanceRequest(enable_signed_distance=True)
    objs = []
    for shape, link in (a, b):
        objs.append([fcl.CollisionObject(g, mpose(link * off)) for g, off in fcl_parts(shape)])
    return min(float(fcl.distance(x, y, request).min_distance) for x in objs[0] for y in objs[1])
