"""From a robot description (:class:`kb.robots.RobotDescription`) to the URDF/SRDF every library loads.

:func:`prepare` checks the description against the robot's URDF, with the
Turtle file and line of each bad statement (a missing file, an unknown link or
joint, a chain whose root is not an ancestor of its tip, a gripper joint that
does not exist, a home of the wrong length or outside the limits), and writes
one processed URDF and SRDF that SAPIEN, its pinocchio model and mplib all
load, so that no two libraries see different robots:

* ``<transmission>`` and ``<gazebo>`` elements are dropped (SAPIEN's parser
  raises on the PR2's transmissions), and so are ``<visual>`` elements unless
  asked for (SAPIEN cannot load visuals without a render device);
* ``<mimic>`` tags are dropped: every gripper joint is driven by name (a joint
  that mimics a gripper joint and moves a finger is one of them,
  :mod:`grounding.robots.measure`);
* continuous joints become revolute with limits ±π (mplib refuses continuous
  joints; IK wraps angles into the limits);
* every movable joint of no manipulator becomes fixed at its
  ``pc:fixedJoint`` value (0 unless stated): the PR2's torso, head and laser;
* each manipulator gets a frame-only link ``<arm>_tcp`` at its ``pc:tcp``
  offset from the tip link; with a ``pc:basePose`` that is not the identity, a
  frame-only root link ``pragmata_base`` holds the URDF's root at that pose;
* mesh file names (``package://``, relative or absolute) are rewritten
  relative to the output folder, because mplib resolves them against the URDF's
  folder even when they are absolute;
* the SRDF keeps only its ``disable_collisions`` pairs (of links that exist)
  and adds every parent–child pair; it is for mplib. SAPIEN gets an SRDF
  without pairs (``physics.srdf``): its loader encodes at most 31 pairs, and
  in physics no two robot links collide anyway
  (:func:`grounding.sim.robot.load_articulation`).

The output goes into a cache folder keyed by a hash of the inputs (the user's
cache folder, ``$PRAGMATA_CACHE`` if set, else a temporary folder), never next
to the source files: a site-packages folder is not ours to write.
Written with ElementTree: a URDF is a small XML tree, and urdfpy-style
libraries would add a dependency without removing any of these steps.
"""

from __future__ import annotations

import hashlib
import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Mapping

from kb.compose import cache_dir, composed
from kb.hands import measure_hand, unsupported
from kb.extras import install_hint
from kb.pose import Pose, quat_from_axis_angle, quat_from_rpy
from kb.robots import ArmDescription, RobotDescription, resolve_file

__all__ = ["ArmChain", "PreparedRobot", "cache_dir", "prepare"]

VERSION = "3"  # bump when the processing changes: it is part of the cache key
BASE_LINK = "pragmata_base"
MOVABLE = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class ArmChain:
    """One manipulator's part of the processed URDF, everything by name.

    :param joints: the chain's movable joints, root to tip.
    :param tcp_link: the frame-only tool-frame link.
    :param hand_links: the tip link and every link below it (tip first).
    :param links: every link the chain moves.
    """

    joints: tuple[str, ...]
    tcp_link: str
    hand_links: tuple[str, ...]
    links: tuple[str, ...]


@dataclass(frozen=True)
class PreparedRobot:
    """The processed files and what the checks learnt about the robot's structure."""

    urdf: Path
    srdf: Path
    physics_srdf: Path
    """An SRDF without pairs for SAPIEN (see :func:`grounding.sim.robot.load_articulation`)."""
    chains: Mapping[str, ArmChain]
    body_links: tuple[str, ...]
    """Links no manipulator moves (the base, torso, head...)."""


# --- the tree ----------------------------------------------------------------------
class _Tree:
    def __init__(self, root: ET.Element) -> None:
        self.links = {el.get("name", ""): el for el in root.findall("link")}
        self.joints = {el.get("name", ""): el for el in root.findall("joint")}
        self.parent_joint: dict[str, ET.Element] = {}
        self.children: dict[str, list[str]] = {}
        for j in self.joints.values():
            p, c = _attr(j, "parent", "link"), _attr(j, "child", "link")
            self.parent_joint[c] = j
            self.children.setdefault(p, []).append(c)
        roots = [n for n in self.links if n not in self.parent_joint]
        self.root = roots[0] if roots else ""

    def path(self, root: str, tip: str) -> list[ET.Element] | None:
        """Joints from ``root`` down to ``tip`` (``None`` if ``root`` is not an ancestor of ``tip``)."""
        out = []
        link = tip
        while link != root:
            j = self.parent_joint.get(link)
            if j is None:
                return None
            out.append(j)
            link = _attr(j, "parent", "link")
        return out[::-1]

    def subtree(self, link: str) -> list[str]:
        out, todo = [], [link]
        while todo:
            n = todo.pop(0)
            out.append(n)
            todo.extend(self.children.get(n, []))
        return out


