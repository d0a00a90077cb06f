"""The scene a trace was made from: recorded with the trace, and opened again for its pictures.

A trace's ``scene_file`` (:func:`scene_record`) holds the scene file's path as
the run was given it, the SHA-256 of its bytes, its size and — up to
:data:`MAX_EMBEDDED_BYTES` — its text. The text makes a trace stand alone:
``pragmata report TRACE`` and ``pragmata view TRACE`` load the scene from it
(:func:`open_trace_scene`) into a knowledge base with the packaged ontology
(and any ``--ontology`` folders), and draw the start, the end, the motion and
the 3D view without the scene file. Why the text and not the geometry: the
pictures read the whole world graph (classes, grasps, articulated links,
meshes, states), which the scene and the ontology say once; a few kilobytes
of YAML give all of it, where a copy of the derived geometry would state the
ontology's facts a second time and grow with every mesh.

Without the text (a scene over the limit) the file at the recorded path is
used if its SHA-256 is the recorded one. A scene given explicitly must match
the recorded SHA-256. When nothing fits — a trace without ``scene_file``
(written before traces held it), a missing or changed file, a recorded scene
that no longer loads with this ontology — :func:`open_trace_scene` returns
the reason as a :class:`SceneUnavailable` value, and the report is written
without the geometry pictures, saying why.
"""

from __future__ import annotations

import hashlib
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping

from kb.errors import GroundingError, LocatedError, PragmataError

if TYPE_CHECKING:
    from kb.knowledge import KnowledgeBase

__all__ = ["MAX_EMBEDDED_BYTES", "SceneUnavailable", "open_trace_scene", "scene_record"]

#: scene files up to this size are embedded in the trace as text (a 1000-object scene is about 100 kB)
MAX_EMBEDDED_BYTES = 1 << 20


@dataclass(frozen=True)
class SceneUnavailable:
    """Why a trace's scene cannot be opened: ``kind`` is ``not_recorded``, ``missing``, ``changed`` or
    ``does_not_load``; ``text`` says it as a sentence."""

    kind: str
    text: str


def _digest(raw: bytes) -> str:
    return hashlib.sha256(raw).hexdigest()


def scene_record(path: str | Path) -> dict[str, Any]:
    """What a trace records of the scene file at ``path``: ``{"path", "sha256", "bytes", "text"}``
    (``text`` is ``None`` for a file over :data:`MAX_EMBEDDED_BYTES` or not UTF-8).

    :raises GroundingError: when the file cannot be read.
    """
    src = Path(path)
    try:
        raw = src.read_bytes()
    except OSError as e:
        raise GroundingError(f"cannot read the scene file {src}: {e.strerror or e}") from None
    text: str | None = None
    if len(raw) <= MAX_EMBEDDED_BYTES:
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError:
            text = None
    return {"path": str(src), "sha256": _digest(raw), "bytes": len(raw), "text": text}


def _load(kb: "KnowledgeBase", path: Path, robot: str | None, shown: str, seed: int) -> SceneUnavailable | None:
    from kb import load_scene

    try:
        load_scene(kb, path, robot=robot, seed=seed)  # a drawn layout is drawn again from the run's seed
    except LocatedError as e:
        where = f"{shown}:{e.line}" if e.line is not None else shown
        return SceneUnavailable("does_not_load", f"the scene {where} does not load: {e.message}")
    except PragmataError as e:
        return SceneUnavailable("does_not_load", f"the scene {shown} does not load: {e}")
    return None


def open_trace_scene(kb: "KnowledgeBase", trace: Mapping[str, Any], scene: str | Path | None = None
                     ) -> SceneUnavailable | None:
    """Load the run's scene into ``kb``'s (empty) world, with the trace's robot; ``None`` when it worked.

    :param scene: a scene file given by the user (else the trace's embedded text, else its recorded path).
    :returns: why the scene cannot be opened (see the module docstring); the world is then unchanged.
    :raises GroundingError: when ``scene`` is given and is not the scene the trace records (other SHA-256),
        or cannot be read.
    """
    robot = str(trace["robot"]) if trace.get("robot") else None
    seed = int(trace.get("seed", 0))
    rec = trace.get("scene_file")
    if scene is not None:
        given = Path(scene)
        if not given.is_file():
            raise GroundingError(f"{given}: no such scene file")
        if rec:
            digest = _digest(given.read_bytes())
            if digest != rec["sha256"]:
                raise GroundingError(f"{given} is not the scene this trace was made from: its SHA-256 is "
                                     f"{digest[:12]}..., the trace records {rec['sha256'][:12]}... "
                                     f"({rec['path']})")
        return _load(kb, given, robot, str(given), seed)
    if not rec:
        return SceneUnavailable("not_recorded", "the trace records no scene (it was written before traces held "
                                "their scene): give --scene SCENE")
    recorded = str(rec["path"])
    if rec.get("text") is not None:
        with tempfile.TemporaryDirectory(prefix="pragmata-scene-") as tmp:
            copy = Path(tmp) / Path(recorded).name
            copy.write_text(str(rec["text"]), encoding="utf-8")
            return _load(kb, copy, robot, f"{recorded} (as the trace holds it)", seed)
    path = Path(recorded)
    if not path.is_file():
        return SceneUnavailable("missing", f"the scene file {recorded} recorded in the trace (too large to be "
                                "held in it) is missing: give --scene SCENE")
    if _digest(path.read_bytes()) != rec["sha256"]:
        return SceneUnavailable("changed", f"the scene file {recorded} has changed since the run (its SHA-256 "
                                "is not the one the trace records): give the run's scene with --scene SCENE")
    return _load(kb, path, robot, recorded, seed)
