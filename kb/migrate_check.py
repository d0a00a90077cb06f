"""What ``pragmata migrate`` checks before it writes a file: its knowledge reads the same.

Files are checked in groups that load together (:func:`groups`): the packaged
ontology; each other folder of Turtle files with the packaged ontology (an
``--ontology DIR``); scene files with the packaged ontology. For each file:

1. **the graph** (Turtle): parsed after, it is the graph parsed before with
   each old literal replaced by its node (rdflib's isomorphism over blank
   nodes), so nothing but the values changed;
2. **the knowledge**: the group is loaded before and after (the new text in
   a temporary file beside the old one, so relative file names resolve), and
   every class the file states has the same effective properties
   (:meth:`kb.KnowledgeBase.effective_props`, where each value came from but
   not its line) and every robot it describes the same description; a scene
   loads into the same world. A group that does not load fails the same way
   before and after (the same error type, kind and file).
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import os
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

import numpy as np

from .errors import PragmataError
from .namespaces import CORE
from .ontology import PACKAGED_ONTOLOGY, ontology_files
from .typedform import reading_old_forms

__all__ = ["Context", "Group", "groups"]


@dataclass(frozen=True)
class Group:
    """Files checked together, and the files of the knowledge base they are checked in."""

    label: str
    files: tuple[Path, ...]
    context: tuple[Path, ...]


def _packaged() -> list[Path]:
    return ontology_files([PACKAGED_ONTOLOGY])


def groups(files: Sequence[Path]) -> list[Group]:
    """The files grouped by what they load with (packaged ontology, an ontology folder, scenes)."""
    packaged = _packaged()
    inside = {p.resolve() for p in packaged}
    by_folder: dict[Path, list[Path]] = {}
    scenes: list[Path] = []
    for f in files:
        if f.suffix in (".yaml", ".yml"):
            scenes.append(f)
        elif f.resolve() in inside:
            by_folder.setdefault(PACKAGED_ONTOLOGY, []).append(f)
        else:
            by_folder.setdefault(f.parent, []).append(f)
    out = []
    for folder, fs in by_folder.items():
        if folder == PACKAGED_ONTOLOGY:
            out.append(Group("the packaged ontology", tuple(fs), tuple(packaged)))
        else:
            mine = [p for p in ontology_files([folder]) if p.resolve() not in inside]
            out.append(Group(f"the packaged ontology and {folder}", tuple(fs), tuple([*packaged, *mine])))
    if scenes:
        out.append(Group("the packaged ontology (scenes)", tuple(scenes), tuple(packaged)))
    return out


_SUBJECT = re.compile(r"^(?:[A-Za-z_][\w.-]*:[\w.-]*|<[^>]*>)(?=\s)", re.M)


def _last(pattern: str, text: str) -> str | None:
    found = re.findall(pattern, text)
    return found[-1] if found else None


class Context:
    """One group's knowledge before and after, and the files staged for writing."""

    def __init__(self, group: Group, *, verify: bool = True) -> None:
        self.group = group
        self.verify = verify
        #: path -> (old text, new text, old forms)
        self.staged: dict[Path, tuple[str, str, list[Any]]] = {}

    # what the finder needs ---------------------------------------------------------
    def chains(self, path: Path) -> Callable[[str, int], Sequence[str] | None]:
        """The joint names of the chain a ``pc:home`` at an offset belongs to, read from the robot's URDF.

        The robot's block (from its subject line to the value) gives ``pc:urdf`` (relative to the file),
        the manipulator's ``pc:root`` and ``pc:tip``, and the links hands are mounted on.
        """
        from .robots import chain_joints, resolve_file

        def chain(text: str, start: int) -> Sequence[str] | None:
            subjects = [m.start() for m in _SUBJECT.finditer(text, 0, start)]
            block = text[subjects[-1] if subjects else 0:start]
            urdf, root = _last(r'pc:urdf\s+"([^"]*)"', block), _last(r'pc:root\s+"([^"]*)"', block)
            tip = _last(r'pc:tip\s+"([^"]*)"', block)
            if urdf is None or root is None or tip is None:
                return None
            mounts = tuple(re.findall(r'pc:mountLink\s+"([^"]*)"', block))
            return chain_joints(resolve_file(urdf, path), root, tip, mounts)
        return chain

    def iri_of(self, path: Path, text: str) -> Callable[[str, str], str]:
        """The IRI of a reference's name: ``p:`` names, a user namespace's ``prefix.local``, bodies."""
        from .migrate import _default_iri, _prefixes, _tokens

        return _default_iri(_prefixes(_tokens(text)))

    def stage(self, path: Path, old: str, new: str, found: list[Any]) -> None:
        self.staged[path] = (old, new, found)

    # checking ---------------------------------------------------------------------------
    def verified(self) -> Iterator[tuple[Path, str, str | None]]:
        """Each staged file with its new text and ``None``, or the reason it must not be written."""
        if not self.staged:
            return
        problems: dict[Path, str] = {}
        if self.verify:
            for path, (old, new, found) in self.staged.items():
                p = _graph_problem(path, old, new, found) if path.suffix == ".ttl" else _yaml_problem(old, new)
                if p:
                    problems[path] = p
            rest = [p for p in self.staged if p not in problems]  # a changed graph needs no loading to refuse
            for path, problem in self._knowledge_problems(rest).items():
                problems[path] = problem
        for path, (_, new, _) in self.staged.items():
            yield path, new, problems.get(path)

    def _knowledge_problems(self, paths: Sequence[Path]) -> dict[Path, str]:
        if not paths:
            return {}
        temps: dict[Path, Path] = {}
        try:
            for path in paths:
                new = self.staged[path][1]
                fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=f".migrate{path.suffix}")
                with os.fdopen(fd, "w", encoding="utf-8") as f:
                    f.write(new)
                temps[path] = Path(tmp)
            names = {str(t): str(p) for p, t in temps.items()}
            names.update({str(t.resolve()): str(p.resolve()) for p, t in temps.items()})
            with reading_old_forms():  # the files as they are, read as they always were
                before = _state(self.group.context, {p: p for p in temps}, {})
            by_real = {p.resolve(): t for p, t in temps.items()}
            after = _state([by_real.get(f.resolve(), f) for f in self.group.context], temps, names)
        finally:
            for t in temps.values():
                t.unlink(missing_ok=True)
        out = {}
        for path in temps:
            b, a = before.get(path), after.get(path)
            if b != a:
                out[path] = _difference(b, a)
        return out


