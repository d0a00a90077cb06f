"""Robot descriptions: what the ontology says about a robot, as a plain frozen dataclass.

A robot is a subclass of ``p:_robot`` described in Turtle only::

    p:panda a owl:Class ; rdfs:subClassOf p:_robot ;
        pc:urdf "package://example-robot-data/robots/panda_description/urdf/panda.urdf" ;
        pc:srdf "package://example-robot-data/robots/panda_description/srdf/panda.srdf" ;
        pc:basePose [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.75 ] ;
        pc:manipulator [ a pc:Manipulator ; pc:name "arm" ; pc:class p:panda_arm ; pc:rank 0 ;
            pc:root "panda_link0" ; pc:tip "panda_hand" ; pc:tcp [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.1034 ] ;
            pc:gripperJoint [ a pc:GripperJoint ; pc:joint "panda_finger_joint1" ; pc:open 0.04 ; pc:closed 0.0 ] ;
            pc:fingerLink "panda_leftfinger" , "panda_rightfinger" ;
            pc:home [ a pc:JointValue ; pc:joint "panda_joint1" ; pc:value 0.0 ] ,
                    [ a pc:JointValue ; pc:joint "panda_joint2" ; pc:value -0.785 ] , ... ] .

Values are typed (docs/typed-knowledge.md, :mod:`kb.typedform`): poses are ``pc:Pose``
nodes, a home configuration is one ``pc:JointValue`` per joint keyed by the joint's
name (ordered here by the URDF chain, root to tip), a gripper joint a ``pc:GripperJoint``.

File names are relative to the Turtle file that states them, or
``package://<package>/<path>`` (ROS style). A package is looked up in the
folders of ``ROS_PACKAGE_PATH``, in the ``share`` folders that cmeel wheels
(such as PyPI's ``example-robot-data``) install into site-packages, and as a
top-level Python package's folder (``package://grounding/robots/justin.urdf``);
the lookup reads directories only and never imports anything.

This module only reads: it checks the form of each statement (numbers,
names present, a manipulator class whose ``pc:hand`` is a hand type, operations
that robots provide) and records the file and line of every statement
(:class:`Where`), so that grounding, which checks the description against the
URDF (:mod:`grounding.robots.check`), can name the Turtle line of an unknown
link or an out-of-limit home. Every problem is a :class:`~kb.errors.RobotError`
with a ``kind``. What the URDF holds is not stated again: where each arm is
mounted (its shoulder) is derived from the URDF (:mod:`kb.urdf`); the
operations are stated once for every robot on ``p:_robot``.
"""

from __future__ import annotations

import difflib
import importlib.util
import os
import site
import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable

from .errors import RobotError
from .locate import statement_line, subject_line, text_line
from .ontology import closest
from .pose import Pose
from .props import Components, ValueError_, components, pose_value, scalar
from .urdf import MOVABLE, read_urdf, shoulder

if TYPE_CHECKING:
    from .knowledge import KnowledgeBase

__all__ = ["ArmDescription", "GripperJoint", "MobileBase", "MountedHand", "RobotDescription", "Where", "read_robot",
           "resolve_file"]

PACKAGE = "package://"


@dataclass(frozen=True)
class Where:
    """A statement's place: Turtle file and 1-based line (either may be unknown)."""

    file: Path | None
    line: int | None

    def error(self, message: str, kind: str = "malformed", robot: str = "") -> RobotError:
        """A :class:`~kb.errors.RobotError` of ``kind`` located here."""
        return RobotError(message, kind=kind, robot=robot, path=self.file, line=self.line)


@dataclass(frozen=True)
class GripperJoint:
    """One gripper joint with its value when the hand is open and when it is closed.

    ``None`` (the statement names the joint only): the joint's limit in the URDF, the one at which the
    fingers stand wider apart being the open value (:mod:`grounding.robots.measure`).
    """

    name: str
    open: float | None
    closed: float | None
    at: Where


