"""The knowledge base: ontology files + world graph in one store.

:func:`load_kb` loads the ontology folders; :class:`KnowledgeBase` answers
questions about functional object classes — the hierarchy, inherited
properties (:meth:`KnowledgeBase.get_prop`, the paper's
``odb.get_prop(self.type, 'graspset', manip)``), action templates, predicates
and robots — and holds the :class:`~kb.world.World`. Class knowledge is read
with SPARQL once per class and cached; the ontology does not change while a
knowledge base is in use (an UPDATE that touches named graphs clears the
caches and bumps :attr:`KnowledgeBase.generation`).

Inheritance: a property's value comes from the most specific class in the
ancestor chain that states it. Within one class, a single-valued property
stated in several files takes the value of the file loaded last (an extra
ontology folder may refine a packaged class), with a warning in
:attr:`KnowledgeBase.warnings` naming both places; stated twice in one file
it is an error. Several-valued properties (shapes, joints) add up. Task
frames merge by name and grasp sets by hand, again most specific first.

Every value is checked when the knowledge base is built (:mod:`kb.validate`),
so every command reports a bad value at its file and line; a load of files an
earlier load already checked, byte for byte, reads that load's outcome from
:mod:`kb.loadcache` instead of checking again.
"""

from __future__ import annotations

import logging
import re
from dataclasses import replace
from pathlib import Path
from typing import Any, Callable, Sequence

import pyoxigraph as ox

from . import limits
from .shacl import literal_kinds
from .catalog import read_predicates, read_templates, templates_for
from .errors import KbWarning, OntologyError, PragmataError, QueryError, WorldError, where
from .locate import statement_line, subject_line
from .namespaces import CORE, OBJ, PREFIXES, ClassNames
from . import loadcache
from .ontology import (ClassInfo, Hierarchy, closest, graph_file, linearize, ontology_dirs, ontology_files,
                       read_hierarchy)
from .props import (BodyDims, Fields, body_dims, footprint_of, literal_value, read_fields, support_of,
                    to_articulation, to_footprint, to_joint, to_shapes, to_support, to_task_frame)
from .records import PredicateRecord, PropSource, TemplateRecord, TemplateUse
from .robots import RobotDescription, read_robot
from .store import QueryResult, Store
from .grasps import HandSpec
from .typedform import BODY, REFERENCES
from .validate import check_imports, check_world, instance_line, validate_classes
from .values import Footprint, Geometry, Grasp, TaskFrame

__all__ = ["ALIASES", "DERIVED", "KEYED", "KnowledgeBase", "PROPS", "PredicateRecord",
           "PropSource", "RobotDescription", "TemplateRecord", "derive_footprint", "load_kb"]

_MISSING: Any = object()

#: property name -> (pc: term, several values?, converter or None for a literal)
PROPS: dict[str, tuple[str, bool, Callable[..., Any] | None]] = {
    "mass": ("mass", False, None),
    "static": ("static", False, None),
    "hand": ("hand", False, None),
    "pumpStroke": ("pumpStroke", False, None),
    "servingHeight": ("servingHeight", False, None),
    "elasticModulus": ("elasticModulus", False, None),
    "flatFaceWidth": ("flatFaceWidth", False, None),
    "capacity": ("capacity", False, None),
    "maxOpening": ("maxOpening", False, None),
    "fingerDepth": ("fingerDepth", False, None),
    "tcpInset": ("tcpInset", False, None),
    "fingerWidth": ("fingerWidth", False, None),
    "closedGap": ("closedGap", False, None),
    "measuredOn": ("measuredOn", False, None),
    "urdf": ("urdf", False, None),
    "srdf": ("srdf", False, None),
    "basePose": ("basePose", False, None),
    "fixedJoint": ("fixedJoint", True, None),
    "shape": ("shape", True, to_shapes),
    "footprint": ("footprint", False, to_footprint),
    "supportArea": ("supportArea", False, to_support),
    "taskFrame": ("taskFrame", True, to_task_frame),
    "joint": ("joint", True, to_joint),
    "articulation": ("articulation", False, to_articulation),
    "graspSet": ("graspSet", True, None),
    "operation": ("operation", True, None),
    "manipulator": ("manipulator", True, None),
    "mountedHand": ("mountedHand", True, None),
    "mobileBase": ("mobileBase", True, None),
}
ALIASES = {"graspset": "graspSet", "task_frame": "taskFrame", "taskframe": "taskFrame", "support_area": "supportArea",
           "pump_stroke": "pumpStroke", "serving_height": "servingHeight"}
