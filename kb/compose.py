"""An arm and a hand from two URDFs, put together as the robot's Turtle says (``pc:mountedHand``).

The usual robot is an arm from one vendor with a hand from another. Nobody
edits a URDF for that: the robot's Turtle names the arm's URDF (``pc:urdf``)
and mounts a hand on one of its links::

    pc:mountedHand [ a pc:MountedHand ;
        pc:urdf "package://example-robot-data/robots/panda_description/urdf/panda.urdf" ;
        pc:srdf "package://example-robot-data/robots/panda_description/srdf/panda.srdf" ;
        pc:root "panda_hand" ;      # the hand's first link in its URDF: it and every link below it
        pc:mountLink "tool0" ;      # the arm link it is mounted on
        pc:mountPose "0 0 0" ] ;    # the hand's root in that link's frame (x y z roll pitch yaw)

:func:`composed` writes one URDF: the arm's, plus the hand's ``pc:root``
subtree (its links and the joints among them, ``<mimic>`` tags included),
joined by a fixed joint ``pragmata_mount_<root>`` at the mount pose. Mesh file
names become absolute paths (each resolved against its own URDF), so the
result can live anywhere. The composed SRDF holds the arm's disabled pairs,
the hand's pairs among the hand's links (where either has an SRDF), and the
hand's root with the mount link and every link fixed to it (the flange the
hand is bolted to touches it). The files go into a cache folder keyed by the
content of every input file and the mount statements, never next to them.

Written with ElementTree, like :mod:`grounding.robots.prepare`.
"""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path

from .robots import RobotDescription, Where, resolve_file

__all__ = ["VERSION", "cache_dir", "composed"]

VERSION = "2"  # bump when the composition changes: it is part of the cache key


def cache_dir() -> Path:
    """Folder for processed robot files: ``$PRAGMATA_CACHE``, the user's cache folder, or a temp folder."""
    env = os.environ.get("PRAGMATA_CACHE")
    candidates = [Path(env)] if env else []
    xdg = os.environ.get("XDG_CACHE_HOME")
    candidates.append((Path(xdg) if xdg else Path.home() / ".cache") / "pragmata")
    candidates.append(Path(tempfile.gettempdir()) / f"pragmata-{os.getuid() if hasattr(os, 'getuid') else 'user'}")
    for c in candidates:
        try:
            (c / "robots").mkdir(parents=True, exist_ok=True)
            if os.access(c / "robots", os.W_OK):
                return c / "robots"
        except OSError:
            continue
    raise OSError("no writable cache folder for processed robot files (set PRAGMATA_CACHE)")


def _read(path: Path, what: str, desc: RobotDescription, at: Where) -> bytes:
    if not path.is_file():
        hint = " (is its package installed?)" if str(path).startswith("package:") else ""
        raise at.error(f"robot {desc.name}: {what} {path} not found{hint}")
    return path.read_bytes()


def _parse(data: bytes, path: Path, desc: RobotDescription, at: Where) -> ET.Element:
    try:
        return ET.fromstring(data)
    except ET.ParseError as e:
        raise at.error(f"robot {desc.name}: {path} is not readable XML ({e})") from None


