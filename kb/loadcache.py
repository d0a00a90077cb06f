"""What loading a set of ontology files found, kept on disk so that the next load of the same files skips it.

Building a knowledge base parses the files (pyoxigraph) and then checks them:
the class hierarchy, every value of every class (:mod:`kb.validate`), the
world individuals the files declare. The checks cost several times the
parse, and their outcome depends on nothing but the files, their paths and
order, and the code that checks them. So a load that passed writes an entry
here: the layout each file was stored in (:data:`kb.store.LAYOUTS`), the
hierarchy, and the warnings. A later load of the same files reads the entry
instead of checking again; it still parses every file.

- **Key**: SHA-256 of this module's format number, the kb package's code (every
  ``kb/*.py``), the pyoxigraph and Python versions, and every loaded file's
  resolved path and the SHA-256 of its bytes, in load order. Any edit of any
  loaded file (or of the checking code) gives another key, so the entry is not
  found; nothing compares modification times.
- **Mesh files** a class names are checked to exist at load; the entry lists
  them and is used only while each still exists.
- **A damaged entry** (not JSON, a field missing or of the wrong type, its
  checksum wrong) is ignored: the load checks everything again and writes a
  new entry. Entries are written whole to a temporary file and renamed.
- **Where**: ``kb/`` beside the robot cache (:func:`kb.compose.cache_dir`:
  ``$PRAGMATA_CACHE``, the user's cache folder, or a temporary folder); the
  newest :data:`MAX_ENTRIES` are kept. ``PRAGMATA_KB_CACHE=off`` turns the
  cache off.

JSON, not pickle: reading an entry never runs code.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import sys
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Sequence

import pyoxigraph as ox

from .errors import KbWarning
from .namespaces import ClassNames
from .ontology import ClassInfo, Hierarchy
from .store import LAYOUTS

__all__ = ["ENV_VAR", "FORMAT", "MAX_ENTRIES", "Entry", "enabled", "folder", "key", "read", "write"]

#: bump when what an entry holds, or how it is read, changes
FORMAT = 1
#: entries kept (the newest by modification time)
MAX_ENTRIES = 64
ENV_VAR = "PRAGMATA_KB_CACHE"
log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Entry:
    """What a load that passed found for one key.

    :param layouts: how each file was stored, in load order (:data:`kb.store.LAYOUTS`)
    :param hierarchy: the classes, their names and the refinement warnings (:func:`kb.ontology.read_hierarchy`)
    :param warnings: every warning of the checks (:attr:`kb.knowledge.KnowledgeBase.warnings`)
    :param meshes: the mesh files the classes name (the entry holds while each exists)
    """

    layouts: tuple[str, ...]
    hierarchy: Hierarchy
    warnings: tuple[KbWarning, ...]
    meshes: tuple[str, ...] = ()


def enabled() -> bool:
    """Whether the cache is on (``PRAGMATA_KB_CACHE`` is not ``0``, ``off``, ``no`` or ``false``)."""
    return os.environ.get(ENV_VAR, "").strip().lower() not in ("0", "off", "no", "false")


def folder() -> Path | None:
    """The cache folder (created), or ``None`` when no folder is writable."""
    from .compose import cache_dir

    try:
        out = cache_dir().parent / "kb"
        out.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    return out if os.access(out, os.W_OK) else None


@lru_cache(maxsize=1)
def _code() -> str:
    """The kb package's code and its SHACL shapes (where the ranges come from): what the checks are (read
    once per process)."""
    h = hashlib.sha256()
    package = resources.files("kb")
    files = [f for f in package.iterdir() if f.name.endswith(".py")]
    files += [f for f in package.joinpath("shapes").iterdir() if f.name.endswith(".ttl")]
    for f in sorted(files, key=lambda f: f.name):
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def key(files: Sequence[Path], data: Sequence[bytes]) -> str:
    """The key of loading ``files`` (resolved paths; their bytes are ``data``) with this code."""
    parts: list[Any] = [FORMAT, _code(), ox.__version__, list(sys.version_info[:2])]
    parts += [[f.as_posix(), hashlib.sha256(d).hexdigest()] for f, d in zip(files, data)]
    return hashlib.sha256(json.dumps(parts).encode()).hexdigest()


def _path(p: str | None) -> Path | None:
    return None if p is None else Path(p)


def _opt(p: Path | None) -> str | None:
    return None if p is None else p.as_posix()


def _warning(w: KbWarning) -> list[Any]:
    return [w.kind, w.message, w.path, w.line, [list(o) for o in w.others]]


def _from_warning(v: list[Any]) -> KbWarning:
    kind, message, path, line, others = v
    if not (isinstance(kind, str) and isinstance(message, str) and isinstance(path, (str, type(None)))
            and isinstance(line, (int, type(None))) and isinstance(others, list)):
        raise ValueError("bad warning")
    return KbWarning(kind, message, path, line, tuple((str(f), None if ln is None else int(ln)) for f, ln in others))


def _payload(entry: Entry) -> dict[str, Any]:
    h = entry.hierarchy
    return {
        "layouts": list(entry.layouts),
        "classes": [[c.name, list(c.parents), _opt(c.file), c.line, c.comment] for c in h.classes.values()],
        "prefixes": dict(h.names.prefixes),
        "class_warnings": [_warning(w) for w in h.warnings],
        "warnings": [_warning(w) for w in entry.warnings],
        "meshes": list(entry.meshes),
    }


def _checksum(payload: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


def _entry(payload: dict[str, Any], n_files: int) -> Entry:
    layouts = tuple(payload["layouts"])
    if len(layouts) != n_files or any(lay not in LAYOUTS for lay in layouts):
        raise ValueError("bad layouts")
    classes: dict[str, ClassInfo] = {}
    for name, parents, file, line, comment in payload["classes"]:
        if not (isinstance(name, str) and isinstance(comment, str) and isinstance(line, (int, type(None)))):
            raise ValueError("bad class")
        classes[name] = ClassInfo(name, tuple(str(p) for p in parents), _path(file), line, comment)
    for info in classes.values():
        if any(p not in classes for p in info.parents):
            raise ValueError("bad parent")
    prefixes = {str(k): str(v) for k, v in payload["prefixes"].items()}
    hierarchy = Hierarchy(classes, ClassNames(prefixes), tuple(_from_warning(w) for w in payload["class_warnings"]))
    return Entry(layouts, hierarchy, tuple(_from_warning(w) for w in payload["warnings"]),
                 tuple(str(m) for m in payload["meshes"]))


def read(k: str, n_files: int) -> Entry | None:
    """The entry for key ``k`` (of a load of ``n_files`` files), or ``None``: absent, damaged, a mesh gone."""
    where = folder() if enabled() else None
    if where is None:
        return None
    path = where / f"{k}.json"
    try:
        doc = json.loads(path.read_bytes())
        if doc["format"] != FORMAT or doc["key"] != k or doc["check"] != _checksum(doc["payload"]):
            raise ValueError("not this entry")
        entry = _entry(doc["payload"], n_files)
    except FileNotFoundError:
        return None
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as e:
        log.info("ignoring the damaged kb cache entry %s: %s", path, e)
        return None
    if not all(Path(m).is_file() for m in entry.meshes):
        return None
    try:
        os.utime(path)  # the newest entries are kept: a used one counts as new
    except OSError:
        pass
    return entry


def write(k: str, entry: Entry) -> None:
    """Store ``entry`` under key ``k`` (whole or not at all) and drop the oldest entries beyond :data:`MAX_ENTRIES`."""
    where = folder() if enabled() else None
    if where is None:
        return
    payload = _payload(entry)
    text = json.dumps({"format": FORMAT, "key": k, "check": _checksum(payload), "payload": payload})
    tmp = where / f"{k}.{os.getpid()}.tmp"
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, where / f"{k}.json")
        entries = sorted(where.glob("*.json"), key=lambda p: p.stat().st_mtime_ns)
        for old in entries[:-MAX_ENTRIES]:
            old.unlink(missing_ok=True)
    except OSError as e:  # another process pruning at the same time, a full disk: the cache is optional
        log.info("kb cache entry not written: %s", e)
        tmp.unlink(missing_ok=True)
