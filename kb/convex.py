"""Convex collision parts of mesh shapes: one definition for the simulation, collision checks and load checks.

A mesh shape collides as its convex hull (``pc:collision "hull"``) or as the
convex parts CoACD finds (``"decomposition"``), cached on disk keyed by the
mesh file's SHA-256, its scale, offset and the settings. The physics scene
(:mod:`grounding.sim.objects`), collision checking (:mod:`kb.collide`) and the
physical checks of a loaded world (:mod:`kb.physical`) all read these parts.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

from .errors import GroundingError
from .meshes import file_hash, shape_mesh
from .values import Shape

__all__ = ["COACD", "cache_dir", "convex_parts"]


#: CoACD settings of a decomposition (part of the cache key); the seed makes it repeatable
COACD = {"threshold": 0.05, "max_convex_hull": 16, "seed": 0, "preprocess_mode": "auto"}


def cache_dir() -> Path:
    """Where derived geometry is cached: ``$PRAGMATA_CACHE`` or ``~/.cache/pragmata``."""
    root = Path(os.environ.get("PRAGMATA_CACHE") or Path.home() / ".cache" / "pragmata")
    return root / "convex"


def convex_parts(shape: Shape) -> list[Path]:
    """The convex collision parts of a mesh shape as OBJ files (vertices in the link frame).

    ``hull``: the mesh's convex hull. ``decomposition``: CoACD's convex parts
    (seeded, :data:`COACD`). Both are cached under :func:`cache_dir`, keyed by
    the SHA-256 of the mesh file with the scale, offset and settings, so a
    changed file or setting is decomposed anew.
    """
    if shape.kind != "mesh" or not shape.mesh:
        raise GroundingError(f"shape {shape.kind!r} has no mesh to decompose")
    key_text = json.dumps([file_hash(shape.mesh), shape.scale, list(shape.offset.p), list(shape.offset.q),
                           shape.collision, COACD], sort_keys=True)
    key = hashlib.sha256(key_text.encode()).hexdigest()[:24]
    folder = cache_dir() / key
    done = folder / "parts.json"
    if done.is_file():
        names = json.loads(done.read_text())
        paths = [folder / n for n in names]
        if all(p.is_file() for p in paths):
            return paths
    mesh = shape_mesh(shape)
    if shape.collision == "hull":
        parts = [(np.asarray(mesh.convex_hull.vertices), np.asarray(mesh.convex_hull.faces))]
    else:
        import coacd

        coacd.set_log_level("error")
        parts = coacd.run_coacd(coacd.Mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces)), **COACD)
    import trimesh

    folder.mkdir(parents=True, exist_ok=True)
    names = []
    for i, (v, f) in enumerate(parts):
        name = f"part{i}.obj"
        tmp = folder / f"{name}.{os.getpid()}.tmp"  # per process: two processes may decompose one mesh at once
        trimesh.Trimesh(np.asarray(v), np.asarray(f), process=False).export(str(tmp), file_type="obj")
        os.replace(tmp, folder / name)
        names.append(name)
    tmp = folder / f"parts.json.{os.getpid()}.tmp"
    tmp.write_text(json.dumps(names))
    os.replace(tmp, done)
    return [folder / n for n in names]
