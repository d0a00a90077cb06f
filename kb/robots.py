"""Robot descriptions: what the ontology says about a robot, as a plain frozen dataclass.

A robot is a subclass of ``p:_robot`` described in Turtle only::

    p:panda a owl:Class ; rdfs:subClassOf p:_robot ;
        pc:urdf "package://example-robot-data/robots/panda_description/urdf/panda.urdf" ;
        pc:srdf "package://example-robot-data/robots/panda_description/srdf/panda.srdf" ;
        pc:basePose "0 0 0.75" ;
        pc:manipulator [ a pc:Manipulator ; pc:name "arm" ; pc:class p:panda_arm ; pc:rank 0 ;
            pc:root "panda_link0" ; pc:tip "panda_hand" ; pc:tcp "0 0 0.1034" ;
            pc:gripperJoint "panda_finger_joint1 0.04 0" , "panda_finger_joint2 0.04 0" ;
            pc:fingerLink "panda_leftfinger" , "panda_rightfinger" ;
            pc:home "0 -0.785 0 -2.356 0 1.571 0.785" ] .

File names are relative to the Turtle file that states them, or
``package://<package>/<path>`` (ROS style). A package is looked up in the
folders of ``ROS_PACKAGE_PATH``, in the ``share`` folders that cmeel wheels
(such as PyPI's ``example-robot-data``) install into site-packages, and as a
top-level Python package's folder (``package://grounding/robots/justin.urdf``);
the lookup reads directories only and never imports anything.

This module only reads: it checks the form of each statement (numbers,
names present) and records the file and line of every statement
(:class:`Where`), so that grounding, which checks the description against the
URDF, can name the Turtle line of an unknown link or an out-of-limit home.
"""

from __future__ import annotations

import importlib.util
import os
import site
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable

from .errors import OntologyError
from .locate import statement_line, subject_line, text_line
from .ontology import closest
from .pose import Pose
from .props import ValueError_, scalar

if TYPE_CHECKING:
    from .knowledge import KnowledgeBase

__all__ = ["ArmDescription", "GripperJoint", "RobotDescription", "Where", "read_robot", "resolve_file"]

PACKAGE = "package://"


@dataclass(frozen=True)
class Where:
    """A statement's place: Turtle file and 1-based line (either may be unknown)."""

    file: Path | None
    line: int | None

    def error(self, message: str) -> OntologyError:
        """An :class:`OntologyError` located here."""
        return OntologyError(message, path=self.file, line=self.line)