def composed(desc: RobotDescription) -> RobotDescription:
    """``desc`` with its mounted hands merged into one URDF (and SRDF); ``desc`` itself if it mounts none.

    The result has no ``mounts``; its ``urdf``/``srdf`` are the composed files in the cache folder.

    :raises OntologyError: for a missing or unreadable file, an unknown mount link or hand root, or a hand
        link whose name the arm already uses (at the ``pc:mountedHand`` statement's line).
    """
    if not desc.mounts:
        return desc
    arm_data = _read(desc.urdf, "URDF file", desc, desc.where("urdf"))
    arm_srdf = _read(desc.srdf, "SRDF file", desc, desc.where("srdf")) if desc.srdf is not None else None
    hands = [(m, _read(m.urdf, "hand URDF file", desc, m.at),
              _read(m.srdf, "hand SRDF file", desc, m.at) if m.srdf is not None else None) for m in desc.mounts]
    h = hashlib.sha256(VERSION.encode())
    for part in (arm_data, arm_srdf or b"", str(desc.urdf.parent).encode()):
        h.update(part)
    for m, data, srdf in hands:
        h.update(data)
        h.update(srdf or b"")
        h.update(repr((str(m.urdf.parent), m.root, m.link, m.pose)).encode())
    out = cache_dir() / "composed" / f"{desc.name}-{h.hexdigest()[:16]}"
    urdf_out, srdf_out = out / f"{desc.name}.urdf", out / f"{desc.name}.srdf"
    result = replace(desc, urdf=urdf_out, srdf=srdf_out, mounts=())
    if urdf_out.is_file() and srdf_out.is_file():
        return result

    robot = _parse(arm_data, desc.urdf, desc, desc.where("urdf"))
    _absolute_meshes(robot, desc.urdf)
    links = {el.get("name", "") for el in robot.findall("link")}
    joints = {el.get("name", "") for el in robot.findall("joint")}
    pairs: list[tuple[str, str]] = _pairs(arm_srdf, desc.srdf, desc, desc.where("srdf"), links)
    for m, data, srdf in hands:
        hand = _parse(data, m.urdf, desc, m.at)
        _absolute_meshes(hand, m.urdf)
        label = f"robot {desc.name}: pc:mountedHand"
        if m.link not in links:
            raise m.at.error(f"{label}: the arm's URDF {desc.urdf.name} has no link {m.link!r} (pc:mountLink)")
        by_name = {el.get("name", ""): el for el in hand.findall("link")}
        if m.root not in by_name:
            raise m.at.error(f"{label}: the hand's URDF {m.urdf.name} has no link {m.root!r} (pc:root)")
        children: dict[str, list[ET.Element]] = {}
        for j in hand.findall("joint"):
            children.setdefault(_attr(j, "parent", "link"), []).append(j)
        sub, todo, sub_joints = [], [m.root], []
        while todo:
            n = todo.pop(0)
            sub.append(n)
            for j in children.get(n, []):
                sub_joints.append(j)
                todo.append(_attr(j, "child", "link"))
        clash = sorted((set(sub) & links) | ({j.get("name", "") for j in sub_joints} & joints))
        if clash:
            raise m.at.error(f"{label}: the hand's {', '.join(repr(c) for c in clash)} already name parts of the "
                             f"arm's URDF {desc.urdf.name}")
        pairs += [(m.root, rigid) for rigid in _rigid(robot, m.link)]  # the flange the hand is bolted to
        mount = ET.SubElement(robot, "joint", name=f"pragmata_mount_{m.root}", type="fixed")
        rpy = [math.radians(v) for v in m.pose.rpy_deg()]
        ET.SubElement(mount, "origin", xyz=" ".join(f"{v:.9g}" for v in m.pose.p),
                      rpy=" ".join(f"{v:.9g}" for v in rpy))
        ET.SubElement(mount, "parent", link=m.link)
        ET.SubElement(mount, "child", link=m.root)
        for n in sub:
            robot.append(by_name[n])
        for j in sub_joints:
            robot.append(j)
        links |= set(sub)
        joints |= {j.get("name", "") for j in sub_joints} | {f"pragmata_mount_{m.root}"}
        pairs += _pairs(srdf, m.srdf, desc, m.at, set(sub))
    out.mkdir(parents=True, exist_ok=True)
    ET.indent(robot, space="  ")
    _write(urdf_out, f'<?xml version="1.0"?>\n<!-- composed by pragmata (kb/compose.py) from {desc.urdf} and '
           f'{", ".join(str(m.urdf) for m in desc.mounts)} -->\n' + ET.tostring(robot, encoding="unicode") + "\n")
    srdf_el = ET.Element("robot", name=desc.name)
    for a, b in dict.fromkeys(pairs):
        ET.SubElement(srdf_el, "disable_collisions", link1=a, link2=b, reason="Default")
    ET.indent(srdf_el, space="  ")
    _write(srdf_out, '<?xml version="1.0"?>\n' + ET.tostring(srdf_el, encoding="unicode") + "\n")
    return result


def _rigid(robot: ET.Element, link: str) -> list[str]:
    """``link`` and every link joined to it by fixed joints only (they move as one body)."""
    fixed = [(_attr(j, "parent", "link"), _attr(j, "child", "link")) for j in robot.findall("joint")
             if j.get("type") == "fixed"]
    group, todo = {link}, [link]
    while todo:
        n = todo.pop()
        for a, b in fixed:
            for x, y in ((a, b), (b, a)):
                if x == n and y not in group:
                    group.add(y)
                    todo.append(y)
    return sorted(group)


def _attr(el: ET.Element, child: str, key: str) -> str:
    sub = el.find(child)
    return "" if sub is None else sub.get(key, "")


def _absolute_meshes(root: ET.Element, urdf: Path) -> None:
    for mesh in root.iter("mesh"):
        mesh.set("filename", str(resolve_file(mesh.get("filename", ""), urdf)))


def _pairs(data: bytes | None, path: Path | None, desc: RobotDescription, at: Where,
           links: set[str]) -> list[tuple[str, str]]:
    if data is None or path is None:
        return []
    root = _parse(data, path, desc, at)
    return [(a, b) for el in root.iter("disable_collisions")
            if (a := el.get("link1", "")) in links and (b := el.get("link2", "")) in links]


def _write(path: Path, text: str) -> None:
    tmp = path.with_suffix(path.suffix + f".{os.getpid()}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)