def _difference(before: Any, after: Any) -> str:
    if isinstance(before, dict) and isinstance(after, dict):
        for key in sorted(set(before) | set(after), key=str):
            b, a = before.get(key), after.get(key)
            if isinstance(b, dict) and isinstance(a, dict):
                sub = next((k for k in sorted(set(b) | set(a)) if b.get(k) != a.get(k)), None)
                if sub is not None:
                    key, before, after = f"{key} {sub}", {f"{key} {sub}": b.get(sub)}, {f"{key} {sub}": a.get(sub)}
            if before.get(key) != after.get(key):
                return (f"{key} would read differently after the migration (before: {_short(before.get(key))}; "
                        f"after: {_short(after.get(key))}); the file was left as it was")
    return (f"its knowledge would read differently after the migration (before: {_short(before)}; after: "
            f"{_short(after)}); the file was left as it was")


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) < 300 else text[:297] + "..."


def _state(files: Sequence[Path], mine: dict[Path, Path], names: dict[str, str]) -> dict[Path, Any]:
    """For each original path of ``mine`` (-> the file loaded for it): what its knowledge reads as."""
    from .knowledge import KnowledgeBase

    ttl = [f for f in files if f.suffix == ".ttl"]
    scenes = {p: t for p, t in mine.items() if p.suffix != ".ttl"}
    try:
        with _quiet():  # the warnings of loading (an override) are the file's own, said when it is used
            kb = KnowledgeBase(ttl)
    except PragmataError as e:
        failed = _canon(_error(e), names)
        return {p: ("knowledge base does not load", failed) for p in mine}
    out: dict[Path, Any] = {}
    for path, loaded in mine.items():
        if path in scenes:
            out[path] = _scene_state(kb, loaded, names)
        else:
            out[path] = _file_state(kb, loaded, names)
    return out


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    log = logging.getLogger("kb")
    level = log.level
    log.setLevel(logging.ERROR)
    try:
        yield
    finally:
        log.setLevel(level)


