"""Saved worlds: files that keep every named graph of the robot's belief state.

Formats, chosen by the file's suffix:

* ``.trig`` (TriG) and ``.nq`` (N-Quads): the world graph as the default graph,
  the failure graph (``w:failures``) and the experience graph (``w:experience``)
  as named graphs. They load back quad for quad.
* ``.ttl`` / ``.turtle``: the world graph alone (an export for tools that do not
  read named graphs). Failure facts and experience are *not* in it; loading a
  Turtle file fills the world graph only. A Turtle file written by an older
  pragmata (failure and experience nodes flattened into one graph) is refused
  with a clear error: its failure facts have no geometry fingerprint and could
  never expire.

**Format version.** A saved world states the version of its format in its
default graph: ``w:savedWorld pc:formatVersion 2`` (:data:`FORMAT_VERSION`;
version 2 writes poses, joint values and experience parameters as typed
nodes, the seed as an ``xsd:integer``: ``docs/typed-knowledge.md``). A file
without one was written before (version 1: poses and parameters as text) and
is refused, as is a newer one (:class:`~kb.errors.WorldFormatError` with the
version found and the version needed): run the scene again and save anew.
The statement describes the file, not the world: loading removes it.

**Writes are atomic** (a temp file in the same folder, fsync, then rename): a
failed save leaves an existing file exactly as it was. A save that is killed
leaves its temp file behind; the next save of the same file removes it (a temp
file is locked while it is written, so only a dead save's is removed).

**Two runs saving the same file.** The world remembers the SHA-256 of every
file it was loaded from (and of every file a command announced it will save to,
:meth:`WorldFiles.expect`, which ``pragmata run`` calls before it starts). A
save to such a file first checks, under an exclusive ``flock`` of the file,
that its content is still what was seen; if another process changed (or
created) it in between, the save is refused with :class:`~kb.errors.WorldError`
and the file is left as the other process wrote it: the second run's changes
are not merged (merging failure facts would be sound, merging two worlds' poses
is not), the user re-runs from the new file. Saving to any other path writes it.
"""

from __future__ import annotations

import fcntl
import hashlib
import os
import tempfile
from glob import escape as glob_escape
from pathlib import Path
from typing import TYPE_CHECKING

import pyoxigraph as ox

from .errors import WorldError, WorldFormatError, where
from .namespaces import CORE, EXPERIENCE_GRAPH, FAILURES_GRAPH, PREFIXES, RDF, WORLD, XSD
from .vocabulary import check_world_terms

if TYPE_CHECKING:
    from .world import World

__all__ = ["FORMATS", "FORMAT_VERSION", "WorldFiles", "file_format", "format_quad", "without_format"]

#: file suffix -> (format, keeps named graphs)
FORMATS: dict[str, tuple[ox.RdfFormat, bool]] = {
    ".trig": (ox.RdfFormat.TRIG, True),
    ".nq": (ox.RdfFormat.N_QUADS, True),
    ".ttl": (ox.RdfFormat.TURTLE, False),
    ".turtle": (ox.RdfFormat.TURTLE, False),
}
DEFAULT = ox.DefaultGraph()
GRAPHS = (DEFAULT, ox.NamedNode(FAILURES_GRAPH), ox.NamedNode(EXPERIENCE_GRAPH))
_ABSENT = "absent"
_OLD_TYPES = {CORE + "Failure", CORE + "Experience"}
#: the version of the saved-world format this pragmata writes and reads
FORMAT_VERSION = 2
SAVED_WORLD = ox.NamedNode(WORLD + "savedWorld")
FORMAT = ox.NamedNode(CORE + "formatVersion")


def format_quad() -> ox.Quad:
    """``w:savedWorld pc:formatVersion 2`` in the default graph: what every saved world states."""
    return ox.Quad(SAVED_WORLD, FORMAT, ox.Literal(str(FORMAT_VERSION), datatype=ox.NamedNode(XSD + "integer")),
                   DEFAULT)


