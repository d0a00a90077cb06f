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
* a robot with a ``pc:mobileBase`` gets planar joints instead
  (:func:`_mobile_joints`): prismatic ``pragmata_base_x`` and
  ``pragmata_base_y`` and revolute ``pragmata_base_yaw`` from the world-fixed
  root ``pragmata_base`` to the URDF's root, limited to ``pc:baseBounds`` and
  ``pc:baseSpeed``; ``pc:basePose`` gives their start values and the fixed
  height, roll and pitch;
* mesh file names (``package://``, relative or absolute) are rewritten
  relative to the output folder, because mplib resolves them against the URDF's
  folder even when they are absolute;
* a ``<collision>`` mesh becomes its convex hull (:func:`_hull_file`, written
  into the output folder): SAPIEN collides a link's mesh as its convex hull,
  mplib's FCL as the triangles themselves, so a concave link (the PR2's
  forearm: 1.98 l of mesh, 2.71 l of hull) let planning pass an obstacle
  through a hollow that the physics fills (the PR2 pushed a tray 16 mm
  placing a can beside its rim). With the hull in the file both see one shape;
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
from kb.errors import RobotError
from kb.hands import measure_hand, unsupported
from kb.extras import install_hint
from kb.pose import Pose
from kb.robots import ArmDescription, RobotDescription, resolve_file
from kb.urdf import MOVABLE, Tree, child_attr, joint_limits, joint_motion, joint_origin

__all__ = ["ArmChain", "PreparedRobot", "cache_dir", "check", "prepare"]

VERSION = "6"  # bump when the processing changes: it is part of the cache key
BASE_LINK = "pragmata_base"
#: the joints a mobile base gets, in chain order from the world-fixed root
BASE_JOINTS = ("pragmata_base_x", "pragmata_base_y", "pragmata_base_yaw")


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
    base_joints: tuple[str, ...] = ()
    """A mobile base's joints (:data:`BASE_JOINTS`), empty for a base that stands still."""
    base_start: tuple[float, ...] = ()
    """Their values at ``pc:basePose`` (x, y in metres, yaw in radians)."""


# --- the tree (read by kb.urdf, which the checks and the derived shoulders share) --------
_Tree = Tree
_attr = child_attr
_limits = joint_limits
_origin = joint_origin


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
            raise arm.at(key).error(f"{label}: {urdf} has no link {link!r}", "unknown_link", desc.name)
    path = tree.path(arm.root, arm.tip)
    if path is None:
        raise arm.at("tip").error(f"{label}: pc:root {arm.root!r} is not an ancestor of pc:tip {arm.tip!r} in "
                                  f"{urdf}, so the two do not bound a joint chain", "not_a_chain", desc.name)
    joints = [j for j in path if j.get("type") in MOVABLE]
    if not joints:
        raise arm.at("tip").error(f"{label}: the chain from {arm.root!r} to {arm.tip!r} has no movable joint",
                                  "no_movable_joint", desc.name)
    names = tuple(j.get("name", "") for j in joints)
    if len(arm.home) != len(names):
        raise arm.at("home").error(f"{label}: pc:home has {len(arm.home)} values; the chain from {arm.root!r} to "
                                   f"{arm.tip!r} has {len(names)} joints ({', '.join(names)})",
                                   "home_length", desc.name)
    for j, q in zip(joints, arm.home):
        lo, hi = _limits(j)
        if not lo - 1e-6 <= q <= hi + 1e-6:
            raise arm.at("home").error(f"{label}: pc:home value {q:g} of joint {j.get('name')!r} is outside its "
                                       f"limits [{lo:g}, {hi:g}]", "home_limits", desc.name)
    hand = tree.subtree(arm.tip)
    for g in arm.gripper:
        gj = tree.joints.get(g.name)
        if gj is None:
            raise g.at.error(f"{label}: gripper joint {g.name!r} does not exist in {urdf}",
                             "unknown_gripper_joint", desc.name)
        if gj.get("type") not in MOVABLE:
            raise unsupported(desc, arm, g.at, f"gripper joint {g.name!r} is a {gj.get('type')} joint")
        if _attr(gj, "child", "link") not in hand:
            raise g.at.error(f"{label}: gripper joint {g.name!r} is not below the tip link {arm.tip!r}",
                             "gripper_not_in_hand", desc.name)
        lo, hi = _limits(gj)
        for what, v in (("open", g.open), ("closed", g.closed)):
            if v is not None and not lo - 1e-6 <= v <= hi + 1e-6:
                raise g.at.error(f"{label}: {what} value {v:g} of gripper joint {g.name!r} is outside its limits "
                                 f"[{lo:g}, {hi:g}]", "gripper_limits", desc.name)
    for f in arm.finger_links:
        if f not in hand:
            raise arm.at("fingerLink").error(f"{label}: finger link {f!r} is not a link below the tip link "
                                             f"{arm.tip!r} in {urdf}", "finger_link", desc.name)
    tcp = f"{arm.name}_tcp"
    if tcp in tree.links or tcp in taken:
        raise arm.at("name").error(f"{label}: {urdf} already has a link {tcp!r} (the tool frame pragmata adds)",
                                   "link_taken", desc.name)
    taken.add(tcp)
    moved = tree.subtree(_attr(joints[0], "child", "link"))
    return ArmChain(names, tcp, tuple(hand) + (tcp,), tuple(moved) + (tcp,))


