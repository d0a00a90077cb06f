"""A robot's hand measured from its URDF by forward kinematics: opening range, closed gap, finger depth, tool frame.

This reads the robot files the ontology names, like :mod:`kb.meshes` reads an
object's meshes, so that the kb derives a hand type's geometry from the URDF
that states it (:meth:`kb.KnowledgeBase.hand_spec`, ``pc:measuredOn``) rather
than repeating it in Turtle; grounding and lint use it through
:mod:`grounding.robots.measure`.

The hand is what the robot's Turtle says of a manipulator (:class:`kb.robots.ArmDescription`):
its gripper joints (``pc:gripperJoint``), finger links (``pc:fingerLink``) and tool
frame (``pc:tcp`` in the ``pc:tip`` link). :func:`measure_hand` reads the URDF's
XML, moves the gripper joints from their closed to their open values (joints
that ``<mimic>`` a gripper joint and move a finger link follow it), and measures
in the tool frame (``+z`` approach, ``+y`` opening):

* **opening** and **closed gap**: the gap between the finger pads (the innermost
  collision geometry of the fingers on either side of the tool frame, along
  ``y``) at the open and at the closed values; a hand whose fingers stop apart
  has a closed gap above 0 (slightly below 0: the pads' boxes overlap);
* the **gap curve**: the gap at :data:`SAMPLES` evenly spaced fractions of the
  way from closed to open, so a revolute-jaw hand's opening is a function of
  its joint values, inverted numerically (:meth:`HandMeasure.joints_for`);
* **finger depth**: from the fingertips back to the palm (the hand links no
  gripper joint moves), along ``z``; **tcp inset**: how far the fingertips
  reach beyond the tool frame; **finger width**: the pads' extent along ``x``;
* whether the tool frame lies **between the pads** (inside their ``x``/``z``
  extent and between their faces, at the open values).

Collision geometry counts (boxes, cylinders, spheres by their extreme points,
meshes by their vertices): that is what touches an object in physics.

Cost (measured on this machine kind): ``import`` adds nothing beyond numpy and
:mod:`kb.pose` (rotations come from :class:`kb.pose.Pose`, which the kb has
loaded already; ``scipy.spatial.transform`` costs 0.57 s to import and
``trimesh`` 1.45 s on a loaded machine, too much for ``lint`` and ``show``).
STL meshes are read with numpy (binary and ASCII); any other mesh format is
handed to trimesh, imported then. Importing this module takes 0.04 s; a first
measurement 35 ms (justin, primitives) to 100 ms (the PR2, meshes read and 65
gap samples); a repeated one ≈ 0.1 ms: it is cached by the URDF file's
modification time and size and the hand's statements.
"""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import urdf
from .errors import HandError
from .pose import Pose, quat_from_axis_angle
from .urdf import MOVABLE, child_attr, joint_limits, joint_origin
from .robots import ArmDescription, RobotDescription, Where, resolve_file

__all__ = ["HandMeasure", "MOVABLE", "SAMPLES", "measure_hand", "unsupported", "urdf_of"]

SAMPLES = 65
"""Points of the gap curve, closed to open (linear interpolation between them is far below a millimetre)."""
PAD_BAND = 0.002
"""Geometry within this distance (m) of a finger's innermost face belongs to its pad."""
TOLERANCE = 1e-4
"""Slack (m) in "the tool frame lies between the pads"."""


