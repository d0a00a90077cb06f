"""The world graph: instances of physical classes with poses, and symbolic facts.

Stored in the store's default graph (``w:`` namespace)::

    w:small_bottle a p:small_bottle ; pc:position "0.55 -0.35 0.75 0 0 0" ; pc:probability 1.0 .
    w:small_bottle p:on w:table .          # a binary predicate is a triple
    w:right_arm p:free true .              # a unary predicate has the value true

Failure facts written by grounding go to their own named graph
(:data:`kb.namespaces.FAILURES_GRAPH`) together with a ``pc:Failure`` node
saying why and what was tried, so SPARQL can answer "why is this unreachable?".
"""

from __future__ import annotations

import os
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Iterable

import pyoxigraph as ox

from .errors import WorldError, where
from .namespaces import CORE, EXPERIENCE_GRAPH, FAILURES_GRAPH, OBJ, PREFIXES, RDF, WORLD, XSD
from .ontology import closest
from .pose import Pose

if TYPE_CHECKING:
    from .knowledge import KnowledgeBase

NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_-]*$")
TYPE = ox.NamedNode(RDF + "type")
POSITION = ox.NamedNode(CORE + "position")
PROBABILITY = ox.NamedNode(CORE + "probability")
JOINTS = ox.NamedNode(CORE + "jointValues")
ROBOT = ox.NamedNode(CORE + "robot")
OF_ROBOT = ox.NamedNode(CORE + "ofRobot")
ROBOT_BASE = ox.NamedNode(CORE + "robotBase")
TRUE = ox.Literal("true", datatype=ox.NamedNode(XSD + "boolean"))
DEFAULT = ox.DefaultGraph()
FAILURES = ox.NamedNode(FAILURES_GRAPH)
EXPERIENCE = ox.NamedNode(EXPERIENCE_GRAPH)
#: the graphs that make up the robot's belief state (snapshots, saving)
STATE_GRAPHS = (DEFAULT, FAILURES, EXPERIENCE)
WORLD_NODE = ox.NamedNode(WORLD + "world")

Fact = tuple[str, ...]  # ("on", "small_bottle", "table")


@dataclass(frozen=True)
class Signature:
    """A predicate's name and parameter types, from its ``pc:predicate`` declaration."""

    name: str
    types: tuple[str, ...]

    @classmethod
    def parse(cls, text: str) -> "Signature":
        """Parse ``(name ?a - type ?b - type)``; untyped parameters are ``object``."""
        toks = text.replace("(", " ").replace(")", " ").split()
        if not toks:
            raise WorldError(f"empty predicate signature {text!r}")
        name, rest, types = toks[0], toks[1:], []
        i = 0
        pending = 0
        while i < len(rest):
            if rest[i].startswith("?"):
                pending += 1
                i += 1
            elif rest[i] == "-" and i + 1 < len(rest):
                types += [rest[i + 1]] * pending
                pending = 0
                i += 2
            else:
                raise WorldError(f"predicate signature {text!r}: unexpected {rest[i]!r}")
        types += ["object"] * pending
        return cls(name, tuple(types))


@dataclass(frozen=True)
class Snapshot:
    """A saved world state; :meth:`World.restore` puts it back exactly."""

    quads: tuple[ox.Quad, ...]


@dataclass(frozen=True)
class Failure:
    """A failure fact of the failure graph with its provenance."""

    fact: Fact
    reason: str
    tried: str


def _text(t: object) -> str:
    """The lexical value of an IRI, blank node or literal ('' for an RDF-star triple)."""
    return t.value if isinstance(t, (ox.NamedNode, ox.BlankNode, ox.Literal)) else ""


def inst(name: str) -> ox.NamedNode:
    """The IRI of world instance ``name``."""
    return ox.NamedNode(WORLD + name)