def _read(desc: RobotDescription) -> tuple[ET.Element, bytes, bytes | None]:
    if not desc.urdf.is_file():
        hint = ""
        if str(desc.urdf).startswith("package:"):  # an unknown package://NAME: say which extra has it, if one does
            package = str(desc.urdf)[len("package:"):].strip("/").split("/")[0]
            hint = install_hint(package) or " (is its package installed?)"
        raise desc.where("urdf").error(f"robot {desc.name}: URDF file {desc.urdf} not found{hint}",
                                       "missing_package" if hint else "missing_file", desc.name)
    data = desc.urdf.read_bytes()
    try:
        root = ET.fromstring(data)
    except ET.ParseError as e:
        raise desc.where("urdf").error(f"robot {desc.name}: {desc.urdf} is not a readable URDF ({e})",
                                       "unreadable_file", desc.name) from None
    if root.tag != "robot":
        raise desc.where("urdf").error(f"robot {desc.name}: {desc.urdf} is not a URDF (root element <{root.tag}>)",
                                       "unreadable_file", desc.name)
    srdf = None
    if desc.srdf is not None:
        if not desc.srdf.is_file():
            raise desc.where("srdf").error(f"robot {desc.name}: SRDF file {desc.srdf} not found",
                                           "missing_file", desc.name)
        srdf = desc.srdf.read_bytes()
    return root, data, srdf


def _key(desc: RobotDescription, data: bytes, srdf: bytes | None, visuals: bool) -> str:
    h = hashlib.sha256()
    h.update(VERSION.encode())
    h.update(data)
    h.update(srdf or b"")
    h.update(str(desc.urdf.parent).encode())  # mesh paths are relative to it
    mobile = None if desc.mobile is None else (desc.mobile.bounds, desc.mobile.speed)
    h.update(repr((desc.base, mobile, desc.fixed_joints, [(a.name, a.root, a.tip, a.tcp, [g.name for g in a.gripper])
                                                   for a in desc.arms], visuals)).encode())
    return h.hexdigest()[:16]


