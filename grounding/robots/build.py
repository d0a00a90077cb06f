"""Generate the URDF and SRDF files of pragmata's robots (``justin``, ``single_arm``).

Run ``python -m grounding.robots.build`` from the repository root; it rewrites
``grounding/robots/<name>.urdf`` and ``<name>.srdf``. The output is
deterministic, so the generated files are committed beside this script.

The hand's opening and finger pads are those of the hand type
``p:two_finger`` in ``ontology/hands.ttl`` (read from there, said once); the
robots' descriptions (``ontology/robots.ttl``) name the gripper joints alone,
so their open and closed values are this URDF's limits, and they state no
shoulders (derived from this URDF, :func:`kb.urdf.shoulder`). The tool frame is
not in the URDF at all: it is the description's ``pc:tcp``
(:mod:`grounding.robots.prepare` adds it), which ``lint`` checks against the
hand type by measuring this URDF (:mod:`grounding.robots.check`).

Geometry: every shape is a primitive, written twice, as ``<visual>`` and as
``<collision>`` (the loading path strips the visuals again when there is no
render device, as for real robots: see :mod:`grounding.robots.prepare`).

* ``justin``: a fixed mobile-base block and torso at the world origin, facing
  ``+x``, a head, and two 7-DoF arms (``right_arm`` at ``y < 0``, ``left_arm``
  at ``y > 0``) whose shoulders sit at ``(SHOULDER_X, ±SHOULDER_Y, SHOULDER_Z)``.
* ``single_arm``: the same arm (links, limits, hand) on a pedestal, with its
  shoulder at ``(SHOULDER_X, 0, SHOULDER_Z)``.

Each arm is a spherical-shoulder / elbow / spherical-wrist chain (roll, pitch,
roll, pitch, roll, pitch, roll, like DLR's LWR), mounted so that at zero joint
values it hangs down and slightly outward. Names, for an arm called ``<arm>``:
links ``<arm>_link0`` (mount) … ``<arm>_link7``, ``<arm>_palm``,
``<arm>_finger1`` (``+y`` side), ``<arm>_finger2``; joints
``<arm>_joint1`` … ``<arm>_joint7``, ``<arm>_finger_joint1`` and
``<arm>_finger_joint2`` (prismatic, ``0`` = closed, ``FINGER_MAX`` each).

The robots' Turtle descriptions (``ontology/robots.ttl``) put the tool frame
``<arm>_tcp`` in the palm (the chain's tip link), midway between the finger
pads and the hand type's ``pc:tcpInset`` inside the fingertips
(``PALM_HEIGHT + fingerDepth - tcpInset``; a test keeps the two in step); its
``+z`` points out of the palm (the approach direction) and its ``+y`` is the
opening direction of ``finger1``.

SRDF: every parent–child pair is written with reason ``Adjacent``; the other
pairs we disable (the two fingers, which touch when closed, and any pair that
collides in every sampled configuration) are written with reason ``Default``,
because SAPIEN's URDF loader applies only ``Default`` pairs while mplib applies
all of them.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from kb.grasps import HandSpec

from . import ROBOT_DIR as HERE  # the package data folder the generated files are written to

# --- arm dimensions (metres, radians) ---------------------------------------
SHOULDER_X = 0.12
SHOULDER_Y = 0.22
SHOULDER_Z = 1.10
MOUNT_TILT = math.radians(20)  # justin: outward tilt of the hanging zero pose
PEDESTAL_TILT = math.radians(30)  # single_arm: forward tilt of the hanging zero pose
UPPER_ARM = 0.42  # shoulder point -> elbow point
FOREARM = 0.42  # elbow point -> wrist point
WRIST_TO_PALM = 0.07  # wrist point -> palm base
PALM_HEIGHT = 0.05
PALM_SIZE = (0.06, 0.17, PALM_HEIGHT)  # x (thickness), y (width), z


def _arm_hand() -> HandSpec:
    """The arms' hand type ``p:two_finger`` as the kb reads it from ``ontology/hands.ttl`` (said there once)."""
    from kb import load_kb

    return load_kb(use_env=False).hand_spec("two_finger")