@dataclass(frozen=True)
class HandMeasure:
    """What forward kinematics says about one manipulator's hand (metres, in its tool frame).

    :param robot: robot class.
    :param arm: manipulator name.
    :param joints: every joint the hand drives: the stated gripper joints, then their mimic followers.
    :param open_values: their values with the hand open.
    :param closed_values: their values with the hand closed.
    :param opening: gap between the pads at the open values.
    :param closed_gap: gap between the pads at the closed values (0: they touch).
    :param finger_depth: from the fingertips back to the palm along the approach axis.
    :param tcp_inset: how far the fingertips reach beyond the tool frame.
    :param finger_width: the pads' extent across the closing plane (``x``).
    :param pad_centre: the point midway between the pads at the open values.
    :param tcp_between: whether the tool frame lies between the pads (their ``x``/``z`` extent, between their faces).
    :param curve: ``(fraction, gap)`` from closed (0) to open (1); joint values at fraction ``t`` are
        ``closed + t * (open - closed)``.
    """

    robot: str
    arm: str
    joints: tuple[str, ...]
    open_values: tuple[float, ...]
    closed_values: tuple[float, ...]
    opening: float
    closed_gap: float
    finger_depth: float
    tcp_inset: float
    finger_width: float
    pad_centre: tuple[float, float, float]
    tcp_between: bool
    curve: tuple[tuple[float, float], ...]

    @property
    def stroke(self) -> float:
        """How much the gap changes from closed to open."""
        return self.opening - self.closed_gap

    def fraction_for(self, gap: float) -> float:
        """The fraction of the way from closed to open at which the pads stand ``gap`` apart (clipped)."""
        t, g = np.array([c[0] for c in self.curve]), np.array([c[1] for c in self.curve])
        return float(np.interp(gap, g, t))  # the curve rises (checked when measured)

    def joints_for(self, gap: float) -> tuple[float, ...]:
        """Values of :attr:`joints` that put the pads ``gap`` apart (clipped to the closed gap .. opening)."""
        t = self.fraction_for(gap)
        return tuple(c + t * (o - c) for o, c in zip(self.open_values, self.closed_values))

    def gap_of(self, values: tuple[float, ...] | list[float]) -> float:
        """The gap that values of :attr:`joints` (or of their first ``len(values)``) stand for."""
        fr = [(v - c) / (o - c) for v, o, c in zip(values, self.open_values, self.closed_values) if o != c]
        t = min(max(float(np.mean(fr)), 0.0), 1.0) if fr else 0.0
        return float(np.interp(t, [c[0] for c in self.curve], [c[1] for c in self.curve]))


# --- the URDF tree (kb.urdf's, with the file it came from and a cache of joint origins) ----------------------
def _floats(text: str | None, default: str) -> list[float]:
    return [float(v) for v in (text or default).split()]


class Tree(urdf.Tree):
    """A URDF's links and joints (:class:`kb.urdf.Tree`) read from ``file``, with poses as 4x4 matrices."""

    def __init__(self, root: ET.Element, file: Path) -> None:
        super().__init__(root)
        self.file = file
        self._origins: dict[str, np.ndarray] = {}

    def chain(self, top: str, link: str) -> list[ET.Element]:
        """Joints from ``top`` down to ``link`` (``link`` in ``top``'s subtree; else none)."""
        return self.path(top, link) or []

    def pose(self, top: str, link: str, values: dict[str, float]) -> np.ndarray:
        """Pose (4x4 matrix) of ``link`` in ``top``'s frame with joint values by name (others 0)."""
        m = np.eye(4)
        for j in self.chain(top, link):
            name = j.get("name", "")
            if name not in self._origins:
                self._origins[name] = joint_origin(j).matrix()
            m = m @ self._origins[name]
            v = values.get(name, 0.0)
            if v != 0.0 and j.get("type") in MOVABLE:
                m = m @ _motion(j, v)
        return m


def _motion(j: ET.Element, v: float) -> np.ndarray:
    axis = np.asarray(_floats(child_attr(j, "axis", "xyz") or None, "1 0 0"))
    if j.get("type") == "prismatic":
        m = np.eye(4)
        m[:3, 3] = axis / np.linalg.norm(axis) * v
        return m
    return Pose((0.0, 0.0, 0.0), quat_from_axis_angle(tuple(axis), v)).matrix()


@functools.lru_cache(maxsize=16)
def _tree(path: str, digest: str) -> Tree:
    del digest  # part of the cache key only
    return Tree(ET.fromstring(Path(path).read_bytes()), Path(path))


def _digest(path: Path) -> str:
    st = path.stat()
    return f"{st.st_mtime_ns}-{st.st_size}"


# --- geometry ---------------------------------------------------------------------------------
_CORNERS = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])


def _round_points(radius: float, half_length: float | None) -> np.ndarray:
    ang = np.linspace(0.0, 2 * math.pi, 24, endpoint=False)
    ring = np.stack([np.cos(ang), np.sin(ang), np.zeros_like(ang)], axis=1) * radius
    if half_length is not None:  # cylinder along z
        return np.vstack([ring + [0, 0, -half_length], ring + [0, 0, half_length]])
    return np.vstack([ring, ring[:, [0, 2, 1]], ring[:, [2, 0, 1]]])  # sphere: three great circles


@functools.lru_cache(maxsize=64)
def _mesh_vertices(path: str, digest: str) -> np.ndarray:
    del digest
    data = Path(path).read_bytes()
    if path.lower().endswith(".stl"):
        if data[:5].lower() == b"solid" and b"facet" in data[:512]:
            words = data.decode("ascii", "replace").split()
            idx = [i for i, w in enumerate(words) if w == "vertex"]
            return np.array([[float(words[i + 1]), float(words[i + 2]), float(words[i + 3])] for i in idx])
        count = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
        rec = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
        tri = np.frombuffer(data, dtype=rec, count=count, offset=84)
        return np.unique(tri["v"].reshape(-1, 3).astype(float), axis=0)
    import trimesh  # other formats only: heavy to import

    mesh = trimesh.load(path, force="mesh")
    return np.asarray(mesh.vertices, dtype=float)  # type: ignore[attr-defined]