def _structure(desc: RobotDescription, tree: _Tree, *, raising: bool, errors: list[RobotError] | None = None
               ) -> tuple[dict[str, ArmChain], tuple[str, ...], bool]:
    """Check every manipulator and the robot's own statements against the URDF tree.

    :param raising: raise the first problem; else append each to ``errors`` (one per manipulator,
        then the robot's) and go on with what can be checked.
    :returns: the chains by manipulator, the body links, whether a base link is added.
    """
    def problem(e: RobotError) -> None:
        if raising:
            raise e
        assert errors is not None
        errors.append(e)

    taken: set[str] = set()
    chains: dict[str, ArmChain] = {}
    for a in desc.arms:
        try:
            chains[a.name] = _check_arm(desc, a, tree, taken)
        except RobotError as e:
            problem(e)
    try:
        in_chain = {j for c in chains.values() for j in c.joints}
        for arm in desc.arms:
            for g in arm.gripper:
                if g.name in in_chain:
                    raise g.at.error(f"robot {desc.name}, manipulator {arm.name}: gripper joint {g.name!r} is part of "
                                     "a manipulator's chain", "gripper_in_chain", desc.name)
        gripper = {g.name for a in desc.arms for g in a.gripper}
        fixed = dict(desc.fixed_joints)
        for name in fixed:
            if name not in tree.joints:
                raise desc.where("fixedJoint").error(f"robot {desc.name}: pc:fixedJoint {name!r} is no joint of "
                                                     f"{desc.urdf.name}", "unknown_fixed_joint", desc.name)
            if name in in_chain or name in gripper:
                raise desc.where("fixedJoint").error(f"robot {desc.name}: pc:fixedJoint {name!r} is moved by a "
                                                     "manipulator", "fixed_joint_moved", desc.name)
        moved = {lk for c in chains.values() for lk in c.links}
        d, ang = desc.base.distance(Pose())
        based = d > 1e-12 or ang > 1e-12 or desc.mobile is not None
        mobile = desc.mobile is not None
        clash = [n for n in (BASE_LINK, *(f"{j}_link" for j in BASE_JOINTS[:2] if mobile)) if n in tree.links] + \
            [n for n in BASE_JOINTS if mobile and n in tree.joints]
        if based and clash:
            raise desc.where("mobileBase" if mobile else "basePose").error(
                f"robot {desc.name}: {desc.urdf.name} already has a link or joint {clash[0]!r}", "link_taken",
                desc.name)
    except RobotError as e:
        problem(e)
        moved, based = {lk for c in chains.values() for lk in c.links}, False
    added = (BASE_LINK,) + ((f"{BASE_JOINTS[0]}_link", f"{BASE_JOINTS[1]}_link") if desc.mobile is not None else ())
    body = (added if based else ()) + tuple(n for n in tree.links if n not in moved)
    return chains, body, based


def check(desc: RobotDescription) -> list[RobotError]:
    """Every problem of ``desc`` against its URDF and SRDF that :func:`prepare` would raise (the first of),
    each at its Turtle file and line; an empty list for a description that fits. Writes only the composed
    files of a robot with a mounted hand (:mod:`kb.compose`)."""
    try:
        desc = composed(desc)
        root, _data, srdf = _read(desc)
        if srdf is not None:
            ET.fromstring(srdf)
    except ET.ParseError as e:
        return [desc.where("srdf").error(f"robot {desc.name}: {desc.srdf} is not a readable SRDF ({e})",
                                         "unreadable_file", desc.name)]
    except RobotError as e:
        return [e]
    errors: list[RobotError] = []
    _structure(desc, _Tree(root), raising=False, errors=errors)
    return errors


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
    chains, body, based = _structure(desc, tree, raising=True)
    in_chain = {j for c in chains.values() for j in c.joints}
    gripper = {j for a in desc.arms for j in measure_hand(desc, a.name).joints}  # mimic followers too
    fixed = dict(desc.fixed_joints)

    out = cache_dir() / f"{desc.name}-{_key(desc, data, srdf_bytes, visuals)}"
    urdf_out, srdf_out = out / f"{desc.name}.urdf", out / f"{desc.name}.srdf"
    physics_out = out / "physics.srdf"
    start = _base_start(desc) if desc.mobile is not None else ()
    prepared = PreparedRobot(urdf_out, srdf_out, physics_out, MappingProxyType(chains), body,
                             BASE_JOINTS if desc.mobile is not None else (), start)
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
        hulls = {id(m) for c in link.findall("collision") for m in c.iter("mesh")}
        for mesh in link.iter("mesh"):
            fn = mesh.get("filename", "")
            src = resolve_file(fn, desc.urdf)
            if id(mesh) in hulls:
                src = _hull_file(src, out, desc.name)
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
                _set_origin(j, _origin(j) * joint_motion(j, v))
            j.set("type", "fixed")
            for sub in ("axis", "limit", "dynamics", "calibration", "safety_controller"):
                for el in j.findall(sub):
                    j.remove(el)
    for arm in desc.arms:
        _frame_link(root, chains[arm.name].tcp_link)
        _fixed_joint(root, f"{arm.name}_tcp_joint", arm.tip, chains[arm.name].tcp_link, arm.tcp)
    if desc.mobile is not None:
        _mobile_joints(root, desc, tree.root)
    elif based:
        _frame_link(root, BASE_LINK)
        _fixed_joint(root, f"{BASE_LINK}_joint", BASE_LINK, tree.root, desc.base)
    if based:
        links = root.findall("link")  # the new root first: loaders take the first parentless link
        root.remove(links[-1])
        root.insert(0, links[-1])
    ET.indent(root, space="  ")
    _write(urdf_out, '<?xml version="1.0"?>\n<!-- processed by pragmata (grounding/robots/prepare.py) from '
           f'{desc.urdf} -->\n' + ET.tostring(root, encoding="unicode") + "\n")
    _write(srdf_out, _srdf(desc, srdf_bytes, set(tree.links), tree))
    _write(physics_out, f'<?xml version="1.0"?>\n<robot name="{desc.name}" />\n')
    return prepared