@dataclass(frozen=True)
class ArmDescription:
    """One manipulator: its joint chain (``root`` to ``tip`` link), tool frame, hand and home.

    :param name: manipulator instance name (``right_arm``, ``arm``).
    :param cls: its manipulator class (keys grasp sets through the class's ``pc:hand``).
    :param hand: the hand type of that class (``two_finger``).
    :param root: link the chain starts at (not moved by the chain).
    :param tip: link the chain ends at; the hand hangs below it.
    :param tcp: the tool frame in the ``tip`` link's frame (``+z`` approach, ``+y`` opening).
    :param gripper: the gripper joints with their open and closed values.
    :param finger_links: the links that must touch a grasped object.
    :param home: a parking configuration of the chain's joints, root to tip.
    :param shoulder: where the arm is mounted in the robot's base frame (for assigning arms to objects):
        the frame of the chain's first movable joint, derived from the URDF (:func:`kb.urdf.shoulder`);
        ``None`` if the URDF cannot be read (the checks of grounding then say why).
    :param lines: where each of these was stated (``"root"``, ``"tip"``, ``"home"``, ...).
    """

    name: str
    cls: str
    hand: str
    rank: int
    root: str
    tip: str
    tcp: Pose
    gripper: tuple[GripperJoint, ...]
    finger_links: tuple[str, ...]
    home: tuple[float, ...]
    shoulder: tuple[float, float, float] | None
    lines: tuple[tuple[str, Where], ...] = field(default=(), repr=False)

    def at(self, what: str) -> Where:
        """Where ``what`` (``root``, ``tip``, ``tcp``, ``home``, ``gripperJoint``, ...) was stated."""
        return dict(self.lines).get(what, dict(self.lines).get("name", Where(None, None)))


@dataclass(frozen=True)
class MountedHand:
    """A hand from its own URDF mounted on an arm link (``pc:mountedHand``; composed by :mod:`kb.compose`).

    :param urdf: the hand's URDF file, resolved.
    :param srdf: its SRDF (disabled collision pairs), or ``None``.
    :param root: the hand's first link in its URDF: it and everything below it are mounted.
    :param link: the arm link it is mounted on.
    :param pose: the hand root's pose in that link's frame.
    """

    urdf: Path
    srdf: Path | None
    root: str
    link: str
    pose: Pose
    at: Where


@dataclass(frozen=True)
class MobileBase:
    """A base that moves on the floor (``pc:mobileBase``): planar x, y and yaw joints added at the URDF's root.

    :param bounds: the floor rectangle the base origin may reach, ``(xmin, ymin, xmax, ymax)`` (metres).
    :param speed: the largest linear (m/s) and angular (rad/s) speed: the added joints' velocity limits.
    :param at: where the statement is.
    """

    bounds: tuple[float, float, float, float]
    speed: tuple[float, float]
    at: Where


@dataclass(frozen=True)
class RobotDescription:
    """A robot as the ontology describes it.

    :param name: the robot class.
    :param urdf: the URDF file, resolved (it may not exist: grounding checks).
    :param srdf: the SRDF file, resolved, or ``None`` if none is stated.
    :param base: world pose of the URDF's root link.
    :param arms: the manipulators in rank order.
    :param fixed_joints: joints of no manipulator held at a value (others: 0).
    :param operations: operation names the robot provides: those stated once for every robot on
        ``p:_robot``, or the robot's own ``pc:operation`` list, which may name only those.
    :param at: where the robot class is described.
    :param lines: where its statements are (``"urdf"``, ``"srdf"``, ``"basePose"``, ...).
    :param mounts: hands from other URDFs mounted on the arm (``urdf`` is then the arm's alone).
    :param mobile: how the base moves (``pc:mobileBase``), or ``None`` for a base that stands still.
    """

    name: str
    urdf: Path
    srdf: Path | None
    base: Pose
    arms: tuple[ArmDescription, ...]
    fixed_joints: tuple[tuple[str, float], ...]
    operations: tuple[str, ...]
    at: Where
    lines: tuple[tuple[str, Where], ...] = field(default=(), repr=False)
    mounts: tuple[MountedHand, ...] = ()
    mobile: MobileBase | None = None

    @property
    def manipulators(self) -> tuple[ArmDescription, ...]:
        """The manipulators in rank order (the name the world graph uses)."""
        return self.arms

    def where(self, what: str) -> Where:
        """Where statement ``what`` of the robot class was made (the class line if unknown)."""
        return dict(self.lines).get(what, self.at)

    def arm(self, name: str) -> ArmDescription:
        for a in self.arms:
            if a.name == name:
                return a
        raise KeyError(name)