def without_format(quads: list[ox.Quad], path: Path | str) -> list[ox.Quad]:
    """``quads`` of a saved world without its format statement, once that says :data:`FORMAT_VERSION`.

    :raises WorldFormatError: for a file of another version (one without the statement is version 1),
        naming the file, the version it has, the version needed and what to do.
    """
    stated = [q for q in quads if q.subject == SAVED_WORLD and q.predicate == FORMAT]
    values = {q.object.value for q in stated if isinstance(q.object, ox.Literal)}
    try:
        found = int(values.pop()) if len(values) == 1 else (1 if not stated else -1)
    except ValueError:
        found = -1
    if found == FORMAT_VERSION:
        return [q for q in quads if q.subject != SAVED_WORLD]
    if found == -1:
        raise WorldFormatError(f"{where(path)}: w:savedWorld pc:formatVersion must be one whole number, not "
                               f"{sorted(str(q.object) for q in stated)}", path=path, found=-1, needed=FORMAT_VERSION)
    if found < FORMAT_VERSION:
        what = ("it states no pc:formatVersion, so it was written before saved worlds had versions: "
                "version 1, poses, joint values and parameters as text" if found == 1 else f"version {found}")
        raise WorldFormatError(f"{where(path)}: a saved world of format version {found} ({what}); this pragmata "
                               f"reads version {FORMAT_VERSION} (typed nodes: docs/typed-knowledge.md); nothing was "
                               "loaded: run the scene again and save the world anew (--save-world FILE.trig)",
                               path=path, found=found, needed=FORMAT_VERSION)
    raise WorldFormatError(f"{where(path)}: a saved world of format version {found}, newer than this pragmata "
                           f"reads ({FORMAT_VERSION}); nothing was loaded: use the pragmata that wrote it",
                           path=path, found=found, needed=FORMAT_VERSION)


def file_format(path: Path) -> tuple[ox.RdfFormat, bool]:
    """The RDF format of a saved world file by its suffix, and whether it keeps named graphs.

    :raises WorldError: for another suffix, naming the ones that work.
    """
    fmt = FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise WorldError(f"{where(path)}: a saved world is .trig or .nq (every graph) or .ttl (the world graph "
                         f"only), not {path.suffix or 'a file without suffix'!r}")
    return fmt


def _digest(path: Path) -> str:
    """SHA-256 of the file's content, ``"absent"`` if there is none.

    :raises WorldError: when it exists but cannot be read.
    """
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except FileNotFoundError:
        return _ABSENT
    except OSError as e:
        raise WorldError(f"cannot read world file {where(path)}: {e.strerror or e}") from None