def _hull_file(mesh: Path, out: Path, robot: str) -> Path:
    """The convex hull of the mesh file ``mesh`` as an STL file in ``out/hulls`` (one per source file).

    What the physics collides with (SAPIEN builds a link's collision mesh as its convex hull), written
    so that the planner's FCL model is built from the same shape. The mesh's ``scale`` stays on the
    ``<mesh>`` element: the hull of a scaled mesh is the scaled hull.
    """
    import trimesh

    target = out / "hulls" / f"{hashlib.sha256(str(mesh).encode()).hexdigest()[:12]}-{mesh.stem}.stl"
    if target.is_file():
        return target
    try:
        loaded: trimesh.Trimesh = trimesh.load(str(mesh), force="mesh")  # type: ignore[assignment]
        if not len(loaded.vertices):  # trimesh reads a file that is no mesh as an empty one
            raise ValueError("no vertices in it")
        hull = loaded.convex_hull
    except (ValueError, OSError) as e:
        raise RobotError(f"{mesh}: cannot read this collision mesh ({type(e).__name__}: {e})",
                         kind="unreadable_file", robot=robot) from None
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_suffix(f".{os.getpid()}.tmp")
    hull.export(str(tmp), file_type="stl")
    os.replace(tmp, target)
    return target


def _base_start(desc: RobotDescription) -> tuple[float, float, float]:
    """The mobile base joints' values at ``pc:basePose``: its x, y and yaw (radians)."""
    return (desc.base.p[0], desc.base.p[1], math.radians(desc.base.rpy_deg()[2]))


def _mobile_joints(root: ET.Element, desc: RobotDescription, urdf_root: str) -> None:
    """Add the planar joints of a mobile base: world-fixed ``pragmata_base`` → x → y → yaw → the URDF's root.

    The height, roll and pitch of ``pc:basePose`` are the yaw joint's fixed origin; x, y and yaw are joint
    values (:func:`_base_start`). Yaw turns within ±2π so that a path may be unwrapped across ±π.
    """
    assert desc.mobile is not None
    x0, y0, x1, y1 = desc.mobile.bounds
    linear, angular = desc.mobile.speed
    rpy = desc.base.rpy_deg()
    xl, yl = f"{BASE_JOINTS[0]}_link", f"{BASE_JOINTS[1]}_link"
    for name in (BASE_LINK, xl, yl):
        _frame_link(root, name)
    chain = ((BASE_JOINTS[0], "prismatic", BASE_LINK, xl, "1 0 0", x0, x1, linear, Pose()),
             (BASE_JOINTS[1], "prismatic", xl, yl, "0 1 0", y0, y1, linear, Pose()),
             (BASE_JOINTS[2], "revolute", yl, urdf_root, "0 0 1", -2 * math.pi, 2 * math.pi, angular,
              Pose.parse(f"0 0 {desc.base.p[2]:.9g} {rpy[0]:.9g} {rpy[1]:.9g} 0")))
    for name, kind, parent, child, axis, lo, hi, speed, origin in chain:
        el = ET.SubElement(root, "joint", name=name, type=kind)
        _set_origin(el, origin)
        ET.SubElement(el, "parent", link=parent)
        ET.SubElement(el, "child", link=child)
        ET.SubElement(el, "axis", xyz=axis)
        ET.SubElement(el, "limit", lower=f"{lo:.9g}", upper=f"{hi:.9g}", effort="10000", velocity=f"{speed:.9g}")
    links = root.findall("link")  # frame links last: move pragmata_base first (loaders take the first root)
    base = next(lk for lk in links if lk.get("name") == BASE_LINK)
    root.remove(base)
    root.append(base)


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
            raise desc.where("srdf").error(f"robot {desc.name}: {desc.srdf} is not a readable SRDF ({e})",
                                           "unreadable_file", desc.name) from None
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