HAND = _arm_hand()
FINGER_SIZE = (HAND.finger_width, 0.012, HAND.finger_depth)  # x, y (thickness), z (length)
FINGER_MAX = HAND.max_opening / 2  # per finger; full opening 2 * FINGER_MAX

ARM_LIMITS = (  # LWR-like joint ranges
    (-2.96, 2.96),
    (-2.09, 2.09),
    (-2.96, 2.96),
    (-2.50, 2.50),  # wider than an LWR (±2.09): the fixed torso cannot lean to fold the arm
    (-2.96, 2.96),
    (-2.09, 2.09),
    (-3.05, 3.05),
)
ARM_EFFORT = (176.0, 176.0, 110.0, 110.0, 110.0, 40.0, 40.0)
ARM_VELOCITY = (1.7, 1.7, 1.7, 2.2, 2.6, 3.1, 3.1)
FINGER_EFFORT = 100.0
FINGER_VELOCITY = 0.2


# --- shapes and inertia -------------------------------------------------------
@dataclass(frozen=True)
class Prim:
    """A primitive collision shape: ``box`` (size), ``cylinder`` (radius, length along z), ``sphere``."""

    kind: str
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    size: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius: float = 0.0
    length: float = 0.0

    def volume(self) -> float:
        if self.kind == "box":
            return float(np.prod(self.size))
        if self.kind == "cylinder":
            return math.pi * self.radius**2 * self.length
        return 4.0 / 3.0 * math.pi * self.radius**3

    def inertia_local(self, mass: float) -> np.ndarray:
        if self.kind == "box":
            x, y, z = self.size
            return mass / 12.0 * np.diag([y * y + z * z, x * x + z * z, x * x + y * y])
        if self.kind == "cylinder":
            r, h = self.radius, self.length
            i = mass * (3 * r * r + h * h) / 12.0
            return np.diag([i, i, mass * r * r / 2.0])
        return np.eye(3) * 0.4 * mass * self.radius**2


def _rpy_matrix(rpy: tuple[float, float, float]) -> np.ndarray:
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def inertial_of(prims: list[Prim], mass: float) -> tuple[np.ndarray, np.ndarray]:
    """Centre of mass and inertia tensor (about it) of ``prims`` with total ``mass``, by volume."""
    vols = np.array([p.volume() for p in prims])
    masses = mass * vols / vols.sum()
    com = np.sum([m * np.asarray(p.xyz) for m, p in zip(masses, prims)], axis=0) / mass
    tensor = np.zeros((3, 3))
    for m, p in zip(masses, prims):
        rot = _rpy_matrix(p.rpy)
        d = np.asarray(p.xyz) - com
        tensor += rot @ p.inertia_local(m) @ rot.T + m * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
    return com, tensor


@dataclass
class Link:
    name: str
    mass: float
    prims: list[Prim] = field(default_factory=list)


@dataclass
class JointSpec:
    name: str
    kind: str  # revolute | prismatic | fixed
    parent: str
    child: str
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    lower: float = 0.0
    upper: float = 0.0
    effort: float = 0.0
    velocity: float = 0.0


@dataclass
class RobotSpec:
    name: str
    links: list[Link] = field(default_factory=list)
    joints: list[JointSpec] = field(default_factory=list)
    extra_disabled: list[tuple[str, str]] = field(default_factory=list)


def _fmt(values: tuple[float, ...] | np.ndarray) -> str:
    return " ".join(f"{float(v):.6g}" for v in values)


