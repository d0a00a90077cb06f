"""The knowledge base: ontology files + world graph in one store.

:func:`load_kb` loads the ontology folders; :class:`KnowledgeBase` answers
questions about functional object classes — the hierarchy, inherited
properties (:meth:`KnowledgeBase.get_prop`, the paper's
``odb.get_prop(self.type, 'graspset', manip)``), action templates, predicates
and robots — and holds the :class:`~kb.world.World`. Class knowledge is read
with SPARQL once per class and cached; the ontology does not change while a
knowledge base is in use (an UPDATE that touches it clears the caches).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import pyoxigraph as ox

from .errors import OntologyError, WorldError
from .locate import statement_line
from .namespaces import CORE, OBJ
from .ontology import ClassInfo, closest, graph_file, linearize, ontology_dirs, ontology_files, read_hierarchy
from .props import (Fields, ValueError_, body_dims, expand_pattern, read_fields, scalar, to_articulation,
                    to_footprint, to_grasp, to_joint, to_shapes, to_support, to_task_frame)
from .store import QueryResult, Store
from .values import Footprint, Geometry, Grasp

_MISSING: Any = object()


@dataclass(frozen=True)
class PropSource:
    """Where an effective property value was defined."""

    cls: str
    file: Path | None
    line: int | None


@dataclass(frozen=True)
class TemplateRecord:
    """An action template as the ontology states it (the header is parsed by the reasoner)."""

    name: str  # "_object.pick"
    owner: str  # "_object"
    action: str  # "pick"
    body: str  # registered body name
    header: str
    file: Path | None
    line: int | None  # line of the pc:header statement
    header_line: int | None  # line where the header text starts (for PDDL positions)


@dataclass(frozen=True)
class PredicateRecord:
    name: str
    signature: str
    forbids: tuple[str, ...]
    file: Path | None
    line: int | None


@dataclass(frozen=True)
class ManipulatorInfo:
    name: str
    cls: str
    tcp: str
    hand: str


@dataclass(frozen=True)
class RobotInfo:
    name: str
    urdf: str
    srdf: str
    manipulators: tuple[ManipulatorInfo, ...]
    operations: tuple[str, ...]


_CLASS_PROPS = """
SELECT ?c ?p ?o ?g WHERE { GRAPH ?g { ?c ?p ?o } FILTER(STRSTARTS(STR(?p), STR(pc:))) }
"""

_TEMPLATES = """
SELECT ?t ?owner ?action ?body ?header ?g WHERE {
  GRAPH ?g { ?t a pc:ActionTemplate ; pc:templateOf ?owner ; pc:header ?header . }
  OPTIONAL { ?t pc:action ?action } OPTIONAL { ?t pc:body ?body }
} ORDER BY ?t
"""

_PREDICATES = """
SELECT ?prop ?sig ?g (GROUP_CONCAT(STR(?f); separator=" ") AS ?forbids) WHERE {
  GRAPH ?g { ?prop pc:predicate ?sig }
  OPTIONAL { ?prop pc:forbids ?f }
} GROUP BY ?prop ?sig ?g ORDER BY ?prop
"""

#: property name -> (pc: term, several values?, converter or None for a literal)
PROPS: dict[str, tuple[str, bool, Callable[..., Any] | None]] = {
    "mass": ("mass", False, None),
    "static": ("static", False, None),
    "hand": ("hand", False, None),
    "pumpStroke": ("pumpStroke", False, None),
    "servingHeight": ("servingHeight", False, None),
    "urdf": ("urdf", False, None),
    "srdf": ("srdf", False, None),
    "shape": ("shape", True, to_shapes),
    "footprint": ("footprint", False, to_footprint),
    "supportArea": ("supportArea", False, to_support),
    "taskFrame": ("taskFrame", True, to_task_frame),
    "joint": ("joint", True, to_joint),
    "articulation": ("articulation", False, to_articulation),
    "graspSet": ("graspSet", True, None),
    "operation": ("operation", True, None),
    "manipulator": ("manipulator", True, None),
}
ALIASES = {"graspset": "graspSet", "task_frame": "taskFrame", "taskframe": "taskFrame", "support_area": "supportArea"}
DERIVED = ("geometry",)


class KnowledgeBase:
    """Prior object knowledge (the ontology) and the world representation, in one store."""

    def __init__(self, files: Sequence[Path]) -> None:
        from .world import World

        self.store = Store()
        for f in files:
            self.store.load_file(f)
        self.files = tuple(files)
        self._reset_caches()
        self.world = World(self)

    def _reset_caches(self) -> None:
        self.classes: dict[str, ClassInfo] = read_hierarchy(self.store)
        self._raw: dict[str, dict[str, list[tuple[Any, Path | None]]]] = {}
        self._values: dict[tuple[str, str, str | None], tuple[Any, PropSource]] = {}
        self._ancestors: dict[str, tuple[str, ...]] = {}

    # hierarchy ------------------------------------------------------------
    def require_class(self, name: str) -> ClassInfo:
        try:
            return self.classes[name]
        except KeyError:
            raise OntologyError(f"unknown class {name!r}{closest(name, self.classes)}") from None

    def ancestors(self, name: str) -> tuple[str, ...]:
        """``name`` and all its superclasses, most specific first."""
        if name not in self._ancestors:
            self.require_class(name)
            self._ancestors[name] = linearize(self.classes, name)
        return self._ancestors[name]

    def is_subclass(self, name: str, of: str) -> bool:
        return of in self.ancestors(name)

    def subclasses(self, name: str) -> list[str]:
        """All classes below ``name`` (including itself), sorted."""
        self.require_class(name)
        return sorted(c for c in self.classes if name in self.ancestors(c))

    def children(self, name: str) -> list[str]:
        return sorted(c for c, info in self.classes.items() if name in info.parents)

    # SPARQL --------------------------------------------------------------
    def query(self, text: str) -> QueryResult:
        """SELECT / ASK / CONSTRUCT over ontology and world (prefixes pc:, p:, w:, rdf:, ... bound)."""
        return self.store.query(text)

    def update(self, text: str) -> None:
        """SPARQL UPDATE; edits without ``GRAPH`` go to the world; all or nothing."""
        self.store.update(text)
        self._reset_caches()

    # properties ------------------------------------------------------------
    def _class_raw(self, cls: str) -> dict[str, list[tuple[Any, Path | None]]]:
        if cls not in self._raw:
            res = self.store.query(_CLASS_PROPS, substitutions={"c": ox.NamedNode(OBJ + cls)})
            raw: dict[str, list[tuple[Any, Path | None]]] = {}
            for _, p, o, g in res.rows:
                raw.setdefault(p.value[len(CORE):], []).append((o, graph_file(g)))
            self._raw[cls] = raw
        return self._raw[cls]

    def _convert(self, cls: str, prop: str, items: list[tuple[Any, Path | None]]) -> Any:
        term, many, conv = PROPS[prop]
        file = items[0][1]
        line = statement_line(file, f"p:{cls}", f"pc:{term}") if file else None
        try:
            if prop == "graspSet":
                return [(self._fields(o), f) for o, f in items]
            if conv is None:
                from .props import literal_value

                vals = [literal_value(o) if isinstance(o, ox.Literal) else o for o, _ in items]
                return vals if many else vals[0]
            if many:
                out: list[Any] = []
                for o, _ in items:
                    v = conv(self._fields(o))
                    out.extend(v if isinstance(v, list) else [v])
                return out
            return conv(self._fields(items[0][0]))
        except (ValueError_, ValueError) as e:
            raise OntologyError(f"p:{cls} pc:{term}: {e}", path=file, line=line) from None

    def _fields(self, node: Any) -> Fields:
        return read_fields(self.store, node)

    def _lookup(self, cls: str, prop: str) -> tuple[Any, PropSource] | None:
        """The most specific class's value of ``prop`` for ``cls`` (no key)."""
        for c in self.ancestors(cls):
            items = self._class_raw(c).get(PROPS[prop][0])
            if items:
                file = items[0][1]
                src = PropSource(c, file, statement_line(file, f"p:{c}", f"pc:{PROPS[prop][0]}") if file else None)
                return self._convert(c, prop, items), src
        return None

    def get_prop(self, subject: str, prop: str, key: str | None = None, default: Any = _MISSING) -> Any:
        """The effective value of ``prop`` for a class or a world instance.

        Values come from the most specific class that defines them (derived
        classes override). ``key`` selects among keyed values: the hand type or
        a manipulator instance for ``graspSet`` (a list of :class:`Grasp`,
        tried in rank order), the frame name for ``taskFrame``. Derived
        properties: ``geometry`` (:class:`Geometry` of shapes and joints).
        """
        value, _ = self.get_prop_with_source(subject, prop, key, default)
        return value

    def get_prop_with_source(self, subject: str, prop: str, key: str | None = None,
                             default: Any = _MISSING) -> tuple[Any, PropSource | None]:
        cls = self.world.class_of(subject) if subject not in self.classes and self.world.has(subject) else subject
        self.require_class(cls)
        prop = ALIASES.get(prop, prop)
        if prop not in PROPS and prop not in DERIVED:
            raise OntologyError(f"unknown property {prop!r}{closest(prop, [*PROPS, *DERIVED])}")
        if prop == "graspSet" and key is not None and self.world.has(key):
            key = self.hand_of(key)
        cache_key = (cls, prop, key)
        if cache_key not in self._values:
            found = self._compute(cls, prop, key)
            if found is None:
                if default is not _MISSING:
                    return default, None
                what = f" for {key!r}" if key is not None else ""
                raise OntologyError(f"{cls} has no {prop}{what} (looked in {', '.join(self.ancestors(cls))})")
            self._values[cache_key] = found
        return self._values[cache_key]

    def _compute(self, cls: str, prop: str, key: str | None) -> tuple[Any, PropSource] | None:
        if prop == "geometry":
            shapes = self._lookup(cls, "shape")
            if shapes is None:
                return None
            joints = self._lookup(cls, "joint")
            return Geometry(tuple(shapes[0]), tuple(joints[0]) if joints else ()), shapes[1]
        if prop == "footprint":
            found = self._lookup(cls, "footprint")
            if found is not None or key is not None:
                return found
            geo = self._compute(cls, "geometry", None)
            return None if geo is None else (derive_footprint(geo[0]), geo[1])
        if prop == "taskFrame":
            for c in self.ancestors(cls):
                found = self._lookup(c, "taskFrame") if self._class_raw(c).get("taskFrame") else None
                if found is None:
                    continue
                frames = [f for f in found[0] if key is None or f.name == key]
                if frames:
                    return (frames[0] if key is not None else frames), found[1]
            return None
        if prop == "graspSet":
            return self._grasps(cls, key)
        return self._lookup(cls, prop)

    def _grasps(self, cls: str, hand: str | None) -> tuple[list[Grasp], PropSource] | None:
        for c in self.ancestors(cls):
            items = self._class_raw(c).get("graspSet")
            if not items:
                continue
            file = items[0][1]
            line = statement_line(file, f"p:{c}", "pc:graspSet") if file else None
            for node, _ in items:
                fields = self._fields(node)
                try:
                    set_hand = scalar(fields, "hand", str)
                    if hand is not None and set_hand != hand:
                        continue
                    grasps = [to_grasp(self._fields(g), c) for g in fields.get("grasp", [])]
                    if fields.get("pattern"):
                        dims = self._dims(cls)
                        for pat in fields["pattern"]:
                            grasps.extend(expand_pattern(self._fields(pat), dims, c))
                except (ValueError_, ValueError) as e:
                    raise OntologyError(f"p:{c} pc:graspSet: {e}", path=file, line=line) from None
                order = {id(g): i for i, g in enumerate(grasps)}
                grasps.sort(key=lambda g: (g.rank, order[id(g)]))
                return grasps, PropSource(c, file, line)
        return None

    def _dims(self, cls: str):  # noqa: ANN202 - BodyDims | None
        found = self._lookup(cls, "shape")
        if found is None:
            return None
        src = found[1].cls
        raw = [self._fields(o) for o, _ in self._class_raw(src).get("shape", [])]
        return body_dims(found[0], raw)

    def hand_of(self, manipulator: str) -> str:
        """The hand type key (``two_finger``) of a manipulator instance."""
        return str(self.get_prop(self.world.class_of(manipulator), "hand"))

    def effective_props(self, subject: str) -> dict[str, tuple[Any, PropSource]]:
        """Every property that has a value for a class or instance, with its source."""
        out: dict[str, tuple[Any, PropSource]] = {}
        for prop in [*PROPS, *DERIVED]:
            if prop in ("graspSet",):
                continue
            value, src = self.get_prop_with_source(subject, prop, default=None)
            if src is not None:
                out[prop] = (value, src)
        cls = self.world.class_of(subject) if subject not in self.classes else subject
        hands = set()
        for c in self.ancestors(cls):
            for node, _ in self._class_raw(c).get("graspSet", []):
                hands.add(str(self._fields(node).get("hand", ["?"])[0]))
        for hand in sorted(hands):
            out[f"graspSet[{hand}]"] = self.get_prop_with_source(cls, "graspSet", hand)  # type: ignore[assignment]
        return out

    # templates, predicates, robots -------------------------------------------------
    def templates(self) -> list[TemplateRecord]:
        out = []
        for t, owner, action, body, header, g in self.store.query(_TEMPLATES).rows:
            file = graph_file(g)
            name = t.value[len(OBJ):] if t.value.startswith(OBJ) else t.value
            subj = f"p:{name}"
            line = statement_line(file, subj, "pc:header") if file else None
            owner_name = owner.value[len(OBJ):] if owner.value.startswith(OBJ) else owner.value
            if owner_name not in self.classes:
                raise OntologyError(f"template {name} belongs to unknown class {owner_name!r}"
                                    f"{closest(owner_name, self.classes)}",
                                    path=file, line=statement_line(file, subj, "pc:templateOf") if file else None)
            out.append(TemplateRecord(
                name=name, owner=owner_name,
                action=action.value if action is not None else name.rsplit(".", 1)[-1],
                body=body.value if body is not None else "",
                header=header.value, file=file, line=line,
                header_line=line,
            ))
        return out

    def predicates(self) -> list[PredicateRecord]:
        out = []
        for prop, sig, g, forbids in self.store.query(_PREDICATES).rows:
            file = graph_file(g)
            name = prop.value[len(OBJ):] if prop.value.startswith(OBJ) else prop.value
            fb = tuple(f[len(OBJ):] for f in (forbids.value.split() if forbids is not None else []))
            out.append(PredicateRecord(name, sig.value, fb, file,
                                       statement_line(file, f"p:{name}", "pc:predicate") if file else None))
        return out

    def robots(self) -> list[str]:
        return [c for c in self.subclasses("_robot") if c != "_robot"] if "_robot" in self.classes else []

    def robot(self, name: str) -> RobotInfo:
        if name not in self.robots():
            raise OntologyError(f"unknown robot {name!r}; known robots: {', '.join(self.robots()) or 'none'}")
        manips = []
        for node in self.get_prop(name, "manipulator"):
            f = self._fields(node)
            try:
                cls_node = f["class"][0]
                cls = cls_node.value[len(OBJ):]
                manips.append((scalar(f, "rank", int, 0), ManipulatorInfo(
                    scalar(f, "name", str), cls, scalar(f, "tcp", str, ""), str(self.get_prop(cls, "hand")))))
            except (KeyError, ValueError_, AttributeError) as e:
                raise OntologyError(f"robot {name}: malformed pc:manipulator ({e})") from None
        return RobotInfo(name, str(self.get_prop(name, "urdf")), str(self.get_prop(name, "srdf", default="")),
                         tuple(m for _, m in sorted(manips, key=lambda x: x[0])),
                         tuple(sorted(str(o) for o in self.get_prop(name, "operation", default=[]))))


def derive_footprint(geo: Geometry) -> Footprint:
    """Axis-aligned rectangle around the base link's shapes (for objects without one)."""
    xs: list[float] = []
    ys: list[float] = []
    for s in geo.shapes:
        c = geo.link_pose(s.link) * s.offset
        if s.kind == "box":
            hx, hy = s.size[0] / 2, s.size[1] / 2
            r = c.rotation()
            ex = abs(r[0, 0]) * hx + abs(r[0, 1]) * hy
            ey = abs(r[1, 0]) * hx + abs(r[1, 1]) * hy
        else:
            ex = ey = s.radius
        xs += [c.p[0] - ex, c.p[0] + ex]
        ys += [c.p[1] - ey, c.p[1] + ey]
    if not xs:
        raise WorldError("cannot derive a footprint from no shapes")
    return Footprint("rectangle", size=(max(xs) - min(xs), max(ys) - min(ys)))


def load_kb(extra: Sequence[str | Path] = (), *, use_env: bool = True) -> KnowledgeBase:
    """Load the packaged ontology, ``PRAGMATA_ONTOLOGY_PATH`` folders and ``extra`` folders."""
    return KnowledgeBase(ontology_files(ontology_dirs(extra, use_env=use_env)))