def _link_points(tree: Tree, link: str) -> np.ndarray:
    """Collision geometry of ``link`` as points in the link's frame (empty if it has none)."""
    pts = []
    for col in tree.links[link].findall("collision"):
        geo = col.find("geometry")
        if geo is None or len(geo) == 0:
            continue
        g = geo[0]
        if g.tag == "box":
            local = _CORNERS * np.asarray(_floats(g.get("size"), "0 0 0"))
        elif g.tag == "cylinder":
            local = _round_points(float(g.get("radius", "0")), float(g.get("length", "0")) / 2)
        elif g.tag == "sphere":
            local = _round_points(float(g.get("radius", "0")), None)
        elif g.tag == "mesh":
            file = resolve_file(g.get("filename", ""), tree.file)
            if not file.is_file():
                continue
            local = _mesh_vertices(str(file), _digest(file)) * np.asarray(_floats(g.get("scale"), "1 1 1"))
        else:
            continue
        m = joint_origin(col).matrix()  # a collision element's <origin>, read as a joint's
        pts.append(local @ m[:3, :3].T + m[:3, 3])
    return np.vstack(pts) if pts else np.zeros((0, 3))


def _in_frame(points: np.ndarray, m: np.ndarray) -> np.ndarray:
    return points @ m[:3, :3].T + m[:3, 3]


# --- the hand's joints --------------------------------------------------------------------------
def _label(desc: RobotDescription, arm: ArmDescription) -> str:
    return f"robot {desc.name}, manipulator {arm.name}"


def unsupported(desc: RobotDescription, arm: ArmDescription, at: Where, what: str) -> HandError:
    """The error for a hand pragmata cannot drive, saying what is supported (``kind`` ``no_movable_gripper_joint``)."""
    return HandError(
        f"{_label(desc, arm)}: {what}. Supported: a hand whose fingers are moved by prismatic, revolute or "
        "continuous joints of the URDF below the pc:tip link, named by pc:gripperJoint (joints that <mimic> "
        "one of them follow it); a hand without movable joints cannot open or close",
        kind="no_movable_gripper_joint", subject=f"{desc.name}.{arm.name}", path=at.file, line=at.line)


def gripper_joints(desc: RobotDescription, arm: ArmDescription, tree: Tree) -> list[ET.Element]:
    """The URDF joints of ``arm``'s stated gripper joints, checked: present, movable, below the tip link.

    :raises HandError: ``kind`` ``unknown_gripper_joint``, ``no_movable_gripper_joint`` or
        ``gripper_joint_not_in_hand``, at the statement's Turtle line.
    """
    hand = set(tree.subtree(arm.tip))
    out = []
    for g in arm.gripper:
        j = tree.joints.get(g.name)
        if j is None:
            raise HandError(f"{_label(desc, arm)}: gripper joint {g.name!r} does not exist in {tree.file.name}",
                            kind="unknown_gripper_joint", subject=g.name, path=g.at.file, line=g.at.line)
        if j.get("type") not in MOVABLE:
            raise unsupported(desc, arm, g.at, f"gripper joint {g.name!r} is a {j.get('type')} joint")
        if child_attr(j, "child", "link") not in hand:
            raise HandError(f"{_label(desc, arm)}: gripper joint {g.name!r} is not below the tip link {arm.tip!r}",
                            kind="gripper_joint_not_in_hand", subject=g.name, path=g.at.file, line=g.at.line)
        out.append(j)
    return out


def _followers(tree: Tree, arm: ArmDescription, stated: set[str]) -> list[tuple[str, str, float, float]]:
    """Joints that mimic a hand joint and move a finger link: ``(joint, leader, multiplier, offset)``."""
    moving = {j.get("name", "") for f in arm.finger_links if f in tree.links for j in tree.chain(arm.tip, f)}
    out: list[tuple[str, str, float, float]] = []
    known = set(stated)
    grew = True
    while grew:  # followers of followers too
        grew = False
        for name in sorted(moving - known):
            mim = tree.joints[name].find("mimic")
            if mim is not None and mim.get("joint") in known and tree.joints[name].get("type") in MOVABLE:
                out.append((name, mim.get("joint", ""), float(mim.get("multiplier", "1")),
                            float(mim.get("offset", "0"))))
                known.add(name)
                grew = True
    return out