# --- the arm ----------------------------------------------------------------------
def add_arm(robot: RobotSpec, arm: str, parent: str, xyz: tuple[float, float, float],
            rpy: tuple[float, float, float]) -> None:
    """Append one 7-DoF arm with a parallel gripper, its shoulder point at ``xyz`` in ``parent``.

    ``rpy`` orients the mount frame ``<arm>_link0``, whose ``+z`` is the arm's
    direction at zero joint values and whose ``+y`` is the axis of joint 2.
    """
    # link0 and link1 carry no shape: they would overlap link2's shoulder ball
    robot.links.append(Link(f"{arm}_link0", 0.5, []))
    robot.joints.append(JointSpec(f"{arm}_mount", "fixed", parent, f"{arm}_link0", xyz=xyz, rpy=rpy))

    links = [
        Link(f"{arm}_link1", 1.0, []),
        Link(f"{arm}_link2", 2.0, [Prim("sphere", radius=0.065)]),
        Link(f"{arm}_link3", 2.5, [Prim("cylinder", (0, 0, 0.21), radius=0.05, length=0.22)]),
        # the forearm's shape sits on link4, not link5: joint 5 rolls about the
        # forearm's axis, so the cylinder occupies the same space either way, and
        # as link3's child it is exempt from upper-arm contact (joint 4's limit
        # bounds the fold instead, as on a real arm)
        Link(f"{arm}_link4", 2.2, [Prim("sphere", radius=0.06),
                                   Prim("cylinder", (0, 0, 0.215), radius=0.045, length=0.27)]),
        Link(f"{arm}_link5", 0.8, []),
        Link(f"{arm}_link6", 0.8, [Prim("sphere", radius=0.05)]),
        Link(f"{arm}_link7", 0.4, [Prim("cylinder", (0, 0, 0.06), radius=0.04, length=0.02)]),
    ]
    robot.links.extend(links)
    offsets = [0.0, 0.0, 0.0, UPPER_ARM, 0.0, FOREARM, 0.0]
    axes = [(0, 0, 1), (0, 1, 0), (0, 0, 1), (0, 1, 0), (0, 0, 1), (0, 1, 0), (0, 0, 1)]
    prev = f"{arm}_link0"
    for i in range(7):
        lo, hi = ARM_LIMITS[i]
        robot.joints.append(JointSpec(
            f"{arm}_joint{i + 1}", "revolute", prev, f"{arm}_link{i + 1}", xyz=(0, 0, offsets[i]),
            axis=axes[i], lower=lo, upper=hi, effort=ARM_EFFORT[i], velocity=ARM_VELOCITY[i]))
        prev = f"{arm}_link{i + 1}"

    robot.links.append(Link(f"{arm}_palm", 0.6, [Prim("box", (0, 0, PALM_HEIGHT / 2), size=PALM_SIZE)]))
    robot.joints.append(JointSpec(f"{arm}_palm_joint", "fixed", f"{arm}_link7", f"{arm}_palm",
                                  xyz=(0, 0, WRIST_TO_PALM)))
    _, fy, fz = FINGER_SIZE
    for k, sign in ((1, 1.0), (2, -1.0)):
        robot.links.append(Link(f"{arm}_finger{k}", 0.05,
                                [Prim("box", (0, sign * fy / 2, fz / 2), size=FINGER_SIZE)]))
        robot.joints.append(JointSpec(
            f"{arm}_finger_joint{k}", "prismatic", f"{arm}_palm", f"{arm}_finger{k}",
            xyz=(0, 0, PALM_HEIGHT), axis=(0, sign, 0), lower=0.0, upper=FINGER_MAX,
            effort=FINGER_EFFORT, velocity=FINGER_VELOCITY))
    robot.extra_disabled.append((f"{arm}_finger1", f"{arm}_finger2"))


