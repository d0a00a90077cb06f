"""Mesh files of ``pc:Mesh`` shapes: where they are, how they are read, and their solid form.

A ``pc:mesh`` value is a path relative to the Turtle file that states it, or
``package:NAME/path`` for a file shipped inside an installed Python
distribution (located with :func:`importlib.util.find_spec`, which finds a
top-level package without importing it: a Turtle file never makes pragmata
run code). Files are read with trimesh (OBJ, STL, PLY, GLB/GLTF, ...; a scene
of several meshes is concatenated), once per path (cached).

The shape's ``scale`` (``pc:unit`` times ``pc:scale``) applies to the raw file
coordinates; :func:`shape_mesh` gives the mesh in the *link* frame (the
shape's offset applied), which is what footprints, support areas, grasp
generation, collision and pictures use.

Solid form (:func:`solid`): the mesh itself when it is watertight, else its
convex hull (scanned meshes are often open); mass and inertia are computed
from it by trimesh.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .extras import install_hint
from .pose import Pose

if TYPE_CHECKING:  # pragma: no cover
    import trimesh

    from .values import Shape

#: metres per unit of a ``pc:unit`` value
UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254}

__all__ = ["UNITS", "MeshFileError", "file_hash", "load_raw", "primitive_mesh", "resolve_mesh_path", "shape_mesh",
           "solid"]


class MeshFileError(ValueError):
    """A mesh file that is missing or unreadable; the caller adds the Turtle file and line."""


def resolve_mesh_path(text: str, base: Path | None) -> Path:
    """The file a ``pc:mesh`` value names.

    :param text: ``relative/path.obj`` (against ``base``), an absolute path, or ``package:NAME/rel/path``.
    :param base: folder of the Turtle file that states the value.
    :raises MeshFileError: for an unknown package or a file that does not exist.
    """
    if text.startswith("package:"):
        rest = text[len("package:"):].lstrip("/")
        name, _, rel = rest.partition("/")
        if not name.isidentifier() or not rel:
            raise MeshFileError(f"pc:mesh {text!r}: expected 'package:NAME/path/in/package'")
        spec = importlib.util.find_spec(name)  # a top-level name: located, not imported
        if spec is None or not spec.submodule_search_locations:
            raise MeshFileError(f"pc:mesh {text!r}: no installed package {name!r}{install_hint(name)}")
        path = Path(list(spec.submodule_search_locations)[0]) / rel
    else:
        path = Path(text)
        if not path.is_absolute():
            path = (base or Path.cwd()) / path
    if not path.is_file():
        raise MeshFileError(f"pc:mesh {text!r}: no such file {path}")
    return path.resolve()


@functools.lru_cache(maxsize=64)
def load_raw(path: str) -> "trimesh.Trimesh":
    """The mesh in ``path`` in file coordinates (do not modify: it is shared).

    :raises MeshFileError: if trimesh cannot read it, it has no triangles, a vertex that is not finite
        (trimesh's processing would silently drop it), or all its vertices lie in one plane (no volume:
        it cannot collide, nor have a convex hull).
    """
    import trimesh

    try:
        loaded = trimesh.load(path, force="mesh", process=False)
    except Exception as e:  # trimesh raises many kinds for a bad file
        raise MeshFileError(f"mesh file {path} cannot be read: {e}") from None
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise MeshFileError(f"mesh file {path} has no triangles")
    vertices = np.asarray(loaded.vertices, dtype=float)
    bad = np.flatnonzero(~np.isfinite(vertices).all(axis=1))
    if len(bad):
        raise MeshFileError(f"mesh file {path}: vertex {int(bad[0]) + 1} ({' '.join(f'{v:g}' for v in vertices[bad[0]])}) "
                            f"is not finite ({len(bad)} such vertices)")
    centred = vertices - vertices.mean(axis=0)
    extent = float(np.abs(centred).max()) if len(centred) else 0.0
    if extent == 0.0 or np.linalg.matrix_rank(centred, tol=1e-9 * extent) < 3:
        raise MeshFileError(f"mesh file {path} is flat: all its vertices lie in one plane (or line), so it "
                            "encloses no volume; a collision mesh needs a solid")
    loaded.process()
    return loaded


@functools.lru_cache(maxsize=64)
def file_hash(path: str) -> str:
    """SHA-256 of a mesh file's bytes (keys caches of derived geometry)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _transformed(path: str, scale: float, offset: Pose) -> "trimesh.Trimesh":
    mesh = load_raw(path).copy()
    m = np.eye(4)
    m[:3, :3] *= scale
    mesh.apply_transform(offset.matrix() @ m)
    return mesh


@functools.lru_cache(maxsize=128)
def _shape_mesh_cached(path: str, scale: float, offset: tuple[Any, ...]) -> "trimesh.Trimesh":
    return _transformed(path, scale, Pose(offset[:3], offset[3:]))


def shape_mesh(shape: "Shape") -> "trimesh.Trimesh":
    """A mesh shape's triangles in its link's frame (scale and offset applied; shared, do not modify)."""
    if shape.kind != "mesh" or not shape.mesh:
        raise ValueError(f"shape {shape.kind!r} is not a mesh")
    return _shape_mesh_cached(shape.mesh, shape.scale, (*shape.offset.p, *shape.offset.q))


def primitive_mesh(shape: "Shape") -> "trimesh.Trimesh":
    """A box, cylinder or sphere shape as a triangle mesh in its link frame (its offset applied).

    :raises ValueError: for a mesh shape (use :func:`shape_mesh`).
    """
    import trimesh

    m = shape.offset.matrix()
    if shape.kind == "box":
        return trimesh.creation.box(extents=shape.size, transform=m)
    if shape.kind == "cylinder":
        return trimesh.creation.cylinder(radius=shape.radius, height=shape.height, sections=32, transform=m)
    if shape.kind == "sphere":
        sph = trimesh.creation.icosphere(subdivisions=3, radius=shape.radius)
        sph.apply_transform(m)
        return sph
    raise ValueError(f"a {shape.kind} shape is not a primitive")


def solid(mesh: "trimesh.Trimesh") -> "trimesh.Trimesh":
    """The mesh if it is watertight (a solid trimesh can integrate), else its convex hull."""
    return mesh if mesh.is_watertight and mesh.volume > 0 else mesh.convex_hull
