"""The robot's bodies that need no kinematics: its links fixed to the base, for the physical checks.

A robot's links joined to its URDF's root by ``fixed`` joints only (a base, a
torso on it) stand where the robot stands whatever its joint values: their
world poses are the robot's base pose times the fixed joints' origins. Their
``<collision>`` boxes, cylinders and spheres become :class:`~kb.values.Shape`
values, so :func:`kb.physical.check_physical` checks them like objects on every
load, without the kinematics or the simulator (``pragmata plan`` and ``lint``
included). Mesh collisions and the links that move are checked when grounding
starts (:mod:`grounding.start_check`), with the robot at its start
configuration. The URDF is read as the kb names it (``pc:urdf``).
"""

from __future__ import annotations

import functools
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import TYPE_CHECKING

from .errors import PragmataError
from .pose import Pose, quat_from_rpy
from .values import Shape

if TYPE_CHECKING:  # pragma: no cover
    from .knowledge import KnowledgeBase

__all__ = ["fixed_link_shapes", "robot_shapes"]


def _origin(element: ET.Element | None) -> Pose:
    """A URDF ``<origin xyz rpy>`` (radians) as a pose; identity when absent."""
    if element is None:
        return Pose()
    xyz = [float(v) for v in (element.get("xyz") or "0 0 0").split()]
    rpy = [float(v) for v in (element.get("rpy") or "0 0 0").split()]
    return Pose(tuple(xyz), quat_from_rpy(*rpy))  # type: ignore[arg-type]


def _shape(collision: ET.Element, link: str) -> Shape | None:
    geometry = collision.find("geometry")
    if geometry is None:
        return None
    box, cyl, sph = geometry.find("box"), geometry.find("cylinder"), geometry.find("sphere")
    try:
        offset = _origin(collision.find("origin"))
        if box is not None:
            size = tuple(float(v) for v in (box.get("size") or "").split())
            return Shape("box", offset, size=size, link=link) if len(size) == 3 else None  # type: ignore[arg-type]
        if cyl is not None:
            return Shape("cylinder", offset, radius=float(cyl.get("radius", "0")),
                         height=float(cyl.get("length", "0")), link=link)
        if sph is not None:
            return Shape("sphere", offset, radius=float(sph.get("radius", "0")), link=link)
    except ValueError:  # a malformed value: the robot's loader reports it with the URDF
        return None
    return None  # a mesh: checked when grounding starts


@functools.lru_cache(maxsize=16)
def fixed_link_shapes(urdf: str) -> tuple[tuple[str, Pose, tuple[Shape, ...]], ...]:
    """``(link, pose in the root's frame, primitive collision shapes)`` of the links fixed to the root.

    An unreadable URDF gives none (grounding reports it when it loads the robot).
    """
    try:
        root = ET.parse(urdf).getroot()
    except (OSError, ET.ParseError):
        return ()
    links = {lk.get("name", ""): lk for lk in root.findall("link")}
    children: dict[str, list[ET.Element]] = {}
    for j in root.findall("joint"):
        parent = j.find("parent")
        if parent is not None:
            children.setdefault(parent.get("link", ""), []).append(j)
    moved = {c.get("link") for j in root.findall("joint") if (c := j.find("child")) is not None}
    roots = [name for name in links if name not in moved]
    out = []
    stack = [(name, Pose()) for name in roots[:1]]
    while stack:
        name, pose = stack.pop()
        shapes = tuple(s for c in links[name].findall("collision") if (s := _shape(c, name)) is not None) \
            if name in links else ()
        if shapes:
            out.append((name, pose, shapes))
        for j in children.get(name, []):
            child = j.find("child")
            if j.get("type") == "fixed" and child is not None:
                stack.append((child.get("link", ""), pose * _origin(j.find("origin"))))
    return tuple(sorted(out, key=lambda t: t[0]))


def robot_shapes(kb: "KnowledgeBase") -> tuple[str, list[tuple[str, Pose, Shape]]] | None:
    """The world's robot and its fixed links' shapes at their world poses (``None`` without a robot)."""
    name = kb.world.robot()
    if name is None:
        return None
    try:
        desc = kb.robot(name)
    except PragmataError:  # a bad description is reported where the robot is loaded (with its file and line)
        return None
    base = kb.world.robot_base() or desc.base
    return name, [(link, base * pose, s) for link, pose, shapes in fixed_link_shapes(str(Path(desc.urdf)))
                  for s in shapes]