def justin() -> RobotSpec:
    """The dual-arm humanoid upper body on a fixed base."""
    robot = RobotSpec("justin")
    robot.links.append(Link("base_link", 60.0, [Prim("box", (-0.08, 0, 0.25), size=(0.56, 0.5, 0.5))]))
    robot.links.append(Link("torso_link", 25.0, [
        Prim("box", (-0.02, 0, 0.33), size=(0.24, 0.26, 0.66)),
        Prim("sphere", (0.0, 0, 0.86), radius=0.1),  # head
    ]))
    robot.joints.append(JointSpec("torso_joint", "fixed", "base_link", "torso_link", xyz=(0, 0, 0.5)))
    z = SHOULDER_Z - 0.5
    # zero pose: hanging down, tilted outward by MOUNT_TILT (clear of the base)
    add_arm(robot, "right_arm", "torso_link", (SHOULDER_X, -SHOULDER_Y, z), (math.pi - MOUNT_TILT, 0, 0))
    add_arm(robot, "left_arm", "torso_link", (SHOULDER_X, SHOULDER_Y, z), (math.pi + MOUNT_TILT, 0, 0))
    return robot


def single_arm() -> RobotSpec:
    """The same arm on a pedestal, shoulder at ``(SHOULDER_X, 0, SHOULDER_Z)``."""
    robot = RobotSpec("single_arm")
    robot.links.append(Link("base_link", 40.0, [
        Prim("cylinder", (-0.02, 0, 0.47), radius=0.10, length=0.94),
        Prim("box", (0.0, 0, 0.98), size=(0.2, 0.12, 0.08)),
    ]))
    # zero pose: hanging down, tilted forward by PEDESTAL_TILT (clear of the pedestal)
    add_arm(robot, "arm", "base_link", (SHOULDER_X, 0.0, SHOULDER_Z), (0, math.pi - PEDESTAL_TILT, 0))
    return robot


ROBOT_SPECS = {"justin": justin, "single_arm": single_arm}


# --- writers ----------------------------------------------------------------------
def _shape(parent: ET.Element, prim: Prim) -> None:
    """The origin and geometry of ``prim`` inside a ``<visual>`` or ``<collision>`` element."""
    ET.SubElement(parent, "origin", xyz=_fmt(prim.xyz), rpy=_fmt(prim.rpy))
    geom = ET.SubElement(parent, "geometry")
    if prim.kind == "box":
        ET.SubElement(geom, "box", size=_fmt(prim.size))
    elif prim.kind == "cylinder":
        ET.SubElement(geom, "cylinder", radius=f"{prim.radius:.6g}", length=f"{prim.length:.6g}")
    else:
        ET.SubElement(geom, "sphere", radius=f"{prim.radius:.6g}")


def to_urdf(robot: RobotSpec) -> str:
    root = ET.Element("robot", name=robot.name)
    for link in robot.links:
        el = ET.SubElement(root, "link", name=link.name)
        if link.mass > 0:
            prims = link.prims or [Prim("sphere", radius=0.04)]
            com, tensor = inertial_of(prims, link.mass)
            inertial = ET.SubElement(el, "inertial")
            ET.SubElement(inertial, "origin", xyz=_fmt(com), rpy="0 0 0")
            ET.SubElement(inertial, "mass", value=f"{link.mass:.6g}")
            ET.SubElement(inertial, "inertia", ixx=f"{tensor[0, 0]:.6g}", ixy=f"{tensor[0, 1]:.6g}",
                          ixz=f"{tensor[0, 2]:.6g}", iyy=f"{tensor[1, 1]:.6g}", iyz=f"{tensor[1, 2]:.6g}",
                          izz=f"{tensor[2, 2]:.6g}")
        else:  # a frame-only link (TCP): tiny inertia so every loader accepts it
            inertial = ET.SubElement(el, "inertial")
            ET.SubElement(inertial, "origin", xyz="0 0 0", rpy="0 0 0")
            ET.SubElement(inertial, "mass", value="0.001")
            ET.SubElement(inertial, "inertia", ixx="1e-07", ixy="0", ixz="0", iyy="1e-07", iyz="0", izz="1e-07")
        for tag in ("visual", "collision"):
            for prim in link.prims:
                _shape(ET.SubElement(el, tag), prim)
    for j in robot.joints:
        el = ET.SubElement(root, "joint", name=j.name, type=j.kind)
        ET.SubElement(el, "origin", xyz=_fmt(j.xyz), rpy=_fmt(j.rpy))
        ET.SubElement(el, "parent", link=j.parent)
        ET.SubElement(el, "child", link=j.child)
        if j.kind != "fixed":
            ET.SubElement(el, "axis", xyz=_fmt(j.axis))
            ET.SubElement(el, "limit", lower=f"{j.lower:.6g}", upper=f"{j.upper:.6g}",
                          effort=f"{j.effort:.6g}", velocity=f"{j.velocity:.6g}")
            ET.SubElement(el, "dynamics", damping="0.0", friction="0.0")
    ET.indent(root, space="  ")
    return '<?xml version="1.0"?>\n<!-- generated by grounding/robots/build.py; do not edit -->\n' + \
        ET.tostring(root, encoding="unicode") + "\n"


