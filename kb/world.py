"""The world graph: instances of physical classes with poses, and symbolic facts.

Stored in the store's default graph (``w:`` namespace)::

    w:small_bottle a p:small_bottle ; pc:position w:small_bottle.pose ; pc:probability 1.0 .
    w:small_bottle.pose a pc:Pose ; pc:x 0.55 ; pc:y -0.35 ; pc:z 0.75 ; pc:roll 0 ; pc:pitch 0 ; pc:yaw 0 .
    w:small_bottle p:on w:table .          # a binary predicate is a triple
    w:right_arm p:free true .              # a unary predicate has the value true

Poses and joint values are nodes with ``xsd:decimal`` components that the
instance owns (:mod:`kb.worldnodes`): setting a pose rewrites the statements
of ``w:small_bottle.pose`` only. A pose or joint values stated as text
(``pc:position "0.55 -0.35 0.75"``, the form before typed values) are
refused, with the node to write instead (:func:`kb.typedform.world_old_form`).

Failure facts written by grounding are ``pc:Failure`` nodes in their own named
graph (:data:`kb.namespaces.FAILURES_GRAPH`) with why, what was tried and the
geometry they depended on (:mod:`kb.failures`); what worked is in the
experience graph (:mod:`kb.experience`). Saving and loading: :mod:`kb.worldfile`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Iterable

import pyoxigraph as ox

from . import experience, failures, worldnodes
from .errors import WorldError
from .limits import check_pose
from .namespaces import CORE, EXPERIENCE_GRAPH, FAILURES_GRAPH, OBJ, RDF, RESERVED, WORLD, XSD
from .ontology import closest
from .pose import Pose
from .typedform import OldWorldValue, old_forms_read, old_world_error, world_old_form
from .records import ExperienceRecord, FailureFact, FailureRecord
from .worldfile import WorldFiles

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
JOINT = ox.NamedNode(CORE + "joint")
VALUE = ox.NamedNode(CORE + "value")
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
        self.files = WorldFiles(self)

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
            cls = self.kb.names.name(q.object.value) if isinstance(q.object, ox.NamedNode) else None
            if cls is None and isinstance(q.object, ox.NamedNode) and not any(
                    q.object.value.startswith(ns) for ns in RESERVED):
                name = q.subject.value[len(WORLD):]
                err = WorldError(f"instance {name!r} is of class <{q.object.value}>, in a namespace no loaded "
                                 "ontology file declares classes in (load its folder with --ontology)")
                err.instance = name  # type: ignore[attr-defined]
                raise err
            if cls is not None:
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
                if len(sig.types) not in (1, 2) and not (rec.is_failure and len(sig.types) <= failures.MAX_ARGS):
                    raise WorldError(f"predicate {rec.name} has {len(sig.types)} parameters; the world graph "
                                     f"stores predicates of one or two, failure predicates (pc:forbids, "
                                     f"pc:obstacleFor) up to {failures.MAX_ARGS} ({rec.file}:{rec.line})")
                if rec.unless and len(sig.types) != 1:
                    raise WorldError(f"predicate {rec.name} is derived (pc:unless) but has {len(sig.types)} "
                                     f"parameters; a derived predicate has one ({rec.file}:{rec.line})")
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
        names = self.kb.names
        for q in self.kb.store.quads(inst(name), TYPE, None, DEFAULT):
            cls = names.name(_text(q.object))
            if cls is not None:
                return cls
        raise WorldError(f"no instance {name!r} in the world{closest(name, self.instances())}")

    def classes(self) -> dict[str, str]:
        """Every instance with its (most specific, object-namespace) class, in one pass, sorted by name."""
        found: dict[str, str] = {}
        names = self.kb.names
        for q in self.kb.store.quads(None, TYPE, None, DEFAULT):
            if not (isinstance(q.subject, ox.NamedNode) and q.subject.value.startswith(WORLD)):
                continue
            c = names.name(_text(q.object))
            if c is not None:
                found.setdefault(q.subject.value[len(WORLD):], c)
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
        from .validate import check_instance_name  # never the name of another class (kb.validate)
        check_instance_name(self.kb, name, cls)
        if not 0.0 <= probability <= 1.0:
            raise WorldError(f"probability {probability} of {name!r} must be within 0..1")
        node = inst(name)
        quads = [ox.Quad(node, TYPE, ox.NamedNode(self.kb.names.iri(cls)), DEFAULT),
                 ox.Quad(node, PROBABILITY, worldnodes.decimal(float(probability)), DEFAULT)]
        self.kb.store.add(quads)
        if pose is not None:
            self.set_pose(name, pose)
        if joint_values:
            self.set_joint_values(name, joint_values)

    def remove_instance(self, name: str) -> None:
        """Remove an instance, its pose and every world fact that mentions it.

        Failure facts that depended on it stay (expired: what they were derived from is gone).
        """
        self.class_of(name)
        node = inst(name)
        store = self.kb.store
        store.remove(worldnodes.owned(store, node) + list(store.quads(node, None, None, DEFAULT)))
        store.remove(list(store.quads(None, None, node, DEFAULT)))

    def set_pose(self, name: str, pose: Pose) -> None:
        """Set the world pose of an instance (replacing the old one).

        :raises WorldError: if the pose is not finite or out of range (:func:`kb.limits.check_pose`),
            whoever computed it (a scene, grounding's physics, a recovery): the graph is then unchanged.
        """
        try:
            check_pose(pose, f"pose of {name!r}")
        except ValueError as e:
            raise WorldError(str(e)) from None
        self.class_of(name)
        self._set_pose_node(inst(name), POSITION, pose)

    def _set_pose_node(self, subject: ox.NamedNode, pred: ox.NamedNode, pose: Pose, part: str = "pose") -> None:
        """``subject pred <subject>.<part>`` with the pose's components, replacing an earlier one (node or text)."""
        store = self.kb.store
        node = worldnodes.pose_node(subject, part)
        links = list(store.quads(subject, pred, None, DEFAULT))
        old = [q for link in links if isinstance(link.object, (ox.NamedNode, ox.BlankNode))
               for q in store.quads(link.object, None, None, DEFAULT)]
        store.remove([*old, *(q for q in links if q.object != node)])
        store.add([ox.Quad(subject, pred, node, DEFAULT), *worldnodes.pose_quads(node, pose, DEFAULT)])

    def _pose_of(self, subject: ox.NamedNode, pred: ox.NamedNode, what: str) -> Pose | None:
        vals = list(self.kb.store.quads(subject, pred, None, DEFAULT))
        if not vals:
            return None
        try:
            return worldnodes.read_pose_term(self.kb.store, vals[0].object, what, prop=pred.value[len(CORE):])
        except OldWorldValue as e:
            raise old_world_error(what, e) from None
        except ValueError as e:
            raise WorldError(str(e)) from None

    def clear_pose(self, name: str) -> None:
        """Remove the pose of an instance (an object a step consumed stays, without a place)."""
        self.class_of(name)
        store = self.kb.store
        links = list(store.quads(inst(name), POSITION, None, DEFAULT))
        store.remove([*(q for link in links if isinstance(link.object, (ox.NamedNode, ox.BlankNode))
                        for q in store.quads(link.object, None, None, DEFAULT)), *links])

    def pose(self, name: str) -> Pose:
        """The world pose of an instance; :class:`WorldError` if it has none."""
        self.class_of(name)
        pose = self._pose_of(inst(name), POSITION, f"pose of {name!r}")
        if pose is None:
            raise WorldError(f"instance {name!r} has no pose")
        return pose

    def has_pose(self, name: str) -> bool:
        """Whether instance ``name`` has a pose (contents such as ketchup have none)."""
        return any(True for _ in self.kb.store.quads(inst(name), POSITION, None, DEFAULT))

    def probability(self, name: str) -> float:
        """The location probability of an instance (1.0 unless stated)."""
        vals = self.kb.store.objects(inst(name), PROBABILITY)
        return float(vals[0].value) if vals else 1.0

    def set_joint_values(self, name: str, values: dict[str, float]) -> None:
        """Set the joint values of an articulated instance (replacing the old ones): one
        ``pc:JointValue`` node per joint, keyed by the joint (:func:`kb.worldnodes.joint_node`).

        :raises WorldError: for a value that is not finite.
        """
        self.class_of(name)
        node = inst(name)
        store = self.kb.store
        try:
            new = worldnodes.joint_quads(node, JOINTS, {k: float(v) for k, v in values.items()}, DEFAULT)
        except ValueError as e:
            raise WorldError(f"joint values of {name!r}: {e}") from None
        links = list(store.quads(node, JOINTS, None, DEFAULT))
        store.remove([*(q for link in links if isinstance(link.object, (ox.NamedNode, ox.BlankNode))
                        for q in store.quads(link.object, None, None, DEFAULT)), *links])
        store.add(new)

    def joint_values(self, name: str) -> dict[str, float]:
        """The joint values of an instance (empty when none were set).

        :raises WorldError: for a joint value node without a joint or a number.
        """
        store = self.kb.store
        out: dict[str, float] = {}
        for link in store.quads(inst(name), JOINTS, None, DEFAULT):
            o = link.object
            if isinstance(o, ox.Literal):  # the older text form 'name=value ...': refused, but while migrate reads
                if not old_forms_read():
                    raise old_world_error(f"joint values of {name!r}", world_old_form("jointValues", o.value))
                out.update({k: float(v) for k, v in (kv.split("=") for kv in o.value.split())})
                continue
            joint = [q.object for q in store.quads(o, JOINT, None, DEFAULT)]
            value = [q.object for q in store.quads(o, VALUE, None, DEFAULT)]
            if len(joint) != 1 or len(value) != 1:
                raise WorldError(f"joint value {_text(o)} of {name!r} needs one pc:joint and one pc:value")
            try:
                out[_text(joint[0])] = worldnodes.number(value[0], f"joint value {_text(joint[0])} of {name!r}")
            except ValueError as e:
                raise WorldError(str(e)) from None
        return out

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
        """Stand the robot at ``pose`` in this world (instead of its description's ``pc:basePose``):
        ``w:world pc:robotBase w:world.base``, a pose node."""
        self._set_pose_node(WORLD_NODE, ROBOT_BASE, pose, "base")

    def robot_base(self) -> Pose | None:
        """Where this world stands the robot, if it says so (else the description's ``pc:basePose`` holds)."""
        return self._pose_of(WORLD_NODE, ROBOT_BASE, "the world's robot base")

    # facts ------------------------------------------------------------------
    def _fact_quad(self, pred: str, args: tuple[str, ...], graph: ox.NamedNode | ox.DefaultGraph) -> ox.Quad:
        sig = self.signature(pred)
        if len(args) != len(sig.types):
            raise WorldError(f"({pred} {' '.join(args)}): {pred} takes {len(sig.types)} argument(s) "
                             f"({' '.join(sig.types)})")
        if len(args) > 2:
            raise WorldError(f"({pred} {' '.join(args)}): a fact of {len(args)} arguments is a failure fact; "
                             "it is written with add_failure, not into the world graph")
        for a, t in zip(args, sig.types):
            c = self.class_of(a)
            if t != "object" and t in self.kb.classes and not self.kb.is_subclass(c, t):
                raise WorldError(f"({pred} {' '.join(args)}): {a} is a {c}, not a {t}")
        p = ox.NamedNode(OBJ + pred)
        obj = TRUE if len(args) == 1 else inst(args[1])
        return ox.Quad(inst(args[0]), p, obj, graph)

    def assert_fact(self, pred: str, *args: str) -> None:
        """Add the fact ``(pred *args)`` to the world, checking arity and argument classes.

        :raises WorldError: also for a derived predicate (``pc:unless``), which the reasoner computes.
        """
        quad = self._fact_quad(pred, tuple(args), DEFAULT)
        rec = next((r for r in self.kb.predicates() if r.name == pred and r.unless), None)
        if rec is not None:
            raise WorldError(f"({pred} {' '.join(args)}): {pred} is derived by the reasoner (it holds unless "
                             f"pc:{rec.unless} is true, {rec.file}:{rec.line}); the world does not state it")
        self.kb.store.add([quad])

    def retract_fact(self, pred: str, *args: str) -> None:
        """Remove the fact ``(pred *args)`` from the world (absent facts are ignored)."""
        self.kb.store.remove([self._fact_quad(pred, tuple(args), DEFAULT)])

    def holds(self, pred: str, *args: str) -> bool:
        """Whether ``(pred *args)`` holds in the world, or is a failure fact that has not expired."""
        if len(args) in (1, 2):
            q = self._fact_quad(pred, tuple(args), DEFAULT)
            if any(True for _ in self.kb.store.quads(q.subject, q.predicate, q.object, DEFAULT)):
                return True
        else:
            self.signature(pred)
        return (pred, *args) in {f.fact for f in self.failures(expired=False)}

    def facts(self, pred: str | None = None) -> list[Fact]:
        """All facts as tuples, sorted: the world graph's and the failure facts that have not expired."""
        sigs = self.signatures()
        preds = [pred] if pred else list(sigs)
        out: set[Fact] = set()
        for name in preds:
            if len(self.signature(name).types) > 2:
                continue  # only failure facts have more than two arguments
            for q in self.kb.store.quads(None, ox.NamedNode(OBJ + name), None, DEFAULT):
                if not _text(q.subject).startswith(WORLD):
                    continue
                s = _text(q.subject)[len(WORLD):]
                if len(sigs[name].types) == 1:
                    out.add((name, s))
                elif isinstance(q.object, ox.NamedNode) and q.object.value.startswith(WORLD):
                    out.add((name, s, q.object.value[len(WORLD):]))
        out.update(f.fact for f in self.failures(expired=False) if pred is None or f.predicate == pred)
        return sorted(out)

    # failures ---------------------------------------------------------------
    def add_failure(self, record: FailureRecord) -> str:
        """Write a failure fact with its provenance and geometry fingerprint (:mod:`kb.failures`).

        :returns: the IRI of its ``pc:Failure`` node.
        :raises WorldError: for an undeclared predicate, wrong arity or argument classes, or a
            dependency that is not in the world.
        """
        sig = self.signature(record.predicate)
        args = tuple(record.args)
        if len(args) != len(sig.types):
            raise WorldError(f"({record.predicate} {' '.join(args)}): {record.predicate} takes {len(sig.types)} "
                             f"argument(s) ({' '.join(sig.types)})")
        for a, t in zip(args, sig.types):
            c = self.class_of(a)
            if t != "object" and t in self.kb.classes and not self.kb.is_subclass(c, t):
                raise WorldError(f"({record.predicate} {' '.join(args)}): {a} is a {c}, not a {t}")
        try:
            return failures.write_failure(self, record)
        except ValueError as e:
            raise WorldError(str(e)) from None

    def failures(self, *, expired: bool | None = None) -> list[FailureFact]:
        """The failure facts with their provenance, oldest first; only active (``expired=False``) or
        only expired (``expired=True``) ones if asked. Whether one is expired is decided against the
        current world (its fingerprint)."""
        found = failures.read_failures(self)
        return [f for f in found if expired is None or f.expired == expired]

    def refresh_failures(self) -> list[FailureFact]:
        """Write each failure fact's status (active/expired, what changed) into the failure graph."""
        return failures.refresh(self)

    def clear_failures(self) -> None:
        """Remove every failure fact and its provenance."""
        self.kb.store.ox.clear_graph(FAILURES)

    def base_pose(self) -> Pose:
        """Where the robot stands: the world's ``pc:robotBase`` (a scene's ``robot_pose``), else its
        description's ``pc:basePose``, else the origin."""
        override = self.robot_base()
        if override is not None:
            return override
        robot = self.robot()
        return self.kb.robot(robot).base if robot is not None else Pose()

    # experience ---------------------------------------------------------------------
    def record_experience(self, records: Iterable[ExperienceRecord]) -> None:
        """Add what worked to the experience graph, in one batch."""
        experience.write(self, list(records))

    def experience(self, template: str | None = None, cls: str | None = None) -> list[ExperienceRecord]:
        """What worked before (for ``template`` and object class ``cls`` if given), most recent first."""
        return experience.read(self, template, cls)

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

    def quads(self) -> list[ox.Quad]:
        """The world, failure and experience graphs' quads, sorted (what a saved world holds)."""
        store = self.kb.store
        return sorted((q for g in STATE_GRAPHS for q in store.quads(None, None, None, g)), key=str)

    def save(self, path: str | Path) -> Path:
        """Save the world: ``.trig``/``.nq`` keep every graph, ``.ttl`` the world graph only (:mod:`kb.worldfile`).

        Atomic; refused (:class:`WorldError`) if the file changed since this world read it.
        """
        return self.files.save(path)

    def load(self, path: str | Path) -> None:
        """Add the world saved in ``path`` (:mod:`kb.worldfile`); nothing is added on an error."""
        self.files.load(path)

    def expect_file(self, path: str | Path) -> None:
        """Note ``path`` as it is now: a later :meth:`save` to it refuses if another process changed it."""
        self.files.expect(path)