#: computed from other properties
DERIVED = ("geometry",)
#: properties whose ``key`` selects one value: hand type (or manipulator), frame name, joint name
KEYED = ("graspSet", "taskFrame", "joint")

#: literal properties and the check their value must pass (value, what) -> value
#: (which value kind each is comes from the SHACL shapes' ``pcs:ClassKnowledge``: :func:`kb.shacl.literal_kinds`)
LITERALS: dict[str, Callable[[Any, str], Any]] = {prop: limits.BY_KIND[kind]
                                                  for prop, kind in sorted(literal_kinds().items())}

#: properties :meth:`KnowledgeBase._compute` does more for than look up the most specific class's value
_COMPUTED = frozenset({"geometry", "footprint", "supportArea", "taskFrame", "joint", "graspSet"})
#: pc: term -> its IRI node (filled as terms are looked up)
_TERMS: dict[str, ox.NamedNode] = {}
_TOUCHES_NAMED = re.compile(r"\b(GRAPH|NAMED|ALL)\b", re.IGNORECASE)
log = logging.getLogger(__name__)
Item = tuple[Any, Path | None]


class KnowledgeBase:
    """Prior object knowledge (the ontology) and the world representation, in one store.

    :param files: Turtle files, loaded in this order (see :func:`load_kb` for folders).
    :raises OntologyError: for a file that is too large or does not parse, a malformed hierarchy
        or a bad value (:mod:`kb.validate`), at its file and line.
    """

    def __init__(self, files: Sequence[Path], *, cache: bool = True) -> None:
        from .world import World

        paths = [Path(f) for f in files]
        data = []
        for f in paths:
            try:
                limits.check_file(f, limits.MAX_RDF_FILE_BYTES, "ontology file")
            except ValueError as e:
                raise OntologyError(str(e), path=f) from None
            data.append(Store.read_file(f))
        real = [f.resolve() for f in paths]
        key = loadcache.key(real, data) if cache and loadcache.enabled() else None
        entry = loadcache.read(key, len(paths)) if key is not None else None
        self.store = Store.filled(paths, data, entry.layouts if entry is not None else None)
        self.files = tuple(files)
        self._order = {f: i for i, f in enumerate(real)}
        #: bumped whenever the ontology part changes (caches keyed on it must be dropped)
        self.generation = 0
        #: what loading accepted but a person should know (values overridden by a later file, imports)
        self.warnings: tuple[KbWarning, ...] = ()
        #: whether this load used what an earlier load of the same files found (:mod:`kb.loadcache`)
        self.cached = entry is not None
        self._reset_caches(entry.hierarchy if entry is not None else None)
        self.world = World(self)
        if entry is not None:
            self._warn(entry.warnings)
            return
        meshes: list[Path] = []
        self._validate(meshes)
        try:
            check_world(self, loaded=True)
        except WorldError as e:
            file, line = instance_line(self, getattr(e, "instance", ""))
            raise OntologyError(str(e), path=file, line=line) from None
        if key is not None:
            hierarchy = Hierarchy(self.classes, self.names, self._class_warnings)
            loadcache.write(key, loadcache.Entry(tuple(self.store.layouts), hierarchy, self.warnings,
                                                 tuple(sorted({m.as_posix() for m in meshes}))))

    def _validate(self, meshes: list[Path] | None = None) -> None:
        """Check every class value (:func:`kb.validate.validate_classes`) and collect the warnings.

        :param meshes: collects the mesh files the classes name.
        """
        read_predicates(self)  # a predicate outside p: is refused at its line now, not at the first plan
        self._warn((*self._class_warnings, *validate_classes(self, meshes), *check_imports(self)))

    def _warn(self, found: tuple[KbWarning, ...]) -> None:
        for w in found:
            if w not in self.warnings:
                log.warning("%s", w)
        self.warnings = found

    def _reset_caches(self, hierarchy: Hierarchy | None = None) -> None:
        hierarchy = hierarchy or read_hierarchy(self.store)
        self.classes: dict[str, ClassInfo] = hierarchy.classes
        #: class (and template) names to IRIs and back: ``p:`` and users' namespaces
        self.names: ClassNames = hierarchy.names
        self._class_warnings = hierarchy.warnings
        self.store.prefixes = {**PREFIXES, **self.names.prefixes}
        self._raw: dict[str, dict[str, list[Item]]] = {}
        self._terms: dict[tuple[str, str], list[Item]] = {}
        #: (class, property, key) -> (value, source) or None; a plain lookup keeps (class, term, file) as its
        #: source until it is asked for (:meth:`get_prop_with_source`)
        self._values: dict[tuple[str, str, str | None], tuple[Any, Any] | None] = {}
        self._ancestors: dict[str, tuple[str, ...]] = {}
        self._hands: dict[str, HandSpec] = {}
        self._children: dict[str, list[str]] = {c: [] for c in self.classes}
        for c, info in sorted(self.classes.items()):
            for parent in info.parents:
                self._children[parent].append(c)
        self._templates: list[TemplateRecord] | None = None
        self.generation += 1
        world = getattr(self, "world", None)
        if world is not None:
            world.reset_caches()

    # hierarchy ------------------------------------------------------------
    def require_class(self, name: str) -> ClassInfo:
        """The class ``name``; :class:`OntologyError` with the closest name if there is none."""
        try:
            return self.classes[name]
        except KeyError:
            dotted = name.replace(":", ".", 1)
            hint = (f" (outside Turtle, a class of a user's namespace is named prefix.local: {dotted!r})"
                    if ":" in name and dotted in self.classes else closest(name, self.classes))
            raise OntologyError(f"unknown class {name!r}{hint}") from None

    def ancestors(self, name: str) -> tuple[str, ...]:
        """``name`` and all its superclasses, most specific first."""
        if name not in self._ancestors:
            self.require_class(name)
            self._ancestors[name] = linearize(self.classes, name)
        return self._ancestors[name]

    def is_subclass(self, name: str, of: str) -> bool:
        """Whether ``name`` is ``of`` or derives from it (both must exist)."""
        self.require_class(of)
        return of in self.ancestors(name)

    def subclasses(self, name: str) -> list[str]:
        """All classes below ``name`` (including itself), sorted (a walk down the children: linear)."""
        self.require_class(name)
        found = {name}
        todo = [name]
        while todo:
            for child in self._children[todo.pop()]:
                if child not in found:
                    found.add(child)
                    todo.append(child)
        return sorted(found)

    def children(self, name: str) -> list[str]:
        """The direct subclasses of ``name``, sorted."""
        return list(self._children.get(name, ()))

    def roots(self) -> list[str]:
        """Classes without a superclass in the object namespace, sorted."""
        return sorted(c for c, info in self.classes.items() if not info.parents)

    def class_of(self, subject: str) -> str:
        """``subject`` itself if it is a class, else the class of the world instance ``subject``."""
        if subject in self.classes:
            return subject
        if self.world.has(subject):
            return self.world.class_of(subject)
        names = [*self.classes, *self.world.instances()]
        raise OntologyError(f"no class or instance {subject!r}{closest(subject, names)}")

    def is_movable(self, name: str) -> bool:
        """Whether pick and place can handle instance ``name``: an ``_object`` that is not static
        (``pc:static``) and has a grasp set."""
        if not self.world.has(name):
            return False
        cls = self.world.class_of(name)
        if "_object" not in self.ancestors(cls) or self.get_prop(name, "static", default=False):
            return False
        return bool(self.get_prop(name, "graspSet", default=None))

    # SPARQL --------------------------------------------------------------
    def query(self, text: str) -> QueryResult:
        """SELECT / ASK / CONSTRUCT over ontology and world (prefixes pc:, p:, w:, rdf:, ... bound).

        :raises QueryError: on a syntax error (with its position) or a failed evaluation.
        """
        return self.store.query(text)

    def update(self, text: str) -> None:
        """SPARQL UPDATE; edits without ``GRAPH`` go to the world; all or nothing.

        Unlike a query, an update's ``WHERE`` sees only the world graph unless
        it names graphs (``GRAPH ?g { ... }``).

        After the update the world must still be valid (every instance of a
        known class) and, if named graphs were touched, the hierarchy too;
        otherwise everything is put back.

        :raises QueryError: on a syntax error, a failed operation or an invalid result; nothing changes.
        """
        touches_ontology = bool(_TOUCHES_NAMED.search(text))
        before = list(self.store.ox) if touches_ontology else None
        snap = None if touches_ontology else self.world.snapshot()
        warnings = self.warnings
        self.store.update(text)
        try:
            if touches_ontology:
                self._reset_caches()
                self._validate()
            check_world(self)
        except PragmataError as e:
            if before is not None:
                self.store.ox.clear()
                self.store.ox.extend(before)
                self._reset_caches()
                self.warnings = warnings
            elif snap is not None:
                self.world.restore(snap)
            raise QueryError(f"SPARQL update rejected, nothing was changed: {e}") from None

    # raw class knowledge -------------------------------------------------------
    def fields(self, node: Any) -> Fields:
        """The ``pc:`` fields of a structured value node (a shape, a grasp, ...); a reference (``pc:hand
        p:two_finger``) as the name it stands for (:data:`kb.typedform.REFERENCES`)."""
        fields = read_fields(self.store, node)
        for term in REFERENCES.keys() & fields.keys():
            fields[term] = [self._reference(v) for v in fields[term]]
        return fields

    def _reference(self, v: Any) -> Any:
        """The name an IRI stands for: a class's name, or a body's (``object.pick``); other values unchanged."""
        if not isinstance(v, ox.NamedNode):
            return v
        return v.value[len(BODY):] if v.value.startswith(BODY) else self.names.local(v.value)

    _fields = fields

    def _class_raw(self, cls: str) -> dict[str, list[Item]]:
        """Every ``pc:`` statement of ``cls`` in an ontology file: term -> (object, file), in order."""
        if cls not in self._raw:
            raw: dict[str, list[Item]] = {}
            for q in self.store.quads(ox.NamedNode(self.names.iri(cls)), None, None, None):
                pred = q.predicate.value
                if pred.startswith(CORE) and isinstance(q.graph_name, ox.NamedNode):
                    raw.setdefault(pred[len(CORE):], []).append((q.object, graph_file(q.graph_name)))
            for items in raw.values():
                items.sort(key=self._item_order)
            self._raw[cls] = raw
        return self._raw[cls]

    def _item_order(self, item: Item) -> tuple[int, str]:
        """File load order, then written order (blank node ids sort so)."""
        return (self._order.get(item[1], -1) if item[1] is not None else -1), str(item[0])

    def _term_raw(self, cls: str, term: str) -> list[Item]:
        """The statements of one ``pc:`` term of ``cls`` (:meth:`_class_raw` of that term, read alone: a
        lookup of one property reads only its statements)."""
        raw = self._raw.get(cls)
        if raw is not None:
            return raw.get(term, [])
        found = self._terms.get((cls, term))
        if found is None:
            node = _TERMS.get(term) or _TERMS.setdefault(term, ox.NamedNode(CORE + term))
            found = [(q.object, graph_file(g)) for q in self.store.ox.quads_for_pattern(
                ox.NamedNode(self.names.iri(cls)), node, None, None) if type(g := q.graph_name) is ox.NamedNode]
            if len(found) > 1:
                found.sort(key=self._item_order)
            self._terms[(cls, term)] = found
        return found

    def _source(self, cls: str, term: str, file: Path | None, note: str = "") -> PropSource:
        """Where ``cls`` states ``term`` in ``file`` (the line is found when asked for)."""
        return PropSource(cls, file, (self.names.curie(cls), f"pc:{term}") if file else None, note)

    def _items(self, cls: str, prop: str) -> list[Item]:
        """The statements of ``prop`` on ``cls`` that count: all of them, or the last file's single one."""
        term, many, _ = PROPS[prop]
        items = self._term_raw(cls, term)
        if many or len(items) < 2:
            return items
        last = items[-1][1]
        mine = [it for it in items if it[1] == last]
        if len(mine) > 1:
            src = self._source(cls, term, last)
            raise OntologyError(f"{self.names.curie(cls)} has {len(mine)} values of pc:{term}; it takes one", path=src.file,
                                line=src.line)
        return mine

    def _convert(self, cls: str, prop: str, items: list[Item]) -> Any:
        term, many, conv = PROPS[prop]
        try:
            if conv is None:
                vals = [literal_value(o) if isinstance(o, ox.Literal) else
                        self._reference(o) if term in REFERENCES else o for o, _ in items]
                check = LITERALS.get(prop)
                if check is not None:
                    vals = [check(v, "value") for v in vals]
                elif prop == "static" and not all(isinstance(v, bool) for v in vals):
                    raise ValueError(f"value {vals[0]!r} must be true or false")
                return vals if many else vals[0]
            out: list[Any] = []
            for o, file in items:
                # mesh files are relative to the Turtle file that names them
                v = conv(self.fields(o), file.parent if file else None) if prop == "shape" else conv(self.fields(o))
                out.extend(v if isinstance(v, list) else [v])
            return out if many else out[0]
        except ValueError as e:  # ValueError_ and the value types' own checks
            src = self._source(cls, term, items[-1][1])
            raise OntologyError(f"{self.names.curie(cls)} pc:{term}: {e}", path=src.file, line=src.line) from None

    def _stated(self, cls: str, prop: str) -> tuple[str, list[Item]] | None:
        """The most specific class of ``cls``'s ancestors that states ``prop``, and its statements."""
        items = self._items(cls, prop)  # the class itself first: its ancestors are not needed then
        if items:
            return cls, items
        for c in self.ancestors(cls)[1:]:
            items = self._items(c, prop)
            if items:
                return c, items
        return None

    def _lookup(self, cls: str, prop: str) -> tuple[Any, PropSource] | None:
        """The most specific class's value of ``prop`` for ``cls`` (no key)."""
        found = self._stated(cls, prop)
        if found is None:
            return None
        c, items = found
        return self._convert(c, prop, items), self._source(c, PROPS[prop][0], items[-1][1])

    # properties ------------------------------------------------------------
    def get_prop(self, subject: str, prop: str, key: str | None = None, default: Any = _MISSING) -> Any:
        """The effective value of ``prop`` for a class or a world instance.

        Values come from the most specific class that defines them (derived
        classes override). ``key`` selects among keyed values: the hand type,
        a manipulator class or a manipulator instance for ``graspSet`` (a list
        of :class:`~kb.values.Grasp`, in rank order), the frame name for
        ``taskFrame``, the joint name for ``joint``. Without a key,
        ``taskFrame`` is every frame (merged by name) and ``graspSet`` the
        most specific class's first set. Derived: ``geometry``
        (:class:`~kb.values.Geometry` of shapes and joints); ``footprint``
        falls back to a rectangle around the shapes.

        :param default: returned when nothing defines the value (instead of raising).
        :raises OntologyError: for an unknown class, instance or property, a key on an
            unkeyed property, or a missing value without ``default``.
        """
        return self._get(subject, prop, key, default)[0]

    def get_prop_with_source(self, subject: str, prop: str, key: str | None = None,
                             default: Any = _MISSING) -> tuple[Any, PropSource | None]:
        """Like :meth:`get_prop`, also returning where the value was defined (``None`` for a default)."""
        value, src, cache_key = self._get(subject, prop, key, default)
        if isinstance(src, tuple):  # a plain lookup's statement: its source is made when first asked for
            made = self._source(*src)
            stored = self._values[cache_key]
            assert stored is not None
            self._values[cache_key] = (stored[0], made)
            return value, made
        return value, src

    def _get(self, subject: str, prop: str, key: str | None, default: Any
             ) -> tuple[Any, PropSource | tuple[str, str, Path | None] | None, tuple[str, str, str | None]]:
        """The value, its source (or the statement's class, term and file), and the cache key."""
        cls = subject if subject in self.classes else self.class_of(subject)
        prop = ALIASES.get(prop, prop)
        if prop == "graspSet" and key is not None:
            key = self._hand_key(key)
        cache_key = (cls, prop, key)
        if cache_key not in self._values:  # absent values are cached too: a deep chain is walked once
            if prop not in PROPS and prop not in DERIVED:
                raise OntologyError(f"unknown property {prop!r}{closest(prop, [*PROPS, *DERIVED])}")
            if key is not None and prop not in KEYED:
                raise OntologyError(f"property {prop!r} takes no key (keyed properties: {', '.join(KEYED)}); "
                                    f"got key {key!r}")
            self._values[cache_key] = self._compute(cls, prop, key)
        found = self._values[cache_key]
        if found is None:
            if default is not _MISSING:
                return default, None, cache_key
            what = f" for {key!r}" if key is not None else ""
            chain = self.ancestors(cls)
            looked = ", ".join(chain) if len(chain) <= 12 else f"{', '.join(chain[:10])}, ... ({len(chain)} classes)"
            raise OntologyError(f"{cls} has no {prop}{what} (looked in {looked})")
        value, src = found
        return (list(value) if isinstance(value, list) else value), src, cache_key

    def _hand_key(self, key: str) -> str:
        if key in self.classes and "_manipulator" in self.classes and self.is_subclass(key, "_manipulator"):
            return str(self.get_prop(key, "hand"))
        if key not in self.classes and self.world.has(key):
            return self.hand_of(key)
        return key

    def _compute(self, cls: str, prop: str, key: str | None
                 ) -> tuple[Any, PropSource | tuple[str, str, Path | None]] | None:
        if prop not in _COMPUTED:
            stated = self._stated(cls, prop)
            if stated is None:
                return None
            c, items = stated
            return self._convert(c, prop, items), (c, PROPS[prop][0], items[-1][1])
        if prop == "geometry":
            return self._geometry(cls)
        if prop == "footprint":
            found = self._lookup(cls, "footprint")
            if found is not None:
                return found
            geo = self._geometry(cls)
            if geo is None:
                return None
            src = geo[1]
            return derive_footprint(geo[0]), replace(src, note="derived from pc:shape")
        if prop == "supportArea":
            found = self._lookup(cls, "supportArea")
            if found is not None:
                return found
            geo = self._geometry(cls)
            if geo is None:
                return None
            area, how = support_of(geo[0])
            src = geo[1]
            return (area, replace(src, note=f"derived: {how}")) if area is not None else None
        if prop == "taskFrame":
            frames = self.task_frames(cls)
            if key is None:
                return ([f for f, _ in frames], frames[0][1]) if frames else None
            return next(((f, s) for f, s in frames if f.name == key), None)
        if prop == "joint" and key is not None:
            found = self._lookup(cls, "joint")
            if found is None:
                return None
            return next(((j, found[1]) for j in found[0] if j.name == key), None)
        if prop == "graspSet":
            return self._grasps(cls, key)
        return self._lookup(cls, prop)

    def _geometry(self, cls: str) -> tuple[Geometry, PropSource] | None:
        shapes = self._lookup(cls, "shape")
        if shapes is None:
            return None
        joints = self._lookup(cls, "joint")
        try:
            return Geometry(tuple(shapes[0]), tuple(joints[0]) if joints else ()), shapes[1]
        except ValueError as e:
            src = joints[1] if joints else shapes[1]
            raise OntologyError(f"{self.names.curie(src.cls)}: {e}", path=src.file, line=src.line) from None

    def task_frames(self, subject: str) -> list[tuple[TaskFrame, PropSource]]:
        """Every task frame of a class or instance, merged by name (most specific class wins)."""
        cls = self.class_of(subject)
        seen: dict[str, tuple[TaskFrame, PropSource]] = {}
        for c in self.ancestors(cls):
            mine: dict[str, tuple[TaskFrame, PropSource]] = {}
            for item in self._class_raw(c).get("taskFrame", []):
                for frame in self._convert(c, "taskFrame", [item]):
                    mine[frame.name] = (frame, self._source(c, "taskFrame", item[1]))  # later file wins
            for name, value in mine.items():
                seen.setdefault(name, value)
        return list(seen.values())

    def hand_types(self, hand: str) -> tuple[str, ...]:
        """``hand`` and the hand types it inherits grasp sets from, most specific first.

        A hand type is a subclass of ``p:_hand`` (``p:panda_hand rdfs:subClassOf p:two_finger``,
        the hierarchy :func:`kb.ontology.read_hierarchy` reads by SPARQL); a key that is no such
        class is a hand type of its own, with nothing to inherit.
        """
        if hand in self.classes and "_hand" in self.classes and self.is_subclass(hand, "_hand"):
            return tuple(h for h in self.ancestors(hand) if h != "_hand" and self.is_subclass(h, "_hand"))
        return (hand,)

    def _grasps(self, cls: str, hand: str | None) -> tuple[list[Grasp], PropSource] | None:
        """The grasps of ``cls`` for ``hand`` that fit it (:mod:`kb.graspsets`: lookup, default, fit)."""
        from .graspsets import fitting

        return fitting(self, cls, hand)

    def _blame_size(self, cls: str, owner: str, src: PropSource, e: ValueError) -> None:
        """A pattern of ``owner`` that cannot grasp ``cls`` at its size: blame the statement of that size.

        :raises OntologyError: at ``cls``'s shape statement when that shape is stated elsewhere than the
            pattern (a user's cylinder of radius 999 under ``_bottle``'s ring pattern).
        """
        found = self._lookup(cls, "shape")
        if found is None or found[1].cls == owner:
            return
        shape = found[1]
        raise OntologyError(f"{self.names.curie(shape.cls)} pc:shape: the object is too large or too small for the "
                            f"grasp pattern it inherits from {self.names.curie(owner)} ({where(src.file, src.line)}): {e}",
                            path=shape.file, line=shape.line) from None

    def grasp_sets(self, subject: str) -> dict[str, tuple[list[Grasp], PropSource]]:
        """Every hand type's effective grasp set for a class or instance (hand -> grasps, source)."""
        cls = self.class_of(subject)
        hands: set[str] = set()
        for c in self.ancestors(cls):
            for node, _ in self._class_raw(c).get("graspSet", []):
                hands.add(str(self.fields(node).get("hand", ["?"])[0]))
        return {h: self.get_prop_with_source(cls, "graspSet", h) for h in sorted(hands)}  # type: ignore[misc]

    def _dims(self, cls: str) -> BodyDims | None:
        found = self._lookup(cls, "shape")
        if found is None:
            return None
        raw = [self.fields(o) for o, _ in self._items(found[1].cls, "shape")]
        joints = self._lookup(cls, "joint")
        return body_dims(found[0], raw, tuple(joints[0]) if joints else ())

    def hand_spec(self, hand: str) -> HandSpec:
        """The geometry of hand type ``hand`` from its class ``p:<hand>`` (a subclass of ``p:_hand``).

        A hand type with ``pc:measuredOn p:<robot>`` is measured on that robot's URDF (the first manipulator
        whose class has this hand; :func:`kb.hands.measure_hand`): opening, closed gap, finger depth, tcp
        inset and pad width come from there, and the hand type must not state them again. Otherwise they
        are the stated ``pc:maxOpening``, ``pc:fingerDepth``, ``pc:tcpInset``, ``pc:fingerWidth`` and
        ``pc:closedGap`` (default 0).

        :raises OntologyError: if there is no such class, it lacks pc:maxOpening / pc:fingerDepth, or its
            pc:measuredOn robot does not have it.
        """
        if hand not in self._hands:  # kept until the ontology changes (lint asks once per class and hand)
            self._hands[hand] = self._hand_spec(hand)
        return self._hands[hand]

    def _hand_spec(self, hand: str) -> HandSpec:
        if hand not in self.classes or "_hand" not in self.classes or not self.is_subclass(hand, "_hand"):
            raise OntologyError(f"hand type {hand!r} has no class p:{hand} (a subclass of p:_hand with "
                                f"pc:maxOpening and pc:fingerDepth){closest(hand, self.classes)}")
        info = self.classes[hand]
        line = subject_line(info.file, f"p:{hand}") if info.file else None
        robot = self.get_prop(hand, "measuredOn", default=None)
        if robot is not None:
            return self._measured_hand(hand, str(getattr(robot, "value", robot)), info.file, line)
        try:
            return HandSpec(hand, float(self.get_prop(hand, "maxOpening")), float(self.get_prop(hand, "fingerDepth")),
                            float(self.get_prop(hand, "tcpInset", default=0.02)),
                            float(self.get_prop(hand, "fingerWidth", default=0.02)),
                            float(self.get_prop(hand, "closedGap", default=0.0)))
        except ValueError as e:
            raise OntologyError(str(e), path=info.file, line=line) from None

    def _measured_hand(self, hand: str, robot: str, file: Path | None, line: int | None) -> HandSpec:
        from .hands import measure_hand  # reads the URDF once; cached there

        robot = robot[len(OBJ):] if robot.startswith(OBJ) else robot
        said = [k for k in ("maxOpening", "fingerDepth", "tcpInset", "fingerWidth", "closedGap")
                if (src := self.get_prop_with_source(hand, k, default=None)[1]) is not None and src.cls == hand]
        if said:
            raise OntologyError(f"hand type {hand}: states {', '.join('pc:' + k for k in said)} and pc:measuredOn "
                                f"p:{robot}; its geometry is measured on that robot's URDF, so say it once",
                                path=file, line=line)
        if robot not in self.robots():
            raise OntologyError(f"hand type {hand}: pc:measuredOn {robot!r} is no robot{closest(robot, self.robots())}",
                                path=file, line=line)
        desc = self.robot(robot)
        arms = [a for a in desc.arms if a.hand == hand]
        if not arms:
            raise OntologyError(f"hand type {hand}: pc:measuredOn p:{robot}, but no manipulator of {robot} has this "
                                "hand", path=file, line=line)
        m = measure_hand(desc, arms[0].name)
        try:
            return HandSpec(hand, m.opening, m.finger_depth, m.tcp_inset, m.finger_width, max(m.closed_gap, 0.0))
        except ValueError as e:
            raise OntologyError(f"{e} (measured on p:{robot})", path=file, line=line) from None

    def hand_of(self, manipulator: str) -> str:
        """The hand type key (``two_finger``) of a manipulator instance."""
        return str(self.get_prop(self.world.class_of(manipulator), "hand"))

    def effective_props(self, subject: str) -> dict[str, tuple[Any, PropSource]]:
        """Every property that has a value for a class or instance, with its source.

        Grasp sets appear once per hand as ``graspSet[two_finger]``.
        """
        out: dict[str, tuple[Any, PropSource]] = {}
        for prop in [*PROPS, *DERIVED]:
            if prop == "graspSet":
                continue
            value, src = self.get_prop_with_source(subject, prop, default=None)
            if src is not None:
                out[prop] = (value, src)
        for hand, found in self.grasp_sets(subject).items():
            out[f"graspSet[{hand}]"] = found
        return out

    # templates, predicates, robots -------------------------------------------------
    def templates(self) -> list[TemplateRecord]:
        """Every action template of the ontology, sorted by name."""
        if self._templates is None:
            self._templates = read_templates(self)
        return list(self._templates)

    def templates_for(self, subject: str) -> list[TemplateUse]:
        """The templates a class or instance has (``own``), ``inherited`` and ``overridden``."""
        return templates_for(self, self.class_of(subject))

    def predicates(self) -> list[PredicateRecord]:
        """Every declared symbolic predicate, sorted by name."""
        return read_predicates(self)

    def robots(self) -> list[str]:
        """The robot classes (subclasses of ``_robot``)."""
        return [c for c in self.subclasses("_robot") if c != "_robot"] if "_robot" in self.classes else []

    def robot(self, name: str) -> RobotDescription:
        """A robot's description (files, base pose, manipulators, operations); see :mod:`kb.robots`.

        :raises OntologyError: for an unknown robot or a malformed statement (file and line).
        """
        return read_robot(self, name)


def derive_footprint(geo: Geometry) -> Footprint:
    """The footprint of a geometry whose class gives none (:func:`kb.props.footprint_of`).

    :raises OntologyError: for a geometry without shapes.
    """
    try:
        return footprint_of(geo)
    except ValueError as e:
        raise OntologyError(str(e)) from None


def load_kb(extra: Sequence[str | Path] = (), *, use_env: bool = True, cache: bool = True) -> KnowledgeBase:
    """Load the packaged ontology, the ``PRAGMATA_ONTOLOGY_PATH`` folders and ``extra`` folders.

    :param extra: further ontology folders (``--ontology DIR``), loaded last.
    :param use_env: read ``PRAGMATA_ONTOLOGY_PATH`` (``:``-separated folders).
    :param cache: use and keep what an earlier load of the same files found (:mod:`kb.loadcache`).
    :raises OntologyError: for a missing folder or a bad file (naming file and line).
    """
    return KnowledgeBase(ontology_files(ontology_dirs(extra, use_env=use_env)), cache=cache)