class World:
    """The robot's belief state: what is where, and which facts hold."""

    def __init__(self, kb: "KnowledgeBase") -> None:
        self.kb = kb
        self._sigs: dict[str, Signature] | None = None

    def reset_caches(self) -> None:
        """Forget what was read from the ontology (predicate signatures)."""
        self._sigs = None

    def check(self) -> None:
        """Every instance must be of a known class.

        :raises WorldError: naming the instance and the closest class name.
        """
        for q in self.kb.store.quads(None, TYPE, None, DEFAULT):
            if not (isinstance(q.subject, ox.NamedNode) and q.subject.value.startswith(WORLD)):
                continue
            if isinstance(q.object, ox.NamedNode) and q.object.value.startswith(OBJ):
                cls = q.object.value[len(OBJ):]
                if cls not in self.kb.classes:
                    name = q.subject.value[len(WORLD):]
                    err = WorldError(f"instance {name!r} is of unknown class {cls!r}{closest(cls, self.kb.classes)}")
                    err.instance = name  # type: ignore[attr-defined]
                    raise err

    # predicates -----------------------------------------------------------
    def signatures(self) -> dict[str, Signature]:
        """Every declared predicate's signature, by name (read once from the ontology)."""
        if self._sigs is None:
            sigs = {}
            for rec in self.kb.predicates():
                sig = Signature.parse(rec.signature)
                if len(sig.types) not in (1, 2):
                    raise WorldError(f"predicate {rec.name} has {len(sig.types)} parameters; the world graph "
                                     f"stores predicates of one or two ({rec.file}:{rec.line})")
                sigs[rec.name] = sig
            self._sigs = sigs
        return self._sigs

    def signature(self, pred: str) -> Signature:
        """The signature of ``pred``; :class:`WorldError` with the closest name if undeclared."""
        sigs = self.signatures()
        if pred not in sigs:
            raise WorldError(f"unknown predicate {pred!r}{closest(pred, sigs)}; declared: {', '.join(sorted(sigs))}")
        return sigs[pred]

    # instances ------------------------------------------------------------
    def has(self, name: str) -> bool:
        """Whether the world has an instance ``name``."""
        return any(True for _ in self.kb.store.quads(inst(name), TYPE, None, DEFAULT))

    def class_of(self, name: str) -> str:
        """The class of instance ``name``; :class:`WorldError` with the closest name if absent."""
        for q in self.kb.store.quads(inst(name), TYPE, None, DEFAULT):
            if _text(q.object).startswith(OBJ):
                return _text(q.object)[len(OBJ):]
        raise WorldError(f"no instance {name!r} in the world{closest(name, self.instances())}")

    def classes(self) -> dict[str, str]:
        """Every instance with its (most specific, object-namespace) class, in one pass, sorted by name."""
        found: dict[str, str] = {}
        for q in self.kb.store.quads(None, TYPE, None, DEFAULT):
            if not (isinstance(q.subject, ox.NamedNode) and q.subject.value.startswith(WORLD)):
                continue
            c = _text(q.object)
            if c.startswith(OBJ):
                found.setdefault(q.subject.value[len(WORLD):], c[len(OBJ):])
        return dict(sorted(found.items()))

    def instances(self, cls: str | None = None) -> list[str]:
        """Instances in the world, of ``cls`` or any subclass of it, sorted by name."""
        wanted = set(self.kb.subclasses(cls)) if cls else None
        return [name for name, c in self.classes().items() if wanted is None or c in wanted]

    def add_instance(self, name: str, cls: str, *, pose: Pose | None = None, probability: float = 1.0,
                     joint_values: dict[str, float] | None = None) -> None:
        """Add an instance of a physical (or any known) class, optionally with pose and joint values.

        :raises WorldError: for a bad or taken name or a probability outside 0..1.
        :raises OntologyError: for an unknown class.
        """
        if not NAME.match(name):
            raise WorldError(f"instance name {name!r} must start with a letter and use letters, digits, _ or -")
        if self.has(name):
            raise WorldError(f"instance {name!r} already exists (a {self.class_of(name)})")
        self.kb.require_class(cls)
        if not 0.0 <= probability <= 1.0:
            raise WorldError(f"probability {probability} of {name!r} must be within 0..1")
        node = inst(name)
        quads = [ox.Quad(node, TYPE, ox.NamedNode(OBJ + cls), DEFAULT),
                 ox.Quad(node, PROBABILITY, ox.Literal(repr(float(probability)), datatype=ox.NamedNode(XSD + "double")),
                         DEFAULT)]
        self.kb.store.add(quads)
        if pose is not None:
            self.set_pose(name, pose)
        if joint_values:
            self.set_joint_values(name, joint_values)

    def remove_instance(self, name: str) -> None:
        """Remove an instance, its pose and every fact that mentions it."""
        self.class_of(name)
        node = inst(name)
        store = self.kb.store
        store.remove(list(store.quads(node, None, None, None)))
        store.remove(list(store.quads(None, None, node, None)))

    def _set(self, name: str, pred: ox.NamedNode, value: ox.Literal) -> None:
        self.class_of(name)
        node = inst(name)
        store = self.kb.store
        store.remove(list(store.quads(node, pred, None, DEFAULT)))
        store.add([ox.Quad(node, pred, value, DEFAULT)])

    def set_pose(self, name: str, pose: Pose) -> None:
        """Set the world pose of an instance (replacing the old one)."""
        self._set(name, POSITION, ox.Literal(pose.lexical()))

    def pose(self, name: str) -> Pose:
        """The world pose of an instance; :class:`WorldError` if it has none."""
        self.class_of(name)
        vals = self.kb.store.objects(inst(name), POSITION)
        if not vals:
            raise WorldError(f"instance {name!r} has no pose")
        return Pose.parse(vals[0].value)

    def has_pose(self, name: str) -> bool:
        """Whether instance ``name`` has a pose (contents such as ketchup have none)."""
        return bool(self.kb.store.objects(inst(name), POSITION))

    def probability(self, name: str) -> float:
        """The location probability of an instance (1.0 unless stated)."""
        vals = self.kb.store.objects(inst(name), PROBABILITY)
        return float(vals[0].value) if vals else 1.0

    def set_joint_values(self, name: str, values: dict[str, float]) -> None:
        """Set the joint values of an articulated instance (replacing the old ones)."""
        self._set(name, JOINTS, ox.Literal(" ".join(f"{k}={v:.6g}" for k, v in sorted(values.items()))))

    def joint_values(self, name: str) -> dict[str, float]:
        """The joint values of an instance (empty when none were set)."""
        vals = self.kb.store.objects(inst(name), JOINTS)
        if not vals:
            return {}
        return {k: float(v) for k, v in (kv.split("=") for kv in vals[0].value.split())}

    # robot ------------------------------------------------------------------
    def set_robot(self, robot: str) -> list[str]:
        """Put ``robot`` into the world: one ``_manipulator`` instance per arm, each free."""
        info = self.kb.robot(robot)
        store = self.kb.store
        store.remove(list(store.quads(WORLD_NODE, ROBOT, None, DEFAULT)))
        store.add([ox.Quad(WORLD_NODE, ROBOT, ox.Literal(robot), DEFAULT)])
        names = []
        for m in info.manipulators:
            if not self.has(m.name):
                self.add_instance(m.name, m.cls)
                store.add([ox.Quad(inst(m.name), OF_ROBOT, ox.Literal(robot), DEFAULT)])
                self.assert_fact("free", m.name)
            names.append(m.name)
        return names

    def robot(self) -> str | None:
        """The robot class acting in this world, if one was set."""
        vals = self.kb.store.objects(WORLD_NODE, ROBOT)
        return vals[0].value if vals else None

    def set_robot_base(self, pose: Pose) -> None:
        """Stand the robot at ``pose`` in this world (instead of its description's ``pc:basePose``)."""
        store = self.kb.store
        store.remove(list(store.quads(WORLD_NODE, ROBOT_BASE, None, DEFAULT)))
        store.add([ox.Quad(WORLD_NODE, ROBOT_BASE, ox.Literal(pose.lexical()), DEFAULT)])

    def robot_base(self) -> Pose | None:
        """Where this world stands the robot, if it says so (else the description's ``pc:basePose`` holds)."""
        vals = self.kb.store.objects(WORLD_NODE, ROBOT_BASE)
        return Pose.parse(vals[0].value) if vals else None

    # facts ------------------------------------------------------------------
    def _fact_quad(self, pred: str, args: tuple[str, ...], graph: ox.NamedNode | ox.DefaultGraph) -> ox.Quad:
        sig = self.signature(pred)
        if len(args) != len(sig.types):
            raise WorldError(f"({pred} {' '.join(args)}): {pred} takes {len(sig.types)} argument(s) "
                             f"({' '.join(sig.types)})")
        for a, t in zip(args, sig.types):
            c = self.class_of(a)
            if t != "object" and t in self.kb.classes and not self.kb.is_subclass(c, t):
                raise WorldError(f"({pred} {' '.join(args)}): {a} is a {c}, not a {t}")
        p = ox.NamedNode(OBJ + pred)
        obj = TRUE if len(args) == 1 else inst(args[1])
        return ox.Quad(inst(args[0]), p, obj, graph)

    def assert_fact(self, pred: str, *args: str) -> None:
        """Add the fact ``(pred *args)`` to the world, checking arity and argument classes."""
        self.kb.store.add([self._fact_quad(pred, tuple(args), DEFAULT)])

    def retract_fact(self, pred: str, *args: str) -> None:
        """Remove the fact ``(pred *args)`` from the world (absent facts are ignored)."""
        self.kb.store.remove([self._fact_quad(pred, tuple(args), DEFAULT)])

    def holds(self, pred: str, *args: str) -> bool:
        """Whether ``(pred *args)`` holds in the world or the failure graph."""
        q = self._fact_quad(pred, tuple(args), DEFAULT)
        return any(True for _ in self.kb.store.quads(q.subject, q.predicate, q.object, None))

    def facts(self, pred: str | None = None) -> list[Fact]:
        """All facts (world and failure graphs) as tuples, sorted."""
        sigs = self.signatures()
        preds = [pred] if pred else list(sigs)
        out: set[Fact] = set()
        for name in preds:
            self.signature(name)
            for q in self.kb.store.quads(None, ox.NamedNode(OBJ + name), None, None):
                if not _text(q.subject).startswith(WORLD):
                    continue
                s = _text(q.subject)[len(WORLD):]
                if len(sigs[name].types) == 1:
                    out.add((name, s))
                elif isinstance(q.object, ox.NamedNode) and q.object.value.startswith(WORLD):
                    out.add((name, s, q.object.value[len(WORLD):]))
        return sorted(out)

    # failures ---------------------------------------------------------------
    def add_failure(self, pred: str, *args: str, reason: str, tried: str = "") -> None:
        """Write a failure fact into the failure graph with why and what was tried."""
        fact = self._fact_quad(pred, tuple(args), FAILURES)
        store = self.kb.store
        n = sum(1 for _ in store.quads(None, TYPE, ox.NamedNode(CORE + "Failure"), FAILURES)) + 1
        node = ox.NamedNode(f"{WORLD}failure_{n}")
        lit = ox.Literal
        store.add([fact,
                   ox.Quad(node, TYPE, ox.NamedNode(CORE + "Failure"), FAILURES),
                   ox.Quad(node, ox.NamedNode(CORE + "fact"), lit(f"({pred} {' '.join(args)})"), FAILURES),
                   ox.Quad(node, ox.NamedNode(CORE + "subject"), fact.subject, FAILURES),
                   ox.Quad(node, ox.NamedNode(CORE + "object"), fact.object, FAILURES),
                   ox.Quad(node, ox.NamedNode(CORE + "reason"), lit(reason), FAILURES),
                   ox.Quad(node, ox.NamedNode(CORE + "tried"), lit(tried), FAILURES)])

    def failures(self) -> list[Failure]:
        """The failure facts with why and what was tried, in the order they were written."""
        res = self.kb.query(f"""SELECT ?fact ?reason ?tried WHERE {{ GRAPH <{FAILURES_GRAPH}> {{
            ?f a pc:Failure ; pc:fact ?fact ; pc:reason ?reason ; pc:tried ?tried }} }} ORDER BY ?f""")
        out = []
        for fact, reason, tried in res.rows:
            out.append(Failure(tuple(fact.value.strip("()").split()), reason.value, tried.value))
        return out

    def clear_failures(self) -> None:
        """Retract every failure fact (the geometry changed)."""
        self.kb.store.ox.clear_graph(FAILURES)

    # snapshots and files ----------------------------------------------------------
    def snapshot(self) -> Snapshot:
        """The world, failure and experience graphs as they are now (cheap to keep, exact to restore)."""
        store = self.kb.store
        return Snapshot(tuple(q for g in STATE_GRAPHS for q in store.quads(None, None, None, g)))

    def restore(self, snap: Snapshot) -> None:
        """Put the world, failure and experience graphs back to ``snap`` exactly."""
        ox_store = self.kb.store.ox
        for g in STATE_GRAPHS:
            ox_store.clear_graph(g)
        ox_store.extend(snap.quads)

    def triples(self) -> list[ox.Triple]:
        """The world, failure and experience graphs as triples (for saving)."""
        store = self.kb.store
        quads = [q for g in STATE_GRAPHS for q in store.quads(None, None, None, g)]
        return sorted({ox.Triple(q.subject, q.predicate, q.object) for q in quads}, key=str)

    def save(self, path: str | Path) -> Path:
        """Write the world as Turtle atomically: a temp file in the same folder, then rename.

        If anything fails, the temp file is removed and an existing file at
        ``path`` is left exactly as it was.

        :raises WorldError: naming the file when it cannot be written.
        """
        target = Path(path)
        data = ox.serialize(self.triples(), format=ox.RdfFormat.TURTLE,
                            prefixes={k: v for k, v in PREFIXES.items() if k in ("pc", "p", "w", "xsd")})
        header = b"# pragmata world graph (failure facts are described by pc:Failure nodes)\n"
        folder = target.parent if str(target.parent) else Path(".")
        try:
            fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
        except OSError as e:
            raise WorldError(f"cannot write the world to {where(target)}: {e.strerror or e}") from None
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(header + (data or b""))
                f.flush()
                os.fsync(f.fileno())
            os.chmod(tmp, _file_mode(target))
            os.replace(tmp, target)
        except OSError as e:
            Path(tmp).unlink(missing_ok=True)
            raise WorldError(f"cannot write the world to {where(target)} (nothing was changed): "
                             f"{e.strerror or e}") from None
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        return target

    def load(self, path: str | Path) -> None:
        """Add the world saved in a Turtle file by :meth:`save`.

        :raises WorldError: naming the file (and line) if it cannot be read or parsed,
            or names an unknown class.
        """
        p = Path(path)
        try:
            data = p.read_bytes()
        except OSError as e:
            raise WorldError(f"cannot read world file {where(p)}: {e.strerror or e}") from None
        try:
            triples = [ox.Triple(q.subject, q.predicate, q.object) for q in ox.parse(data, format=ox.RdfFormat.TURTLE)]
        except SyntaxError as e:
            raise WorldError(f"{where(p, e.lineno if isinstance(e.lineno, int) else None)}: "
                             f"world file does not parse: {e.msg}") from None
        snap = self.snapshot()
        self.load_triples(triples)
        try:
            self.check()
        except WorldError as e:
            self.restore(snap)
            raise WorldError(f"{where(p)}: {e}") from None

    def load_triples(self, triples: Iterable[ox.Triple]) -> None:
        """Add saved world triples; failure facts and their nodes go back to the failure graph, experience to its own."""
        triples = list(triples)
        failure_nodes = {t.subject for t in triples if t.predicate == TYPE and _text(t.object) == CORE + "Failure"}
        experience = {t.subject for t in triples if t.predicate == TYPE and _text(t.object) == CORE + "Experience"}
        fail_facts = set()
        for t in triples:
            if t.subject in failure_nodes and t.predicate.value == CORE + "fact":
                pred, *args = _text(t.object).strip("()").split()
                obj = TRUE if len(args) == 1 else inst(args[1])
                fail_facts.add(ox.Triple(inst(args[0]), ox.NamedNode(OBJ + pred), obj))
        def graph(t: ox.Triple) -> ox.NamedNode | ox.DefaultGraph:
            if t.subject in failure_nodes or t in fail_facts:
                return FAILURES
            return EXPERIENCE if t.subject in experience else DEFAULT

        quads = [ox.Quad(t.subject, t.predicate, t.object, graph(t)) for t in triples]
        self.kb.store.add(quads)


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