def _attr(el: ET.Element, child: str, key: str) -> str:
    sub = el.find(child)
    return "" if sub is None else sub.get(key, "")


def _limits(j: ET.Element) -> tuple[float, float]:
    if j.get("type") == "continuous":
        return (-math.pi, math.pi)
    lim = j.find("limit")
    if lim is None:
        return (0.0, 0.0)
    return (float(lim.get("lower", "0")), float(lim.get("upper", "0")))


def _origin(j: ET.Element) -> Pose:
    o = j.find("origin")
    if o is None:
        return Pose()
    xyz = [float(v) for v in o.get("xyz", "0 0 0").split()]
    rpy = [float(v) for v in o.get("rpy", "0 0 0").split()]
    return Pose(tuple(xyz), quat_from_rpy(*rpy))  # type: ignore[arg-type]


def _set_origin(el: ET.Element, pose: Pose) -> None:
    o = el.find("origin")
    if o is None:
        o = ET.SubElement(el, "origin")
    o.set("xyz", " ".join(f"{v:.9g}" for v in pose.p))
    o.set("rpy", " ".join(f"{math.radians(v):.9g}" for v in pose.rpy_deg()))


def _frame_link(root: ET.Element, name: str) -> None:
    el = ET.SubElement(root, "link", name=name)
    inertial = ET.SubElement(el, "inertial")
    ET.SubElement(inertial, "origin", xyz="0 0 0", rpy="0 0 0")
    ET.SubElement(inertial, "mass", value="0.001")
    ET.SubElement(inertial, "inertia", ixx="1e-07", ixy="0", ixz="0", iyy="1e-07", iyz="0", izz="1e-07")


def _fixed_joint(root: ET.Element, name: str, parent: str, child: str, pose: Pose) -> None:
    el = ET.SubElement(root, "joint", name=name, type="fixed")
    _set_origin(el, pose)
    ET.SubElement(el, "parent", link=parent)
    ET.SubElement(el, "child", link=child)


# --- checks ------------------------------------------------------------------------
def _check_arm(desc: RobotDescription, arm: ArmDescription, tree: _Tree, taken: set[str]) -> ArmChain:
    label = f"robot {desc.name}, manipulator {arm.name}"
    urdf = desc.urdf.name
    for key, link in (("root", arm.root), ("tip", arm.tip)):
        if link not in tree.links:
            raise arm.at(key).error(f"{label}: {urdf} has no link {link!r}")
    path = tree.path(arm.root, arm.tip)
    if path is None:
        raise arm.at("tip").error(f"{label}: pc:root {arm.root!r} is not an ancestor of pc:tip {arm.tip!r} in "
                                  f"{urdf}, so the two do not bound a joint chain")
    joints = [j for j in path if j.get("type") in MOVABLE]
    if not joints:
        raise arm.at("tip").error(f"{label}: the chain from {arm.root!r} to {arm.tip!r} has no movable joint")
    names = tuple(j.get("name", "") for j in joints)
    if len(arm.home) != len(names):
        raise arm.at("home").error(f"{label}: pc:home has {len(arm.home)} values; the chain from {arm.root!r} to "
                                   f"{arm.tip!r} has {len(names)} joints ({', '.join(names)})")
    for j, q in zip(joints, arm.home):
        lo, hi = _limits(j)
        if not lo - 1e-6 <= q <= hi + 1e-6:
            raise arm.at("home").error(f"{label}: pc:home value {q:g} of joint {j.get('name')!r} is outside its "
                                       f"limits [{lo:g}, {hi:g}]")
    hand = tree.subtree(arm.tip)
    for g in arm.gripper:
        gj = tree.joints.get(g.name)
        if gj is None:
            raise g.at.error(f"{label}: gripper joint {g.name!r} does not exist in {urdf}")
        if gj.get("type") not in MOVABLE:
            raise unsupported(desc, arm, g.at, f"gripper joint {g.name!r} is a {gj.get('type')} joint")
        if _attr(gj, "child", "link") not in hand:
            raise g.at.error(f"{label}: gripper joint {g.name!r} is not below the tip link {arm.tip!r}")
        lo, hi = _limits(gj)
        for what, v in (("open", g.open), ("closed", g.closed)):
            if v is not None and not lo - 1e-6 <= v <= hi + 1e-6:
                raise g.at.error(f"{label}: {what} value {v:g} of gripper joint {g.name!r} is outside its limits "
                                 f"[{lo:g}, {hi:g}]")
    for f in arm.finger_links:
        if f not in hand:
            raise arm.at("fingerLink").error(f"{label}: finger link {f!r} is not a link below the tip link "
                                             f"{arm.tip!r} in {urdf}")
    tcp = f"{arm.name}_tcp"
    if tcp in tree.links or tcp in taken:
        raise arm.at("name").error(f"{label}: {urdf} already has a link {tcp!r} (the tool frame pragmata adds)")
    taken.add(tcp)
    moved = tree.subtree(_attr(joints[0], "child", "link"))
    return ArmChain(names, tcp, tuple(hand) + (tcp,), tuple(moved) + (tcp,))


