"""Checks a knowledge base runs when it is built: class values, values stated twice, imports, the world.

They run once when the knowledge base loads (and again after a SPARQL UPDATE;
a load of the very files an earlier load checked reads its outcome from
:mod:`kb.loadcache`), so every command (``show``, ``query``, ``plan``, ``run``) reports a bad value
at its file and line, not only the command that happens to read it:

- every ``pc:`` statement uses a term the vocabulary declares, a datatype pragmata reads and a
  structured node where one is needed (:mod:`kb.vocabulary`);
- every value a class states is converted and range-checked (:mod:`kb.limits`,
  :mod:`kb.values`): a negative mass, a zero radius, a NaN offset, a grasp
  pattern of zero grasps are :class:`~kb.errors.OntologyError`\\ s;
- every physical (non-abstract) class that has a shape has its geometry
  built (shape links fit the joints) and its grasp sets expanded, so a
  pattern that cannot size itself from the class's shape is found at load
  (a class without any shape is allowed: it cannot be simulated, which
  grounding reports when it is used);
- **a value stated twice for the same class and property**: within one file
  it is an error naming the file and line (which one was meant?); in two
  files, the file loaded last wins (an extra ontology folder may refine a
  packaged class: docs/usage.md, "Edit the ontology") and a :class:`~kb.errors.KbWarning`
  of kind ``override`` names both places. The same holds for a task frame of
  the same name and a grasp set for the same hand. Two joints of one class
  with the same name are an error wherever they are stated;
- ``owl:imports`` are not followed: an import that resolves to nothing
  pragmata loads (no loaded file is it, no loaded file declares that
  ``owl:Ontology``) gets a warning of kind ``import``;
- the world: every instance of a known class, no instance named like a class
  other than its own (``get_prop`` takes a class name before an instance
  name), poses finite and in range, probabilities within 0..1, joint values
  finite.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import pyoxigraph as ox

from . import limits, worldnodes
from .errors import KbWarning, OntologyError, WorldError, where
from .locate import statement_line, subject_line, text_line
from .namespaces import CORE, OBJ, WORLD, shorten
from .object_names import name_problem
from .ontology import closest, graph_file
from .props import check_mesh_fields, check_pattern, node_type, scalar, to_grasp
from .typedform import OldWorldValue, old_forms_read, old_world_error, world_old_form
from .vocabulary import check_terms

if TYPE_CHECKING:
    from .knowledge import KnowledgeBase

__all__ = ["check_imports", "check_instance_name", "check_world", "instance_line", "validate_classes"]

Item = tuple[Any, Path | None]


def _line(file: Path | None, cls: str, term: str, needle: str | None = None) -> int | None:
    """The line of ``p:cls pc:term`` in ``file``, or of ``needle`` after it when given."""
    if file is None:
        return None
    line = statement_line(file, f"p:{cls}", f"pc:{term}")
    if needle is not None and line is not None:
        return text_line(file, needle, after=line) or line
    return line


def _files(items: list[Item]) -> list[Path | None]:
    out: list[Path | None] = []
    for _, f in items:
        if f not in out:
            out.append(f)
    return out


def _override(cls: str, what: str, term: str, files: list[Path | None], needle: str | None = None) -> KbWarning:
    winner = files[-1]
    earlier = [(str(f), _line(f, cls, term, needle)) for f in files[:-1]]
    places = ", ".join(where(f, ln) for f, ln in earlier)
    return KbWarning("override", f"p:{cls} {what}: this value overrides the one at {places} (the file loaded "
                     f"last wins)", path=None if winner is None else str(winner),
                     line=_line(winner, cls, term, needle), others=tuple(earlier))


def validate_classes(kb: "KnowledgeBase", meshes: list[Path] | None = None) -> list[KbWarning]:
    """Convert and check every value every class states; the warnings about overridden values.

    :param meshes: collects the mesh files the classes name (checked to exist, not read).
    :raises OntologyError: at the file and line of the first bad value.
    """
    from .knowledge import PROPS

    check_terms(kb)  # unknown pc: terms and datatypes, literals where a node is needed
    warnings: list[KbWarning] = []
    for cls in sorted(kb.classes):
        raw = kb._class_raw(cls)
        for prop, (term, many, _) in PROPS.items():
            items = raw.get(term)
            if not items:
                continue
            if prop == "taskFrame":
                warnings += _task_frames(kb, cls, items)
            elif prop == "graspSet":
                warnings += _grasp_sets(kb, cls, items)
            else:
                chosen = kb._items(cls, prop)  # two values in one file: an error
                if not many and len(_files(items)) > 1:
                    warnings.append(_override(cls, f"pc:{term}", term, _files(items)))
                if prop == "shape" and _meshes(kb, chosen):
                    _check_meshes(kb, cls, chosen, meshes)  # fields and file only: the mesh is read when needed
                    continue
                value = kb._convert(cls, prop, chosen)
                if prop == "joint":
                    _unique_joints(cls, value, chosen)
        if not kb.classes[cls].abstract and not _has_mesh(kb, cls) \
                and kb.get_prop(cls, "geometry", default=None) is not None:
            kb.grasp_sets(cls)  # a physical class with a shape: its patterns expand to its own size
    return warnings


def _meshes(kb: "KnowledgeBase", items: list[Item]) -> list[Item]:
    return [(o, f) for o, f in items if node_type(kb.fields(o)) == "Mesh"]


def _has_mesh(kb: "KnowledgeBase", cls: str) -> bool:
    """Whether the shapes ``cls`` has (its own or inherited) include a mesh (generated grasps then wait for use)."""
    return any(_meshes(kb, kb._items(c, "shape")) for c in kb.ancestors(cls))


def _check_meshes(kb: "KnowledgeBase", cls: str, items: list[Item], found: list[Path] | None) -> None:
    for node, file in _meshes(kb, items):
        try:
            path = check_mesh_fields(kb.fields(node), file.parent if file else None)[0]
            if found is not None:
                found.append(path)
        except ValueError as e:
            raise OntologyError(f"p:{cls} pc:shape: {e}", path=file, line=_line(file, cls, "shape")) from None


def _task_frames(kb: "KnowledgeBase", cls: str, items: list[Item]) -> list[KbWarning]:
    by_name: dict[str, list[Item]] = {}
    for item in items:
        for frame in kb._convert(cls, "taskFrame", [item]):
            by_name.setdefault(frame.name, []).append(item)
    out = []
    for name, found in by_name.items():
        files = _files(found)
        if len(found) > len(files):
            f = next(f for f in files if sum(1 for _, g in found if g == f) > 1)
            raise OntologyError(f"p:{cls} has two task frames named {name!r} in one file; a frame name is "
                                f"stated once per class", path=f, line=_line(f, cls, "taskFrame", f'"{name}"'))
        if len(files) > 1:
            out.append(_override(cls, f"task frame {name!r}", "taskFrame", files, f'"{name}"'))
    return out


def _grasp_sets(kb: "KnowledgeBase", cls: str, items: list[Item]) -> list[KbWarning]:
    by_hand: dict[str, list[Item]] = {}
    for node, file in items:
        fields = kb.fields(node)
        try:
            hand = scalar(fields, "hand", str)
            _known_hand(kb, hand)
            for g in fields.get("grasp", []):
                to_grasp(kb.fields(g), cls)
            for pat in fields.get("pattern", []):
                check_pattern(kb.fields(pat))
        except ValueError as e:
            raise OntologyError(f"p:{cls} pc:graspSet: {e}", path=file, line=_line(file, cls, "graspSet")) from None
        by_hand.setdefault(hand, []).append((node, file))
    out = []
    for hand, found in by_hand.items():
        files = _files(found)
        if len(found) > len(files):
            f = next(f for f in files if sum(1 for _, g in found if g == f) > 1)
            raise OntologyError(f"p:{cls} has two grasp sets for hand {hand!r} in one file; merge them into one",
                                path=f, line=_line(f, cls, "graspSet"))
        if len(files) > 1:
            out.append(_override(cls, f"grasp set for hand {hand!r}", "graspSet", files))
    return out


def _known_hand(kb: "KnowledgeBase", hand: str) -> None:
    """A grasp set is for a hand type: a class below ``p:_hand`` (``two_finger``, ``panda_hand``)."""
    hands = [h for h in (kb.subclasses("_hand") if "_hand" in kb.classes else []) if h != "_hand"]
    if hand not in hands:
        raise ValueError(f"hand type {hand!r} has no class p:{hand} (a subclass of p:_hand with pc:maxOpening and "
                         f"pc:fingerDepth; hand types: {', '.join(hands) or 'none'}){closest(hand, hands)}")


def _unique_joints(cls: str, joints: list[Any], items: list[Item]) -> None:
    seen: set[str] = set()
    for j in joints:
        if j.name in seen:
            files = _files(items)
            f = files[-1]
            raise OntologyError(f"p:{cls} has two joints named {j.name!r}; a joint name is stated once per class",
                                path=f, line=_line(f, cls, "joint", f'"{j.name}"'))
        seen.add(j.name)


_IMPORTS = "SELECT ?x ?g WHERE { GRAPH ?g { ?o owl:imports ?x } } ORDER BY ?g ?x"
_DECLARED = "SELECT ?o WHERE { { ?o a owl:Ontology } UNION { ?s owl:versionIRI ?o } }"


def check_imports(kb: "KnowledgeBase") -> list[KbWarning]:
    """A warning per ``owl:imports`` that resolves to nothing pragmata loads (imports are not followed)."""
    known = {Path(f).resolve().as_uri() for f in kb.files}
    known |= {row[0].value for row in kb.store.query(_DECLARED).rows if row[0] is not None}
    known |= {k.rstrip("#/") for k in known}
    out = []
    for target, g in kb.store.query(_IMPORTS).rows:
        iri = getattr(target, "value", str(target))
        if iri in known or iri.rstrip("#/") in known:
            continue
        file = graph_file(g)
        line = (text_line(file, iri) or text_line(file, "owl:imports")) if file else None
        out.append(KbWarning("import", f"owl:imports <{iri}> is not followed: pragmata loads only the ontology "
                             "folders it is given (the packaged one, PRAGMATA_ONTOLOGY_PATH, --ontology), and none "
                             "of their files is or declares that ontology", path=None if file is None else str(file),
                             line=line))
    return out


_TYPE = ox.NamedNode("http://www.w3.org/1999/02/22-rdf-syntax-ns#type")
_POSITION = ox.NamedNode(CORE + "position")
_PROBABILITY = ox.NamedNode(CORE + "probability")
_JOINTS = ox.NamedNode(CORE + "jointValues")
_JOINT = ox.NamedNode(CORE + "joint")
_VALUE = ox.NamedNode(CORE + "value")
_DEFAULT = ox.DefaultGraph()


def _instance_error(name: str, message: str) -> WorldError:
    err = WorldError(f"instance {name!r}: {message}")
    err.instance = name  # type: ignore[attr-defined]
    return err


def check_instance_name(kb: "KnowledgeBase", name: str, cls: str) -> None:
    """An instance has a PDDL-safe name (:func:`kb.object_names.name_problem`: lowercase, no keyword) and may
    be named like its own class (``table`` of class ``table``), never like another class.

    :raises WorldError: for ``small_bottle`` of class ``water_bottle`` while a class ``small_bottle`` exists.
    """
    problem = name_problem(name)
    if problem is not None:  # the planner would fail on it (or merge it with another name) much later
        err = WorldError(f"instance {name!r} (a {cls}): {problem}; world instances become PDDL objects: rename it")
        err.instance = name  # type: ignore[attr-defined]
        raise err
    if name != cls and name in kb.classes:
        err = WorldError(f"instance {name!r} (a {cls}) has the name of the class {name}; an instance may share "
                         "only its own class's name (get_prop and the planner would read the name as that class): "
                         "rename it")
        err.instance = name  # type: ignore[attr-defined]
        raise err


def check_world(kb: "KnowledgeBase", *, loaded: bool = False) -> None:
    """The world graph's instances, poses, probabilities and joint values are sound.

    :param loaded: the world graph holds only what loading put there: statements about ``w:``
        individuals (:meth:`kb.store.Store.misplaced`), so none about a class needs looking for.
    :raises WorldError: naming the instance (its ``instance`` attribute holds the name).
    """
    kb.world.check()
    if not loaded:
        _no_class_statements(kb)
    for name, cls in kb.world.classes().items():
        check_instance_name(kb, name, cls)
    store = kb.store
    for pred, check in ((_POSITION, _pose), (_PROBABILITY, _probability), (_JOINTS, _joints)):
        for q in store.quads(None, pred, None, _DEFAULT):
            subject = getattr(q.subject, "value", "")
            if not subject.startswith(WORLD):
                continue
            try:
                check(store, q.object)
            except ValueError as e:
                name = subject[len(WORLD):]
                if isinstance(e, OldWorldValue):  # its new form as data: kind, term, old, new
                    err = old_world_error(f"instance {name!r}", e)
                    err.instance = name  # type: ignore[attr-defined]
                    raise err from None
                raise _instance_error(name, str(e)) from None


_CLASS_STATEMENT = (f'SELECT ?s ?p ?o WHERE {{ ?s ?p ?o FILTER(STRSTARTS(STR(?s), "{OBJ}") || '
                    f'STRSTARTS(STR(?s), "{CORE}")) }} LIMIT 1')


def _no_class_statements(kb: "KnowledgeBase") -> None:
    """The world graph states nothing about a class or the vocabulary (an UPDATE's ``p:cup pc:mass -1``
    would go unchecked there, and make every world saved from it unloadable)."""
    solutions = kb.store.ox.query(_CLASS_STATEMENT)  # the store's default graph: the world
    assert isinstance(solutions, ox.QuerySolutions)  # a SELECT
    for s, p, o in solutions:
        value = getattr(o, "value", str(o))
        raise WorldError(f"the world graph states {shorten(s.value)} {shorten(p.value)} {value!r}, a statement "
                         "about a class or the vocabulary; class knowledge belongs in an ontology file")


def _pose(store: object, term: object) -> None:
    """A pose node whose components are finite numbers in range (text, the older form, only while
    ``pragmata migrate`` reads a file as it was)."""
    if isinstance(term, ox.Literal):
        if not old_forms_read():
            raise world_old_form("position", term.value)
        limits.parse_pose(term.value, "position")
        return
    for k, c in enumerate(worldnodes.COMPONENTS):
        vals = [q.object for q in store.quads(term, ox.NamedNode(CORE + c), None, _DEFAULT)]  # type: ignore[attr-defined]
        if len(vals) > 1:
            raise ValueError(f"position: pc:{c} is stated {len(vals)} times")
        if vals:
            worldnodes.number(vals[0], f"position: pc:{c}")  # a number, not text
            (limits.coordinate if k < 3 else limits.angle)(vals[0].value, f"position: pc:{c}")  # type: ignore[attr-defined]


def _probability(store: object, term: object) -> None:
    limits.probability(getattr(term, "value", str(term)))


def _joints(store: object, term: object) -> None:
    """A ``pc:JointValue`` node (``pc:joint`` and a numeric ``pc:value``); ``'name=value ...'`` text only
    while ``pragmata migrate`` reads a file as it was."""
    if isinstance(term, ox.Literal):
        text = term.value
        if not old_forms_read():
            raise world_old_form("jointValues", text)
        for kv in text.split():
            key, sep, value = kv.partition("=")
            if not sep or not key:
                raise ValueError(f"joint values {text!r} must be 'name=value ...'")
            limits.coordinate(value, f"joint value {key}")
        return
    joints = [q.object for q in store.quads(term, _JOINT, None, _DEFAULT)]  # type: ignore[attr-defined]
    values = [q.object for q in store.quads(term, _VALUE, None, _DEFAULT)]  # type: ignore[attr-defined]
    if len(joints) != 1 or len(values) != 1:
        raise ValueError(f"joint value {getattr(term, 'value', term)} needs one pc:joint and one pc:value")
    what = f"joint value {getattr(joints[0], 'value', joints[0])}"
    limits.coordinate(worldnodes.number(values[0], what), what)


def instance_line(kb: "KnowledgeBase", name: str) -> tuple[str | None, int | None]:
    """The ontology file and line where a world instance declared in an ontology file is described."""
    file = kb.store.world_source(WORLD + name)
    return (None if file is None else str(file)), (subject_line(file, f"w:{name}") if file else None)