@dataclass(frozen=True)
class GripperJoint:
    """One gripper joint with its value when the hand is open and when it is closed."""

    name: str
    open: float
    closed: float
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
    :param shoulder: where the arm is mounted in the world (for assigning arms to objects), or ``None``.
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
class RobotDescription:
    """A robot as the ontology describes it.

    :param name: the robot class.
    :param urdf: the URDF file, resolved (it may not exist: grounding checks).
    :param srdf: the SRDF file, resolved, or ``None`` if none is stated.
    :param base: world pose of the URDF's root link.
    :param arms: the manipulators in rank order.
    :param fixed_joints: joints of no manipulator held at a value (others: 0).
    :param operations: operation names the robot provides.
    :param at: where the robot class is described.
    :param lines: where its statements are (``"urdf"``, ``"srdf"``, ``"basePose"``, ...).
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


def _arm(kb: "KnowledgeBase", node: Any, lines: _Lines) -> ArmDescription:
    f = kb.fields(node)
    name = scalar(f, "name", str)
    start = lines.arm(name)
    here: dict[str, Where] = {"name": Where(lines.file, start)}
    for key in ("class", "root", "tip", "tcp", "home", "gripperJoint", "fingerLink", "shoulder"):
        here[key] = lines.after(start, f"pc:{key}")

    def fail(key: str, message: str) -> OntologyError:
        return here.get(key, here["name"]).error(f"robot {lines.subject[2:]}, manipulator {name}: {message}")

    try:
        cls_node = f["class"][0]
        cls = kb.names.local(cls_node.value)
    except (KeyError, IndexError, AttributeError):
        raise fail("name", "missing pc:class (its manipulator class)") from None
    if cls not in kb.classes:
        raise fail("class", f"unknown manipulator class {cls!r}{closest(cls, kb.classes)}")
    hand = kb.get_prop(cls, "hand", default=None)
    if hand is None:
        raise fail("class", f"manipulator class {cls} states no pc:hand (its hand type)")
    for key in ("root", "tip", "home"):
        if key not in f:
            raise fail("name", f"missing pc:{key}")
    try:
        tcp = Pose.parse(str(f["tcp"][0])) if "tcp" in f else Pose()
    except ValueError as e:
        raise fail("tcp", f"pc:tcp: {e}") from None
    grippers = []
    for text in sorted(str(v) for v in f.get("gripperJoint", [])):
        parts = text.split()
        at = lines.after(start, f'"{parts[0]} ' if parts else "pc:gripperJoint")
        if len(parts) != 3:
            raise at.error(f"robot {lines.subject[2:]}, manipulator {name}: pc:gripperJoint {text!r} must be "
                           "'<joint> <open value> <closed value>'")
        try:
            grippers.append(GripperJoint(parts[0], float(parts[1]), float(parts[2]), at))
        except ValueError:
            raise at.error(f"robot {lines.subject[2:]}, manipulator {name}: pc:gripperJoint {text!r}: "
                           "open and closed values must be numbers") from None
    if not grippers:
        raise fail("name", "no pc:gripperJoint (the hand's joints with open and closed values)")
    fingers = tuple(sorted(str(v) for v in f.get("fingerLink", [])))
    if len(fingers) < 2:
        raise fail("fingerLink" if fingers else "name", "needs two or more pc:fingerLink (links that touch what "
                   "the hand holds)")
    try:
        home = _floats(f["home"][0], "pc:home")
        shoulder = _floats(f["shoulder"][0], "pc:shoulder") if "shoulder" in f else None
        rank = scalar(f, "rank", int, 0)
    except ValueError_ as e:
        key = "shoulder" if "shoulder" in str(e) else "home"
        raise fail(key, str(e)) from None
    if shoulder is not None and len(shoulder) != 3:
        raise fail("shoulder", f"pc:shoulder needs 3 numbers, has {len(shoulder)}")
    return ArmDescription(name, cls, str(hand), rank, str(f["root"][0]), str(f["tip"][0]), tcp, tuple(grippers),
                          fingers, home, shoulder, tuple(here.items()))  # type: ignore[arg-type]


def read_robot(kb: "KnowledgeBase", name: str) -> RobotDescription:
    """The description of robot class ``name``.

    :raises OntologyError: for an unknown robot or a malformed statement (file and line).
    """
    robots = kb.robots()
    if name not in robots:
        raise OntologyError(f"unknown robot {name!r}{closest(name, robots)}; "
                            f"known robots: {', '.join(robots) or 'none'}")
    info = kb.classes[name]
    lines = _Lines(info.file, f"p:{name}")
    here = Where(info.file, info.line)
    urdf_text = kb.get_prop(name, "urdf", default=None)
    if urdf_text is None:
        raise here.error(f"robot {name}: no pc:urdf (its URDF file)")
    srdf_text = kb.get_prop(name, "srdf", default=None)
    urdf = resolve_file(str(urdf_text), info.file)
    srdf = None if srdf_text is None else resolve_file(str(srdf_text), info.file)
    try:
        base = Pose.parse(str(kb.get_prop(name, "basePose", default="0 0 0")))
    except ValueError as e:
        raise lines.robot("pc:basePose").error(f"robot {name}: pc:basePose: {e}") from None
    fixed = []
    for text in sorted(str(v) for v in kb.get_prop(name, "fixedJoint", default=[])):
        parts = text.split()
        try:
            if len(parts) != 2:
                raise ValueError
            fixed.append((parts[0], float(parts[1])))
        except ValueError:
            raise lines.after(lines.start, f'"{text}"').error(
                f"robot {name}: pc:fixedJoint {text!r} must be '<joint> <value>'") from None
    arms: list[ArmDescription] = []
    for node in kb.get_prop(name, "manipulator", default=[]):
        try:
            arms.append(_arm(kb, node, lines))
        except ValueError_ as e:
            raise lines.robot("pc:manipulator").error(f"robot {name}: malformed pc:manipulator ({e})") from None
    arms.sort(key=lambda a: (a.rank, a.name))
    _unique(name, (a.name for a in arms), lines.robot("pc:manipulator"))
    where_of = {k: lines.robot(f"pc:{k}") for k in ("urdf", "srdf", "basePose", "fixedJoint", "manipulator")}
    return RobotDescription(name, urdf, srdf, base, tuple(arms), tuple(fixed),
                            tuple(sorted(str(o) for o in kb.get_prop(name, "operation", default=[]))),
                            here, tuple(where_of.items()))


def _unique(robot: str, names: Iterable[str], at: Where) -> None:
    seen: set[str] = set()
    for n in names:
        if n in seen:
            raise at.error(f"robot {robot}: two manipulators are called {n!r}")
        seen.add(n)