# --- measuring -------------------------------------------------------------------------------------
def urdf_of(desc: RobotDescription) -> Path:
    """The URDF a robot's kinematics are read from (the composed one for an arm with a mounted hand)."""
    from .compose import composed

    return composed(desc).urdf


def measure_hand(desc: RobotDescription, arm: str | None = None) -> HandMeasure:
    """Measure manipulator ``arm``'s hand (default: the first) from the robot's URDF (cached).

    :raises HandError: for a gripper joint that is missing or not movable, a finger link without collision
        geometry, or fingers that do not stand on both sides of the tool frame (Turtle file and line).
    :raises OntologyError: for a URDF that cannot be read.
    """
    a = desc.arms[0] if arm is None else desc.arm(arm)
    urdf = urdf_of(desc)
    if not urdf.is_file():
        hint = " (is its package installed?)" if str(urdf).startswith("package:") else ""
        raise desc.where("urdf").error(f"robot {desc.name}: URDF file {urdf} not found{hint}")
    return _measure(desc, a, str(urdf), _digest(urdf))


@functools.lru_cache(maxsize=32)
def _measure(desc: RobotDescription, arm: ArmDescription, path: str, digest: str) -> HandMeasure:
    try:
        tree = _tree(path, digest)
    except ET.ParseError as e:
        raise desc.where("urdf").error(f"robot {desc.name}: {path} is not a readable URDF ({e})") from None
    if arm.tip not in tree.links:
        raise arm.at("tip").error(f"{_label(desc, arm)}: {tree.file.name} has no link {arm.tip!r}")
    for f in arm.finger_links:
        if f not in tree.links or f not in tree.subtree(arm.tip):
            raise arm.at("fingerLink").error(f"{_label(desc, arm)}: finger link {f!r} is not a link below the tip "
                                             f"link {arm.tip!r} in {tree.file.name}")
    stated = gripper_joints(desc, arm, tree)
    tcp_inv = arm.tcp.inv().matrix()
    clouds = {}
    for f in arm.finger_links:
        pts = _link_points(tree, f)
        if len(pts) == 0:
            raise HandError(f"{_label(desc, arm)}: finger link {f!r} has no collision geometry in "
                            f"{tree.file.name}, so its pads cannot be measured",
                            kind="finger_without_geometry", subject=f, path=arm.at("fingerLink").file,
                            line=arm.at("fingerLink").line)
        clouds[f] = pts
    follow = _followers(tree, arm, {g.name for g in arm.gripper})

    def gap(values: dict[str, float]) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        for name, leader, mult, off in follow:
            values[name] = mult * values[leader] + off
        placed = {f: _in_frame(pts, tcp_inv @ tree.pose(arm.tip, f, values)) for f, pts in clouds.items()}
        centres = {f: float(p[:, 1].mean()) for f, p in placed.items()}
        mid = float(np.mean(list(centres.values())))
        plus = [p for f, p in placed.items() if centres[f] >= mid]
        minus = [p for f, p in placed.items() if centres[f] < mid]
        if not plus or not minus:
            raise HandError(f"{_label(desc, arm)}: the finger links {', '.join(arm.finger_links)} do not stand on "
                            "two sides of the tool frame's y axis (its opening direction)", kind="fingers_one_side",
                            subject=arm.name, path=arm.at("fingerLink").file, line=arm.at("fingerLink").line)
        p, m = np.vstack(plus), np.vstack(minus)
        return float(p[:, 1].min() - m[:, 1].max()), p, m, np.vstack([p, m])

    opens, closeds = _values(desc, arm, stated, gap)
    names = tuple(g.name for g in arm.gripper)
    curve = []
    for t in np.linspace(0.0, 1.0, SAMPLES):
        curve.append((float(t), round(gap({n: c + t * (o - c) for n, o, c in zip(names, opens, closeds)})[0], 7)))
    gaps = [g for _, g in curve]
    if any(b < a - 1e-6 for a, b in zip(gaps, gaps[1:])):
        raise HandError(f"{_label(desc, arm)}: the gap between the finger pads does not grow steadily from the "
                        f"closed to the open values ({gaps[0] * 1000:.1f} .. {gaps[-1] * 1000:.1f} mm); a parallel "
                        "hand's opening must be a monotonic function of its joints", kind="gap_not_monotonic",
                        subject=arm.name, path=arm.at("gripperJoint").file, line=arm.at("gripperJoint").line)
    if gaps[-1] <= gaps[0] + 1e-6:
        raise HandError(f"{_label(desc, arm)}: the finger pads do not move apart along the tool frame's y axis "
                        f"from the closed to the open values (the gap stays {gaps[0] * 1000:.1f} mm): pc:tcp's +y "
                        "must be the opening direction, and the open and closed values must differ",
                        kind="gap_constant", subject=arm.name, path=arm.at("gripperJoint").file,
                        line=arm.at("gripperJoint").line)
    g_open, plus, minus, both = gap(dict(zip(names, opens)))
    pad_p = plus[plus[:, 1] <= plus[:, 1].min() + PAD_BAND]
    pad_m = minus[minus[:, 1] >= minus[:, 1].max() - PAD_BAND]
    x_lo, x_hi = max(pad_p[:, 0].min(), pad_m[:, 0].min()), min(pad_p[:, 0].max(), pad_m[:, 0].max())
    z_lo, z_hi = max(pad_p[:, 2].min(), pad_m[:, 2].min()), min(pad_p[:, 2].max(), pad_m[:, 2].max())
    y_lo, y_hi = float(minus[:, 1].max()), float(plus[:, 1].min())
    tip = float(both[:, 2].max())
    palm_pts = _palm_points(tree, arm, {j.get("name", "") for j in stated} | {f[0] for f in follow}, tcp_inv)
    palm = float(palm_pts[:, 2].max()) if len(palm_pts) else float(both[:, 2].min())
    between = (x_lo - TOLERANCE <= 0.0 <= x_hi + TOLERANCE and z_lo - TOLERANCE <= 0.0 <= z_hi + TOLERANCE
               and y_lo - TOLERANCE <= 0.0 <= y_hi + TOLERANCE)
    at_open, at_closed = dict(zip(names, opens)), dict(zip(names, closeds))
    gap(at_open), gap(at_closed)  # fills in the followers' values
    follow_open = [at_open[f[0]] for f in follow]
    follow_closed = [at_closed[f[0]] for f in follow]
    return HandMeasure(
        robot=desc.name, arm=arm.name, joints=names + tuple(f[0] for f in follow),
        open_values=tuple(opens) + tuple(follow_open), closed_values=tuple(closeds) + tuple(follow_closed),
        opening=round(g_open, 7), closed_gap=round(gaps[0], 7), finger_depth=round(tip - palm, 7),
        tcp_inset=round(tip, 7), finger_width=round(float(x_hi - x_lo), 7),
        pad_centre=(round(float(x_lo + x_hi) / 2, 7), round((y_lo + y_hi) / 2, 7), round(float(z_lo + z_hi) / 2, 7)),
        tcp_between=bool(between), curve=tuple(curve))