def _error(e: Exception) -> tuple[Any, ...]:
    path = getattr(e, "path", None)
    return (type(e).__name__, getattr(e, "kind", None), None if path is None else str(Path(path).resolve()))


#: properties read through the robot description (:func:`kb.robots.read_robot`), not as values
ROBOT_NODES = ("basePose", "fixedJoint", "manipulator", "mountedHand", "mobileBase")


def _file_state(kb: Any, file: Path, names: dict[str, str]) -> dict[str, Any]:
    """Every class ``file`` states: its effective properties; every robot it describes: its description."""
    import pyoxigraph as ox

    from .namespaces import ONTOLOGY_GRAPH

    graph = ox.NamedNode(ONTOLOGY_GRAPH + str(file.resolve()).lstrip("/"))
    subjects = {q.subject.value for q in kb.store.quads(None, None, None, graph) if isinstance(q.subject, ox.NamedNode)}
    out: dict[str, Any] = {}
    robots = set(kb.robots())
    for iri in sorted(subjects):
        cls = kb.names.name(iri)
        if cls is None or cls not in kb.classes:
            continue
        try:  # what a robot's nodes say is compared as its description
            props = {k: _canon(v, names) for k, v in kb.effective_props(cls).items() if k not in ROBOT_NODES}
        except PragmataError as e:
            props = {"error": _canon(_error(e), names)}
        out[f"p:{cls}"] = props
        if cls in robots:
            try:
                out[f"robot {cls}"] = _canon(kb.robot(cls), names)
            except PragmataError as e:
                out[f"robot {cls}"] = _canon(_error(e), names)
    for t in kb.templates():
        if t.file is not None and t.file.resolve() == file.resolve():
            out[f"template {t.name}"] = _canon(t, names)
    return out


def _scene_state(kb: Any, scene: Path, names: dict[str, str]) -> Any:
    from .namespaces import ONTOLOGY_GRAPH
    from .scene import load_scene

    snap = kb.world.snapshot()
    try:
        loaded = load_scene(kb, scene)
        quads = sorted(str(q) for q in kb.store.quads(None, None, None, None)
                       if not str(getattr(q.graph_name, "value", "")).startswith(ONTOLOGY_GRAPH))
        return _canon((loaded.robot, loaded.goal, loaded.objects, quads), names)
    except PragmataError as e:
        return ("scene does not load", _canon(_error(e), names))
    finally:
        kb.world.restore(snap)


def _canon(x: Any, names: dict[str, str]) -> Any:
    """A comparable form: dataclasses field by field (no ``line``), paths by the original file's name."""
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return (type(x).__name__, tuple((f.name, _canon(getattr(x, f.name), names)) for f in dataclasses.fields(x)
                                        if f.name not in ("line", "header_line")))
    if isinstance(x, (list, tuple)):
        return tuple(_canon(v, names) for v in x)
    if isinstance(x, (set, frozenset)):
        return tuple(sorted(repr(_canon(v, names)) for v in x))
    if isinstance(x, dict):
        return tuple(sorted((str(k), _canon(v, names)) for k, v in x.items()))
    if isinstance(x, np.ndarray):
        return ("array", x.shape, tuple(float(v) for v in x.ravel()))
    if isinstance(x, (Path, str)):
        s = str(x)
        for tmp, orig in names.items():
            s = s.replace(tmp, orig)
        return s
    if isinstance(x, (int, float, bool)) or x is None:
        return x
    return repr(x)


