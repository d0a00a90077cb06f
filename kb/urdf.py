"""A light reading of a URDF file: links, joints and the tree, with forward kinematics of joint origins.

This is what the checks of a robot description need (which links and joints
exist, a chain from ``root`` to ``tip``, joint limits) and what is derived
from a URDF without a simulator: where each arm is mounted (its *shoulder*,
:func:`shoulder`). Reading is plain ElementTree, with rotations from
:mod:`kb.pose`; no simulator is imported, so the planner's layers may use it.
:func:`read_urdf` caches a parsed file by name, size and modification time.
"""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Mapping

from .pose import Pose, quat_from_axis_angle, quat_from_rpy

__all__ = ["MOVABLE", "Tree", "child_attr", "joint_limits", "joint_motion", "joint_origin", "read_urdf",
           "shoulder"]

MOVABLE = ("revolute", "continuous", "prismatic")


def child_attr(el: ET.Element, child: str, key: str) -> str:
    """Attribute ``key`` of ``el``'s child element ``child`` (``""`` if either is missing)."""
    sub = el.find(child)
    return "" if sub is None else sub.get(key, "")


def joint_limits(j: ET.Element) -> tuple[float, float]:
    """A joint's ``(lower, upper)`` limits; ±π for a continuous joint, ``(0, 0)`` without ``<limit>``."""
    if j.get("type") == "continuous":
        return (-math.pi, math.pi)
    lim = j.find("limit")
    if lim is None:
        return (0.0, 0.0)
    return (float(lim.get("lower", "0")), float(lim.get("upper", "0")))


def joint_origin(j: ET.Element) -> Pose:
    """A joint's ``<origin>`` (its frame in the parent link's frame)."""
    o = j.find("origin")
    if o is None:
        return Pose()
    xyz = [float(v) for v in o.get("xyz", "0 0 0").split()]
    rpy = [float(v) for v in o.get("rpy", "0 0 0").split()]
    return Pose(tuple(xyz), quat_from_rpy(*rpy))  # type: ignore[arg-type]


def joint_motion(j: ET.Element, value: float) -> Pose:
    """The motion of a movable joint at ``value`` (along or about its ``<axis>``), identity otherwise."""
    kind = j.get("type")
    if not value or kind not in MOVABLE:
        return Pose()
    axis_el = j.find("axis")
    axis = [float(a) for a in (axis_el.get("xyz", "1 0 0") if axis_el is not None else "1 0 0").split()]
    if kind == "prismatic":
        return Pose((value * axis[0], value * axis[1], value * axis[2]))
    return Pose((0, 0, 0), quat_from_axis_angle(axis, value))


class Tree:
    """The link tree of a parsed URDF (``<robot>`` element): links and joints by name, parents, children."""

    def __init__(self, root: ET.Element) -> None:
        self.links = {el.get("name", ""): el for el in root.findall("link")}
        self.joints = {el.get("name", ""): el for el in root.findall("joint")}
        self.parent_joint: dict[str, ET.Element] = {}
        self.children: dict[str, list[str]] = {}
        for j in self.joints.values():
            p, c = child_attr(j, "parent", "link"), child_attr(j, "child", "link")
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
            link = child_attr(j, "parent", "link")
        return out[::-1]

    def subtree(self, link: str) -> list[str]:
        """``link`` and every link below it, breadth first."""
        out, todo = [], [link]
        while todo:
            n = todo.pop(0)
            out.append(n)
            todo.extend(self.children.get(n, []))
        return out

    def link_pose(self, link: str, values: Mapping[str, float] | None = None) -> Pose:
        """Pose of ``link`` in the root link's frame, joints at ``values`` by name (others 0)."""
        values = values or {}
        pose = Pose()
        for j in self.path(self.root, link) or []:
            pose = pose * joint_origin(j) * joint_motion(j, values.get(j.get("name", ""), 0.0))
        return pose


@functools.lru_cache(maxsize=32)
def _read(path: str, size: int, mtime: int) -> Tree:
    return Tree(ET.parse(path).getroot())


def read_urdf(path: Path) -> Tree:
    """The tree of URDF file ``path`` (cached until the file changes).

    :raises OSError: if the file cannot be read.
    :raises xml.etree.ElementTree.ParseError: if it is not XML.
    """
    st = path.stat()
    return _read(str(path), st.st_size, st.st_mtime_ns)


def shoulder(tree: Tree, root: str, tip: str, values: Mapping[str, float] | None = None
             ) -> tuple[float, float, float] | None:
    """Where the chain from ``root`` to ``tip`` is mounted: the frame of its first movable joint in the
    URDF root's frame, the joints above it at ``values`` (``None`` if there is no such chain)."""
    path = tree.path(root, tip)
    first = next((j for j in path or [] if j.get("type") in MOVABLE), None)
    if first is None:
        return None
    parent = tree.link_pose(child_attr(first, "parent", "link"), values)
    p = (parent * joint_origin(first)).p
    return (round(float(p[0]), 6), round(float(p[1]), 6), round(float(p[2]), 6))