def _values(desc: RobotDescription, arm: ArmDescription, joints: list[ET.Element],
            gap: object) -> tuple[list[float], list[float]]:
    """Open and closed values: as stated, or the joint's limits (open: the limit with the wider gap)."""
    opens, closeds = [], []
    for g, j in zip(arm.gripper, joints):
        o, c = g.open, g.closed
        if o is None or c is None:
            lo, hi = joint_limits(j)
            wide = gap({g.name: hi})[0] >= gap({g.name: lo})[0]  # type: ignore[operator]
            o = (hi if wide else lo) if o is None else o
            c = (lo if wide else hi) if c is None else c
        lo, hi = joint_limits(j)
        for what, v in (("open", o), ("closed", c)):
            if not lo - 1e-6 <= v <= hi + 1e-6:
                raise HandError(f"{_label(desc, arm)}: {what} value {v:g} of gripper joint {g.name!r} is outside "
                                f"its limits [{lo:g}, {hi:g}]", kind="gripper_value_outside_limits", subject=g.name,
                                path=g.at.file, line=g.at.line)
        opens.append(float(o))
        closeds.append(float(c))
    return opens, closeds


def _palm_points(tree: Tree, arm: ArmDescription, moved_by_hand: set[str], tcp_inv: np.ndarray) -> np.ndarray:
    """Collision geometry of the hand links no hand joint moves, in the tool frame."""
    pts = []
    for link in tree.subtree(arm.tip):
        chain = tree.chain(arm.tip, link)
        if any(j.get("name") in moved_by_hand or j.get("type") in MOVABLE for j in chain):
            continue
        p = _link_points(tree, link)
        if len(p):
            pts.append(_in_frame(p, tcp_inv @ tree.pose(arm.tip, link, {})))
    return np.vstack(pts) if pts else np.zeros((0, 3))