def to_srdf(robot: RobotSpec, always: list[tuple[str, str]]) -> str:
    root = ET.Element("robot", name=robot.name)
    seen: set[frozenset[str]] = set()
    shaped = {link.name for link in robot.links if link.prims}

    def add(a: str, b: str, reason: str) -> None:
        key = frozenset((a, b))
        if key in seen or a == b:
            return
        seen.add(key)
        ET.SubElement(root, "disable_collisions", link1=a, link2=b, reason=reason)

    for j in robot.joints:
        add(j.parent, j.child, "Adjacent")
    for a, b in robot.extra_disabled + always:
        if a in shaped and b in shaped:
            add(a, b, "Default")
    ET.indent(root, space="  ")
    return '<?xml version="1.0"?>\n<!-- generated by grounding/robots/build.py; do not edit -->\n' + \
        ET.tostring(root, encoding="unicode") + "\n"


def always_colliding(urdf_path: Path, srdf_text: str, samples: int = 2000, seed: int = 0) -> list[tuple[str, str]]:
    """Link pairs (not yet disabled) that collide in every sampled configuration (mplib/FCL)."""
    import tempfile

    from kb import mplib_core  # noqa: F401  (mplib's core without its planner)
    from mplib.pymp import ArticulatedModel

    with tempfile.NamedTemporaryFile("w", suffix=".srdf", delete=False) as f:
        f.write(srdf_text)
        srdf_tmp = f.name
    model = ArticulatedModel(str(urdf_path), srdf_tmp, link_names=[], joint_names=[], verbose=False)
    Path(srdf_tmp).unlink()
    pin = model.get_pinocchio_model()
    fcl = model.get_fcl_model()
    limits = np.concatenate(pin.get_joint_limits())
    rng = np.random.default_rng(seed)
    counts: dict[tuple[str, str], int] = {}
    for _ in range(samples):
        q = rng.uniform(limits[:, 0], limits[:, 1])
        model.set_qpos(q, True)
        for c in fcl.check_self_collision():
            a, b = sorted((c.link_name1, c.link_name2))
            counts[(a, b)] = counts.get((a, b), 0) + 1
    return sorted(k for k, n in counts.items() if n == samples)


def build(name: str, out_dir: Path = HERE) -> tuple[Path, Path]:
    """Write ``<name>.urdf`` and ``<name>.srdf`` into ``out_dir``; return both paths."""
    robot = ROBOT_SPECS[name]()
    urdf_path = out_dir / f"{name}.urdf"
    srdf_path = out_dir / f"{name}.srdf"
    urdf_path.write_text(to_urdf(robot))
    first = to_srdf(robot, [])
    always = always_colliding(urdf_path, first)
    srdf_path.write_text(to_srdf(robot, always))
    return urdf_path, srdf_path


def main() -> None:
    for name in ROBOT_SPECS:
        u, s = build(name)
        print(f"wrote {u.name} and {s.name}")


if __name__ == "__main__":
    main()