# --- files -----------------------------------------------------------------------
def _package_roots() -> list[Path]:
    roots = [Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    dirs = list(sys.path)
    try:
        dirs += site.getsitepackages()
    except AttributeError:  # some virtualenv builds lack it
        pass
    for d in dirs:
        share = Path(d or ".") / "cmeel.prefix" / "share"
        if share.is_dir():
            roots.append(share)
    return roots


def _package_dir(package: str) -> Path | None:
    for root in _package_roots():
        if (root / package).is_dir():
            return root / package
    if package.isidentifier():
        spec = importlib.util.find_spec(package)  # top-level: finds, does not import
        if spec is not None and spec.submodule_search_locations:
            return Path(next(iter(spec.submodule_search_locations)))
    return None


def resolve_file(text: str, relative_to: Path | None) -> Path:
    """The file named by ``text``: ``package://pkg/path``, absolute, or relative to ``relative_to``'s folder.

    An unknown package gives the text as it is (a path that does not exist).
    """
    if text.startswith(PACKAGE):
        package, _, rest = text[len(PACKAGE):].partition("/")
        root = _package_dir(package)
        return Path(text) if root is None else root / rest
    p = Path(text).expanduser()
    if p.is_absolute() or relative_to is None:
        return p
    return (relative_to.parent / p).resolve()


# --- reading ---------------------------------------------------------------------
def _floats(text: Any, what: str) -> tuple[float, ...]:
    try:
        return tuple(float(v) for v in str(text).replace(",", " ").split())
    except ValueError:
        raise ValueError_(f"{what} {text!r} is not a list of numbers") from None


def _pose(kb: "KnowledgeBase", value: Any, what: str) -> Pose:
    """A pose stated as a ``pc:Pose`` node (a :class:`~kb.props.Components` or the node itself)."""
    if isinstance(value, Components):
        return pose_value(value, what)
    found = components(kb.store, value)
    return pose_value(found if found is not None else value, what)


def _typed_numbers(kb: "KnowledgeBase", value: Any, kind: str, what: str) -> tuple[float, ...]:
    """The components of a ``pc:Bounds`` or ``pc:Speed`` node as numbers (old text: split)."""
    from .props import VALUE_NODES

    found = value if isinstance(value, Components) else components(kb.store, value)
    if found is None:
        if not isinstance(value, str):
            raise ValueError_(f"{what} takes a pc:{kind}")
        return _floats(value, what)
    if found.kind != kind:
        raise ValueError_(f"{what} takes a pc:{kind}, not a pc:{found.kind}")
    return found.numbers(VALUE_NODES[kind], what)


def _joint_value(kb: "KnowledgeBase", node: Any, what: str, names: tuple[str, ...]) -> tuple[str, ...]:
    """A ``pc:JointValue`` or ``pc:GripperJoint`` node's joint name and the values ``names`` it states, as
    text parts (old text form: its words), so both forms are checked by one reader."""
    if isinstance(node, str):
        return tuple(node.split())
    f = kb.fields(node)
    joint = f.get("joint", [])
    if len(joint) != 1 or not isinstance(joint[0], str):
        raise ValueError_(f"{what} needs one pc:joint (the URDF joint's name as text)")
    out = [joint[0]]
    for n in names:
        if n in f:
            v = f[n][0]
            if isinstance(v, (bool, str)) or not isinstance(v, (int, float)):
                raise ValueError_(f"{what}: pc:{n} {v!r} is not a number")
            out.append(repr(float(v)))
    return tuple(out)


def chain_joints(urdf: Path, root: str, tip: str, mounts: tuple[str, ...] = ()) -> tuple[str, ...] | None:
    """The movable joints of the chain ``root`` to ``tip`` in ``urdf``, root to tip (a home's joints);
    ``None`` if the URDF cannot be read or holds no such chain. With a hand mounted from another URDF, the
    arm's part of the chain ends at the link the hand is mounted on."""
    try:
        tree = read_urdf(urdf)
    except (OSError, ET.ParseError, ValueError):
        return None
    if tip not in tree.links:
        tip = next((m for m in mounts if m in tree.links), tip)
    path = tree.path(root, tip)
    if path is None:
        return None
    return tuple(j.get("name", "") for j in path if j.get("type") in MOVABLE)


class _HomeJoints(ValueError_):
    """A home whose joints are not the chain's (kind ``home_joints``)."""


def _home(kb: "KnowledgeBase", values: list[Any], chain: tuple[str, ...] | None) -> tuple[float, ...]:
    """A home configuration in chain order: one ``pc:JointValue`` per joint (old text: by position)."""
    if len(values) == 1 and isinstance(values[0], str):
        return _floats(values[0], "pc:home")
    stated: dict[str, float] = {}
    for node in values:
        parts = _joint_value(kb, node, "pc:home", ("value",))
        if len(parts) != 2:
            raise ValueError_(f"pc:home: a pc:JointValue needs pc:joint and pc:value (joint {parts[0]!r})")
        if parts[0] in stated:
            raise ValueError_(f"pc:home states joint {parts[0]!r} twice")
        stated[parts[0]] = float(parts[1])
    if chain is None:  # the URDF cannot be read: grounding's checks say why
        return tuple(stated[k] for k in sorted(stated))
    stray = [j for j in stated if j not in chain]
    missing = [j for j in chain if j not in stated]
    if stray or missing:
        raise _HomeJoints(f"pc:home must give one pc:JointValue for each joint of the chain ({', '.join(chain)})"
                          + (f"; not in the chain: {', '.join(stray)}" if stray else "")
                          + (f"; missing: {', '.join(missing)}" if missing else ""))
    return tuple(stated[j] for j in chain)


class _Lines:
    """Lines of the statements of one robot block (see :mod:`kb.locate`)."""

    def __init__(self, file: Path | None, subject: str) -> None:
        self.file = file
        self.subject = subject
        self.start = subject_line(file, subject) if file else None

    def robot(self, predicate: str) -> Where:
        if self.file is None:
            return Where(None, None)
        return Where(self.file, statement_line(self.file, self.subject, predicate))

    def arm(self, name: str) -> int | None:
        if self.file is None:
            return None
        return text_line(self.file, f'pc:name "{name}"', self.start or 0) or self.start

    def after(self, line: int | None, needle: str) -> Where:
        if self.file is None:
            return Where(None, None)
        return Where(self.file, text_line(self.file, needle, line or 0) or line)


def _arm(kb: "KnowledgeBase", node: Any, lines: _Lines, urdf: Path, fixed: tuple[tuple[str, float], ...],
         mounts: tuple[str, ...] = ()) -> ArmDescription:
    f = kb.fields(node)
    name = scalar(f, "name", str)
    start = lines.arm(name)
    here: dict[str, Where] = {"name": Where(lines.file, start)}
    for key in ("class", "root", "tip", "tcp", "home", "gripperJoint", "fingerLink", "shoulder"):
        here[key] = lines.after(start, f"pc:{key}")
    robot = lines.subject[2:]

    def fail(key: str, message: str, kind: str = "malformed") -> RobotError:
        return here.get(key, here["name"]).error(f"robot {robot}, manipulator {name}: {message}", kind, robot)

    try:
        cls_node = f["class"][0]
        cls = kb.names.local(cls_node.value)
    except (KeyError, IndexError, AttributeError):
        raise fail("name", "missing pc:class (its manipulator class)", "missing_statement") from None
    if cls not in kb.classes:
        raise fail("class", f"unknown manipulator class {cls!r}{closest(cls, kb.classes)}", "unknown_class")
    hand = kb.get_prop(cls, "hand", default=None)
    if hand is None:
        raise fail("class", f"manipulator class {cls} states no pc:hand (its hand type)", "missing_statement")
    _hand_type(kb, cls, str(hand), robot, name)
    for key in ("root", "tip", "home"):
        if key not in f:
            raise fail("name", f"missing pc:{key}", "missing_statement")
    try:
        tcp = _pose(kb, f["tcp"][0], "pc:tcp") if "tcp" in f else Pose()
    except ValueError as e:
        raise fail("tcp", str(e)) from None
    grippers = []
    try:
        stated = sorted(_joint_value(kb, v, "pc:gripperJoint", ("open", "closed")) for v in f.get("gripperJoint", []))
    except ValueError_ as e:
        raise fail("gripperJoint", str(e)) from None
    for parts in stated:
        text = " ".join(parts)
        needle = (f'"{parts[0]}"' if len(parts) == 1 or not isinstance(f["gripperJoint"][0], str)
                  else f'"{parts[0]} ') if parts else "pc:gripperJoint"
        at = lines.after(start, needle)
        if len(parts) not in (1, 3):
            raise at.error(f"robot {robot}, manipulator {name}: pc:gripperJoint of {parts[0]!r} states pc:open "
                           "or pc:closed alone: give both, or neither (open and closed at its limits)",
                           "malformed", robot)
        if len(parts) == 1:
            grippers.append(GripperJoint(parts[0], None, None, at))
            continue
        try:
            grippers.append(GripperJoint(parts[0], float(parts[1]), float(parts[2]), at))
        except ValueError:
            raise at.error(f"robot {robot}, manipulator {name}: pc:gripperJoint {text!r}: "
                           "open and closed values must be numbers", "malformed", robot) from None
    if not grippers:
        raise fail("name", "no pc:gripperJoint (the hand's joints with open and closed values)", "no_gripper_joint")
    fingers = tuple(sorted(str(v) for v in f.get("fingerLink", [])))
    if len(fingers) < 2:
        raise fail("fingerLink" if fingers else "name", "needs two or more pc:fingerLink (links that touch what "
                   "the hand holds)", "finger_links")
    if "shoulder" in f:
        raise fail("shoulder", "pc:shoulder is not stated: where an arm is mounted is derived from the URDF "
                   "(the frame of its chain's first movable joint); remove the statement", "derived")
    root, tip = str(f["root"][0]), str(f["tip"][0])
    try:
        home = _home(kb, f["home"], chain_joints(urdf, root, tip, mounts))
        rank = scalar(f, "rank", int, 0)
    except _HomeJoints as e:
        raise fail("home", str(e), "home_joints") from None
    except ValueError_ as e:
        raise fail("home", str(e)) from None
    return ArmDescription(name, cls, str(hand), rank, root, tip, tcp, tuple(grippers), fingers, home,
                          _shoulder(urdf, root, tip, fixed, mounts), tuple(here.items()))  # type: ignore[arg-type]


def read_robot(kb: "KnowledgeBase", name: str) -> RobotDescription:
    """The description of robot class ``name``.

    :raises RobotError: for an unknown robot or a malformed statement (file and line; an OntologyError).
    """
    robots = kb.robots()
    if name not in robots:
        raise RobotError(f"unknown robot {name!r}{closest(name, robots)}; "
                         f"known robots: {', '.join(robots) or 'none'}", kind="unknown_robot", robot=name)
    info = kb.classes[name]
    lines = _Lines(info.file, f"p:{name}")
    here = Where(info.file, info.line)
    urdf_text = kb.get_prop(name, "urdf", default=None)
    if urdf_text is None:
        raise here.error(f"robot {name}: no pc:urdf (its URDF file)", "missing_statement", name)
    srdf_text = kb.get_prop(name, "srdf", default=None)
    urdf = resolve_file(str(urdf_text), info.file)
    srdf = None if srdf_text is None else resolve_file(str(srdf_text), info.file)
    try:
        stated_base = kb.get_prop(name, "basePose", default=None)
        base = Pose() if stated_base is None else _pose(kb, stated_base, "pc:basePose")
    except ValueError as e:
        raise lines.robot("pc:basePose").error(f"robot {name}: {e}", "malformed", name) from None
    fixed = []
    for node in kb.get_prop(name, "fixedJoint", default=[]):
        try:
            parts = _joint_value(kb, node, "pc:fixedJoint", ("value",))
            if len(parts) != 2:
                raise ValueError
            fixed.append((parts[0], float(parts[1])))
        except ValueError:
            text = node if isinstance(node, str) else "pc:fixedJoint"
            raise lines.after(lines.start, f'"{text}"' if isinstance(node, str) else text).error(
                f"robot {name}: pc:fixedJoint needs a pc:JointValue with pc:joint and pc:value", "malformed",
                name) from None
    fixed.sort()
    where_of = {k: lines.robot(f"pc:{k}") for k in ("urdf", "srdf", "basePose", "fixedJoint", "manipulator",
                                                    "operation", "mountedHand", "mobileBase")}
    mounts = tuple(_mount(kb, node, name, info.file, where_of["mountedHand"])
                   for node in kb.get_prop(name, "mountedHand", default=[]))
    arms: list[ArmDescription] = []
    for node in kb.get_prop(name, "manipulator", default=[]):
        try:
            arms.append(_arm(kb, node, lines, urdf, tuple(fixed), tuple(m.link for m in mounts)))
        except ValueError_ as e:
            raise lines.robot("pc:manipulator").error(f"robot {name}: malformed pc:manipulator ({e})", "malformed",
                                                      name) from None
    arms.sort(key=lambda a: (a.rank, a.name))
    _unique(name, (a.name for a in arms), lines.robot("pc:manipulator"))
    operations = tuple(sorted(str(o) for o in kb.get_prop(name, "operation", default=[])))
    known = sorted(str(o) for o in kb.get_prop("_robot", "operation", default=[])) if "_robot" in kb.classes else []
    for op in operations:
        if op not in known:
            raise where_of["operation"].error(f"robot {name}: pc:operation {op!r} is no operation of a robot"
                                              f"{closest(op, known)}; operations: {', '.join(known)}",
                                              "unknown_operation", name)
    mobiles = [_mobile(kb, node, name, where_of["mobileBase"]) for node in kb.get_prop(name, "mobileBase", default=[])]
    if len(mobiles) > 1:
        raise where_of["mobileBase"].error(f"robot {name}: more than one pc:mobileBase", "malformed", name)
    if mobiles and any(a.name == MOBILE_BASE for a in arms):
        raise where_of["mobileBase"].error(f"robot {name}: a manipulator is called {MOBILE_BASE!r}, the name of "
                                           "its mobile base", "malformed", name)
    return RobotDescription(name, urdf, srdf, base, tuple(arms), tuple(fixed), operations, here,
                            tuple(where_of.items()), tuple(sorted(mounts, key=lambda m: m.root)),
                            mobiles[0] if mobiles else None)


#: the name a mobile base's joints go by, like a manipulator's (its paths are executed and traced as one)
MOBILE_BASE = "base"


def _mobile(kb: "KnowledgeBase", node: Any, robot: str, at: Where) -> MobileBase:
    f = kb.fields(node)
    try:
        bounds = _typed_numbers(kb, f["baseBounds"][0], "Bounds", "pc:baseBounds") if "baseBounds" in f else ()
        speed = _typed_numbers(kb, f["baseSpeed"][0], "Speed", "pc:baseSpeed") if "baseSpeed" in f else (0.5, 1.0)
    except ValueError_ as e:
        raise at.error(f"robot {robot}: pc:mobileBase: {e}", "malformed", robot) from None
    if len(bounds) != 4:
        raise at.error(f"robot {robot}: pc:mobileBase needs pc:baseBounds [ a pc:Bounds ; pc:xmin ... ; pc:ymin ... ; "
                       "pc:xmax ... ; pc:ymax ... ] (metres)",
                       "missing_statement" if not bounds else "malformed", robot)
    if len(speed) != 2:
        raise at.error(f"robot {robot}: pc:baseSpeed must be [ a pc:Speed ; pc:linear <m/s> ; pc:angular <rad/s> ]",
                       "malformed", robot)
    x0, y0, x1, y1 = bounds
    if not (x0 < x1 and y0 < y1):
        raise at.error(f"robot {robot}: pc:baseBounds ({x0:g}, {y0:g}, {x1:g}, {y1:g}) must have xmin < xmax and "
                       "ymin < ymax", "malformed", robot)
    if min(speed) <= 0:
        raise at.error(f"robot {robot}: pc:baseSpeed ({speed[0]:g}, {speed[1]:g}) must be two speeds above 0",
                       "malformed", robot)
    return MobileBase((x0, y0, x1, y1), (speed[0], speed[1]), at)


def _mount(kb: "KnowledgeBase", node: Any, robot: str, file: Path | None, at: Where) -> MountedHand:
    f = kb.fields(node)
    for key in ("urdf", "root", "mountLink"):
        if key not in f:
            raise at.error(f"robot {robot}: pc:mountedHand needs pc:{key} (the hand's URDF, its first link, and "
                           "the arm link it is mounted on; pc:srdf and pc:mountPose are optional)",
                           "missing_statement", robot)
    try:
        pose = _pose(kb, f["mountPose"][0], "pc:mountPose") if "mountPose" in f else Pose()
    except ValueError as e:
        raise at.error(f"robot {robot}: pc:mountedHand {e}", "malformed", robot) from None
    srdf = resolve_file(str(f["srdf"][0]), file) if "srdf" in f else None
    return MountedHand(resolve_file(str(f["urdf"][0]), file), srdf, str(f["root"][0]), str(f["mountLink"][0]),
                       pose, at)


def _unique(robot: str, names: Iterable[str], at: Where) -> None:
    seen: set[str] = set()
    for n in names:
        if n in seen:
            raise at.error(f"robot {robot}: two manipulators are called {n!r}", "malformed", robot)
        seen.add(n)


def _hand_type(kb: "KnowledgeBase", cls: str, hand: str, robot: str, arm: str) -> None:
    """Refuse a manipulator class whose ``pc:hand`` is no hand type (a subclass of ``p:_hand``), at that line,
    with the nearest known hand types: a misspelt hand would otherwise fail much later, once per grasp set."""
    if "_hand" in kb.classes and hand in kb.classes and kb.is_subclass(hand, "_hand") and hand != "_hand":
        return
    known = sorted(h for h in kb.subclasses("_hand") if h != "_hand") if "_hand" in kb.classes else []
    near = difflib.get_close_matches(hand, known, n=3, cutoff=0.5)
    hint = f" (did you mean {' or '.join(repr(n) for n in near)}?)" if near else ""
    info = kb.classes[cls]
    line = statement_line(info.file, f"p:{cls}", "pc:hand") if info.file else None
    raise RobotError(f"robot {robot}, manipulator {arm}: manipulator class {cls} has pc:hand {hand!r}, which is no "
                     f"hand type{hint}; known hand types: {', '.join(known) or 'none'}",
                     kind="unknown_hand", robot=robot, path=info.file, line=line or info.line)


def _shoulder(urdf: Path, root: str, tip: str, fixed: tuple[tuple[str, float], ...], mounts: tuple[str, ...]
              ) -> tuple[float, float, float] | None:
    """Where the chain is mounted, from the URDF (:func:`kb.urdf.shoulder`); ``None`` if the URDF is unreadable.

    With a hand from another URDF (``pc:mountedHand``) the tip is in the hand's URDF: the arm's part of the
    chain then ends at the link the hand is mounted on, and the shoulder is on that part."""
    try:
        tree = read_urdf(urdf)
        if tip not in tree.links:
            tip = next((m for m in mounts if m in tree.links), tip)
        return shoulder(tree, root, tip, dict(fixed))
    except (OSError, ET.ParseError, ValueError):
        return None