# --- a scene's document -------------------------------------------------------------------
def _yaml_problem(old: str, new: str) -> str | None:
    """``None`` if the new scene document is the old one with each pose read as the old reader read it."""
    import yaml

    from .typedform import CannotConvert, scene_value

    def numbers(key: str, v: Any) -> Any:
        if isinstance(v, str):
            try:
                return {k: float(x) for k, x in scene_value(key, v).items()}
            except (CannotConvert, ValueError):
                return v
        if isinstance(v, dict):
            return {k: float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) else x for k, x in v.items()}
        return v

    def read(text: str) -> Any:
        doc = yaml.safe_load(text)
        if not isinstance(doc, dict):
            return doc
        if "robot_pose" in doc:
            doc["robot_pose"] = numbers("robot_pose", doc["robot_pose"])
        layout = doc.get("layout")
        for key in ("table", "robot"):  # a pose per robot
            if isinstance(layout, dict) and isinstance(layout.get(key), dict):
                layout[key] = {k: numbers(key, v) for k, v in layout[key].items()}
        for obj in (doc.get("objects") or {}).values() if isinstance(doc.get("objects"), dict) else ():
            if isinstance(obj, dict):
                for key in ("pose", "at"):
                    if key in obj:
                        obj[key] = numbers(key, obj[key])
        return doc

    try:
        before = read(old)
    except yaml.YAMLError:
        return None
    try:
        after = read(new)
    except yaml.YAMLError as e:
        return f"the migrated text does not parse as YAML ({e}); the file was left as it was"
    if before != after:
        return "the migrated scene's values differ from the old ones; the file was left as it was"
    return None


# --- the graph ---------------------------------------------------------------------------
def _graph_problem(path: Path, old: str, new: str, found: Sequence[Any]) -> str | None:
    """``None`` if the new text's graph is the old one with each converted literal replaced by its node."""
    import rdflib
    from rdflib.compare import isomorphic

    base = path.resolve().as_uri()
    try:
        before = rdflib.Graph().parse(data=old, format="turtle", publicID=base)
    except Exception:  # noqa: BLE001 - rdflib raises many types; an unparsable file has no graph to keep
        return None
    try:
        after = rdflib.Graph().parse(data=new, format="turtle", publicID=base)
    except Exception as e:  # noqa: BLE001
        return f"the migrated text does not parse as Turtle ({e}); the file was left as it was"
    prefixes = "".join(f"@prefix {p}: <{ns}> .\n" for p, ns in before.namespaces())
    by_value: dict[tuple[str, str], set[str]] = {}
    for f in found:
        if f.new:
            by_value.setdefault((f.term, f.old), set()).add(f.new)
    for (term, text), news in by_value.items():
        pred = rdflib.URIRef(CORE + term)
        hits = [(s, o) for s, o in before.subject_objects(pred) if isinstance(o, rdflib.Literal) and str(o) == text]
        if len(news) > 1:  # the same text becomes different nodes (two chains' homes): the knowledge check decides
            return None
        node = rdflib.Graph().parse(data=prefixes + f"<urn:s> <{pred}> {next(iter(news))} .", format="turtle",
                                    publicID=base)
        for s, o in hits:
            before.remove((s, pred, o))
            fresh: dict[Any, rdflib.BNode] = {}
            for ns_, np_, no in node:
                def m(t: Any) -> Any:
                    if t == rdflib.URIRef("urn:s"):
                        return s
                    if isinstance(t, rdflib.BNode):
                        return fresh.setdefault(t, rdflib.BNode())
                    return t
                before.add((m(ns_), m(np_), m(no)))
    if not isomorphic(before, after):
        return "the migrated file's graph differs from the old one beyond the converted values; left as it was"
    return None