def _read(desc: RobotDescription) -> tuple[ET.Element, bytes, bytes | None]:
    if not desc.urdf.is_file():
        hint = ""
        if str(desc.urdf).startswith("package:"):  # an unknown package://NAME: say which extra has it, if one does
            package = str(desc.urdf)[len("package:"):].strip("/").split("/")[0]
            hint = install_hint(package) or " (is its package installed?)"
        raise desc.where("urdf").error(f"robot {desc.name}: URDF file {desc.urdf} not found{hint}")
    data = desc.urdf.read_bytes()
    try:
        root = ET.fromstring(data)
    except ET.ParseError as e:
        raise desc.where("urdf").error(f"robot {desc.name}: {desc.urdf} is not a readable URDF ({e})") from None
    if root.tag != "robot":
        raise desc.where("urdf").error(f"robot {desc.name}: {desc.urdf} is not a URDF (root element <{root.tag}>)")
    srdf = None
    if desc.srdf is not None:
        if not desc.srdf.is_file():
            raise desc.where("srdf").error(f"robot {desc.name}: SRDF file {desc.srdf} not found")
        srdf = desc.srdf.read_bytes()
    return root, data, srdf


def _key(desc: RobotDescription, data: bytes, srdf: bytes | None, visuals: bool) -> str:
    h = hashlib.sha256()
    h.update(VERSION.encode())
    h.update(data)
    h.update(srdf or b"")
    h.update(str(desc.urdf.parent).encode())  # mesh paths are relative to it
    h.update(repr((desc.base, desc.fixed_joints, [(a.name, a.root, a.tip, a.tcp, [g.name for g in a.gripper])
                                                   for a in desc.arms], visuals)).encode())
    return h.hexdigest()[:16]