class WorldFiles:
    """Reading and writing one :class:`~kb.World` to files, remembering what each file held."""

    def __init__(self, world: "World") -> None:
        self.world = world
        #: resolved path -> SHA-256 of the content seen (or "absent")
        self.seen: dict[str, str] = {}

    def expect(self, path: str | Path) -> None:
        """Remember ``path`` as it is now: a later :meth:`save` refuses if another process changed it."""
        p = Path(path)
        file_format(p)
        self.seen.setdefault(str(p.resolve()), _digest(p))

    # saving -------------------------------------------------------------------------------
    def serialize(self, fmt: ox.RdfFormat, named: bool) -> bytes:
        store = self.world.kb.store
        graphs = GRAPHS if named else (DEFAULT,)
        quads = sorted((*(q for g in graphs for q in store.quads(None, None, None, g)), format_quad()), key=str)
        prefixes = {**{k: v for k, v in PREFIXES.items() if k in ("pc", "p", "w", "xsd")}, **self.world.kb.names.prefixes}
        if named:
            data = ox.serialize(quads, format=fmt, prefixes=prefixes) if fmt is ox.RdfFormat.TRIG else \
                ox.serialize(quads, format=fmt)
            header = b"# pragmata saved world: the world graph (default graph), w:failures and w:experience\n"
        else:
            triples = [ox.Triple(q.subject, q.predicate, q.object) for q in quads]
            data = ox.serialize(triples, format=fmt, prefixes=prefixes)
            header = (b"# pragmata world graph only: failure facts and experience are not exported to Turtle\n"
                      b"# (save as .trig or .nq to keep them)\n")
        return header + (data or b"")

    def save(self, path: str | Path) -> Path:
        """Write the world to ``path`` atomically, in the format its suffix names (module docstring).

        :raises WorldError: naming the file when it cannot be written, or when it changed since
            this world read it (another run saved it): then it is left as it is.
        """
        target = Path(path)
        fmt, named = file_format(target)
        self.world.refresh_failures()
        data = self.serialize(fmt, named)
        key = str(target.resolve())
        folder = target.parent if str(target.parent) else Path(".")
        with _locked(target):
            expected = self.seen.get(key)
            if expected is not None:
                now = _digest(target)
                if now != expected:
                    what = "was created" if expected == _ABSENT else \
                        ("was removed" if now == _ABSENT else "changed")
                    raise WorldError(f"{where(target)} {what} since this run read it (another run saved it?); "
                                     "not overwritten, so that run's failure facts and experience are kept: "
                                     "load the new file and run again, or save to another file")
            _sweep_orphans(folder, target.name)
            try:
                fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
                fcntl.flock(fd, fcntl.LOCK_EX)  # held while writing: a later save sees it is not an orphan
            except OSError as e:
                raise WorldError(f"cannot write the world to {where(target)}: {e.strerror or e}") from None
            try:
                with os.fdopen(fd, "wb") as f:
                    f.write(data)
                    f.flush()
                    os.fsync(f.fileno())
                os.chmod(tmp, _file_mode(target))
                if expected == _ABSENT:
                    try:  # exclusive create: fails if another process created it meanwhile
                        os.link(tmp, target)
                    except FileExistsError:
                        raise WorldError(f"{where(target)} was created by another process while this run saved; "
                                         "not overwritten") from None
                    finally:
                        Path(tmp).unlink(missing_ok=True)
                else:
                    os.replace(tmp, target)
            except OSError as e:
                Path(tmp).unlink(missing_ok=True)
                raise WorldError(f"cannot write the world to {where(target)} (nothing was changed): "
                                 f"{e.strerror or e}") from None
            except BaseException:
                Path(tmp).unlink(missing_ok=True)
                raise
        self.seen[key] = hashlib.sha256(data).hexdigest()
        return target

    # loading ------------------------------------------------------------------------------
    def load(self, path: str | Path) -> None:
        """Add the world saved in ``path`` (format by suffix); on any error nothing is added.

        :raises WorldError: naming the file (and line) if it cannot be read or parsed, holds a graph
            that is not one of the world's, is an old flattened Turtle world, or names an unknown class;
            :class:`~kb.errors.WorldFormatError` for a file of another format version.
        """
        p = Path(path)
        fmt, named = file_format(p)
        try:
            data = p.read_bytes()
        except OSError as e:
            raise WorldError(f"cannot read world file {where(p)}: {e.strerror or e}") from None
        try:
            quads = list(ox.parse(data, format=fmt, base_iri=p.resolve().as_uri()))
        except SyntaxError as e:
            raise WorldError(f"{where(p, e.lineno if isinstance(e.lineno, int) else None)}: "
                             f"world file does not parse: {e.msg}") from None
        if named:
            for q in quads:
                if q.graph_name not in GRAPHS:
                    raise WorldError(f"{where(p)}: graph {q.graph_name} is not one of a saved world's "
                                     f"(the default graph, <{FAILURES_GRAPH}>, <{EXPERIENCE_GRAPH}>)")
        else:
            old = sorted({str(q.subject) for q in quads if q.predicate.value == RDF + "type"
                          and q.object.value in _OLD_TYPES})
            if old:
                raise WorldError(f"{where(p)}: a world saved by an older pragmata (failure facts and experience "
                                 f"flattened into Turtle, e.g. {old[0]}); its failure facts have no geometry "
                                 "fingerprint and cannot be loaded: run the scene again and save with "
                                 "--save-world NAME.trig")
            quads = [ox.Quad(q.subject, q.predicate, q.object, DEFAULT) for q in quads]
        quads = without_format(quads, p)
        world = self.world
        check_world_terms(world.kb, quads, p)  # no class statements, declared pc: terms, known datatypes
        snap = world.snapshot()
        world.kb.store.add(quads)
        try:
            world.check()
        except WorldError as e:
            world.restore(snap)
            raise WorldError(f"{where(p)}: {e}") from None
        self.seen[str(p.resolve())] = hashlib.sha256(data).hexdigest()
        world.refresh_failures()


def _sweep_orphans(folder: Path, name: str) -> None:
    """Remove the temp files of earlier saves of ``name`` that died before renaming theirs (killed).

    A save holds an exclusive ``flock`` on its temp file from creating it to renaming it, and the
    kernel drops the lock when the process dies: a temp file whose lock can be taken is an orphan.
    """
    for orphan in folder.glob(f".{glob_escape(name)}.*.tmp"):
        try:
            fd = os.open(orphan, os.O_RDONLY)
        except OSError:
            continue  # renamed or removed meanwhile
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            continue  # another save is writing it
        try:
            orphan.unlink(missing_ok=True)
        except OSError:
            pass  # left for the next save (a folder we may not delete in)
        finally:
            os.close(fd)


class _locked:
    """An exclusive ``flock`` on ``path`` while saving (nothing to lock when it does not exist yet)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.fd: int | None = None

    def __enter__(self) -> "_locked":
        try:
            self.fd = os.open(self.path, os.O_RDONLY)
        except OSError:
            return self
        fcntl.flock(self.fd, fcntl.LOCK_EX)
        return self

    def __exit__(self, *exc: object) -> None:
        if self.fd is not None:
            fcntl.flock(self.fd, fcntl.LOCK_UN)
            os.close(self.fd)


def _file_mode(target: Path) -> int:
    """The mode a saved file gets: the existing file's, else ``0o666`` less the umask."""
    try:
        return target.stat().st_mode & 0o7777
    except OSError:
        pass
    try:  # Linux shows the umask without changing it (os.umask would, racing other threads)
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return 0o666 & ~int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    return 0o644