# --- processing ----------------------------------------------------------------------
def prepare(desc: RobotDescription, *, visuals: bool = False) -> PreparedRobot:
    """Check ``desc`` against its URDF and write the processed URDF/SRDF (cached by content).

    :param visuals: keep ``<visual>`` elements (only for a scene with a render device).
    A robot that mounts a hand from another URDF (``pc:mountedHand``) is composed first (:mod:`kb.compose`).

    :raises OntologyError: for a bad description, with the Turtle file and line.
    """
    desc = composed(desc)  # an arm with a hand from another URDF: one URDF (and SRDF) first
    root, data, srdf_bytes = _read(desc)
    tree = _Tree(root)
    taken: set[str] = set()
    chains = {a.name: _check_arm(desc, a, tree, taken) for a in desc.arms}
    in_chain = {j for c in chains.values() for j in c.joints}
    for arm in desc.arms:
        for g in arm.gripper:
            if g.name in in_chain:
                raise g.at.error(f"robot {desc.name}, manipulator {arm.name}: gripper joint {g.name!r} is part of "
                                 "a manipulator's chain")
    gripper = {j for a in desc.arms for j in measure_hand(desc, a.name).joints}  # mimic followers too
    fixed = dict(desc.fixed_joints)
    for name in fixed:
        if name not in tree.joints:
            raise desc.where("fixedJoint").error(f"robot {desc.name}: pc:fixedJoint {name!r} is no joint of "
                                                 f"{desc.urdf.name}")
        if name in in_chain or name in gripper:
            raise desc.where("fixedJoint").error(f"robot {desc.name}: pc:fixedJoint {name!r} is moved by a "
                                                 "manipulator")
    moved = {lk for c in chains.values() for lk in c.links}
    d, ang = desc.base.distance(Pose())
    based = d > 1e-12 or ang > 1e-12
    if based and BASE_LINK in tree.links:
        raise desc.where("basePose").error(f"robot {desc.name}: {desc.urdf.name} already has a link {BASE_LINK!r}")
    body = ((BASE_LINK,) if based else ()) + tuple(n for n in tree.links if n not in moved)

    out = cache_dir() / f"{desc.name}-{_key(desc, data, srdf_bytes, visuals)}"
    urdf_out, srdf_out = out / f"{desc.name}.urdf", out / f"{desc.name}.srdf"
    physics_out = out / "physics.srdf"
    prepared = PreparedRobot(urdf_out, srdf_out, physics_out, MappingProxyType(chains), body)
    if urdf_out.is_file() and srdf_out.is_file() and physics_out.is_file():
        return prepared
    out.mkdir(parents=True, exist_ok=True)

    for el in list(root):
        if el.tag in ("transmission", "gazebo") or (el.tag == "material"):
            root.remove(el)
    for link in root.findall("link"):
        for vis in link.findall("visual"):
            if not visuals:
                link.remove(vis)
        for mesh in link.iter("mesh"):
            fn = mesh.get("filename", "")
            src = resolve_file(fn, desc.urdf)
            mesh.set("filename", os.path.relpath(src, out))
    for j in root.findall("joint"):
        for m in j.findall("mimic"):
            j.remove(m)
        kind = j.get("type")
        name = j.get("name", "")
        if kind == "continuous":
            j.set("type", "revolute")
            lim = j.find("limit")
            if lim is None:
                lim = ET.SubElement(j, "limit", effort="100", velocity="1")
            lim.set("lower", f"{-math.pi:.9g}")
            lim.set("upper", f"{math.pi:.9g}")
        if kind in MOVABLE + ("floating", "planar") and name not in in_chain and name not in gripper:
            v = fixed.get(name, 0.0)
            if v and kind in MOVABLE:
                axis_el = j.find("axis")
                axis = [float(a) for a in (axis_el.get("xyz", "1 0 0") if axis_el is not None else "1 0 0").split()]
                motion = (Pose((v * axis[0], v * axis[1], v * axis[2])) if kind == "prismatic"
                          else Pose((0, 0, 0), quat_from_axis_angle(axis, v)))
                _set_origin(j, _origin(j) * motion)
            j.set("type", "fixed")
            for sub in ("axis", "limit", "dynamics", "calibration", "safety_controller"):
                for el in j.findall(sub):
                    j.remove(el)
    for arm in desc.arms:
        _frame_link(root, chains[arm.name].tcp_link)
        _fixed_joint(root, f"{arm.name}_tcp_joint", arm.tip, chains[arm.name].tcp_link, arm.tcp)
    if based:
        _frame_link(root, BASE_LINK)
        _fixed_joint(root, f"{BASE_LINK}_joint", BASE_LINK, tree.root, desc.base)
        links = root.findall("link")  # the new root first: loaders take the first parentless link
        root.remove(links[-1])
        root.insert(0, links[-1])
    ET.indent(root, space="  ")
    _write(urdf_out, '<?xml version="1.0"?>\n<!-- processed by pragmata (grounding/robots/prepare.py) from '
           f'{desc.urdf} -->\n' + ET.tostring(root, encoding="unicode") + "\n")
    _write(srdf_out, _srdf(desc, srdf_bytes, set(tree.links), tree))
    _write(physics_out, f'<?xml version="1.0"?>\n<robot name="{desc.name}" />\n')
    return prepared


def _srdf(desc: RobotDescription, data: bytes | None, links: set[str], tree: _Tree) -> str:
    out = ET.Element("robot", name=desc.name)
    seen: set[frozenset[str]] = set()

    def add(a: str, b: str) -> None:
        key = frozenset((a, b))
        if a != b and a in links and b in links and key not in seen:
            seen.add(key)
            ET.SubElement(out, "disable_collisions", link1=a, link2=b, reason="Default")

    if data is not None:
        try:
            src = ET.fromstring(data)
        except ET.ParseError as e:
            raise desc.where("srdf").error(f"robot {desc.name}: {desc.srdf} is not a readable SRDF ({e})") from None
        for el in src.iter("disable_collisions"):
            add(el.get("link1", ""), el.get("link2", ""))
    for j in tree.joints.values():
        add(_attr(j, "parent", "link"), _attr(j, "child", "link"))
    ET.indent(out, space="  ")
    return '<?xml version="1.0"?>\n' + ET.tostring(out, encoding="unicode") + "\n"


def _write(path: Path, text: str) -> None:
    tmp = path.with_suffix(path.suffix + f".{os.getpid()}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)
