"""The checks of a robot description: one set, called by ``pragmata lint`` and before a run.

:func:`robot_problems` is what lint reports for one robot of the kb, each
problem a :class:`kb.errors.RobotError` with a ``kind`` and the Turtle file
and line of the statement at fault:

1. the description's form (:func:`kb.robots.read_robot`: statements present,
   numbers, a manipulator class with a known hand type — a misspelt one gets
   the nearest known names —, operations the robots provide);
2. the description against its URDF and SRDF (:func:`grounding.robots.prepare.check`:
   links, chain, home length and limits, gripper joints and their values,
   finger links, fixed joints);
3. the hand measured on the URDF by forward kinematics (:func:`hand_problems`,
   :mod:`grounding.robots.measure`): the tool frame lies between the finger
   pads, and the measured opening and tcp inset agree with the hand type's
   (within :data:`HAND_TOLERANCE`; a hand type ``pc:measuredOn`` this robot
   agrees by definition);
4. the home configuration free of self-collision (:func:`home_collisions`),
   with the collision checker grounding uses (:class:`grounding.sim.collision.CollisionWorld`
   on the processed URDF, the SRDF's disabled pairs applied).

:func:`require_robot` raises the first of these; a run calls it before it
plans, so a robot that cannot work is refused as a robot, never blamed on an
object later. The self-collision check loads the robot into the simulator's
collision library; its outcome is cached beside the processed files (keyed
by their content, the homes and the open gripper values), so linting an
unchanged robot again does not import the simulator.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import TYPE_CHECKING

from kb.errors import GroundingError, OntologyError, RobotError
from kb.robots import RobotDescription

from .measure import measure_hand
from .prepare import check as check_urdf, prepare

if TYPE_CHECKING:
    from kb import KnowledgeBase

    from ..sim.robot import RobotModel

__all__ = ["HAND_TOLERANCE", "description_problems", "hand_problems", "home_collisions", "lint_robots",
           "require_robot", "robot_problems"]

CHECK_VERSION = "1"
"""Bump when the self-collision check changes: it is part of its cache key."""
HAND_TOLERANCE = 0.001
"""How far (m) a measured opening or tcp inset may differ from the hand type's before lint calls it wrong."""


def robot_problems(kb: "KnowledgeBase", name: str) -> list[RobotError]:
    """Every problem of robot ``name`` (module docstring), in the order the checks build on each other:
    a description that cannot be read is not checked against its URDF, one that does not fit its URDF
    is not loaded for the collision check."""
    try:
        desc = kb.robot(name)
    except RobotError as e:
        return [e]
    return description_problems(kb, desc)


def description_problems(kb: "KnowledgeBase", desc: RobotDescription, model: "RobotModel | None" = None
                         ) -> list[RobotError]:
    """The problems of a description that was read (steps 2 to 4 of the module docstring); each step
    only if the ones before found nothing. ``model``: the robot's loaded model, if there is one."""
    return check_urdf(desc) or hand_problems(kb, desc) or home_collisions(desc, model)


def require_robot(kb: "KnowledgeBase", desc: RobotDescription, model: "RobotModel | None" = None) -> None:
    """Raise the first problem of ``desc`` (:func:`description_problems`).

    :raises RobotError: at the Turtle file and line of the statement at fault.
    """
    errors = [p for p in description_problems(kb, desc, model) if p.severity == "error"]
    if errors:
        raise errors[0]


def hand_problems(kb: "KnowledgeBase", desc: RobotDescription) -> list[RobotError]:
    """Per manipulator: its hand cannot be measured, its tool frame is not between the finger pads
    (``tcp_not_between_pads``, at ``pc:tcp``), or the measured opening (``opening_mismatch``, at
    ``pc:gripperJoint``) or tcp inset (``tcp_inset_mismatch``, at ``pc:tcp``) differs from its hand type's."""
    out: list[RobotError] = []
    for arm in desc.arms:
        label = f"robot {desc.name}, manipulator {arm.name}"
        try:
            m = measure_hand(desc, arm.name)
        except RobotError as e:
            out.append(e)
            continue
        if not m.tcp_between:
            centre = " ".join(f"{v:.4g}" for v in m.pad_centre)
            out.append(arm.at("tcp").error(f"{label}: the tool frame (pc:tcp {arm.tcp}) does not lie between the "
                                           f"finger pads; their centre is at {centre} in it", "tcp_not_between_pads",
                                           desc.name))
            continue
        try:
            spec = kb.hand_spec(arm.hand)
        except OntologyError as e:
            out.append(RobotError(f"{label}: hand type {arm.hand}: {e.message}", kind="hand_type", robot=desc.name,
                                  path=e.path, line=e.line))
            continue
        where = kb.classes[arm.hand].file if arm.hand in kb.classes else None
        for key, what, measured, stated, kind in (
                ("gripperJoint", "opening", m.opening, spec.max_opening, "opening_mismatch"),
                ("tcp", "tcp inset", m.tcp_inset, spec.tcp_inset, "tcp_inset_mismatch")):
            if abs(measured - stated) > HAND_TOLERANCE:
                out.append(arm.at(key).error(
                    f"{label}: the hand measures a {what} of {measured * 1000:.1f} mm on the URDF, its hand type "
                    f"{arm.hand} ({where.name if where else 'the ontology'}) says {stated * 1000:.1f} mm", kind,
                    desc.name))
    return out


def _cache_file(desc: RobotDescription) -> Path:
    prepared = prepare(desc)
    h = hashlib.sha256(repr([CHECK_VERSION] + [(a.name, a.home, [(g.name, g.open) for g in a.gripper])
                                              for a in desc.arms]).encode())
    return prepared.urdf.parent / f"home-{h.hexdigest()[:16]}.json"


def home_collisions(desc: RobotDescription, model: "RobotModel | None" = None) -> list[RobotError]:
    """One problem per manipulator whose home configuration (hands open) has two robot links in collision,
    at its ``pc:home`` line, naming the pairs. Contact with the ground is not checked (the scene places
    the robot). The outcome is cached (module docstring).

    :param model: the robot's loaded model (built here if not given and the cache has no answer).
    """
    cache = _cache_file(desc)
    pairs: list[list[str]] | None = None
    if cache.is_file():
        try:
            pairs = json.loads(cache.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            pairs = None
    if pairs is None:
        pairs = _self_collisions(desc, model)
        tmp = cache.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(json.dumps(pairs), encoding="utf-8")
        os.replace(tmp, cache)
    out = []
    for arm in desc.arms:
        links = set(_arm_links(desc, arm.name))
        mine = [(a, b) for a, b in pairs if a in links or b in links]
        if mine:
            text = ", ".join(f"{a} with {b}" for a, b in mine[:3]) + (f" (and {len(mine) - 3} more)" if len(mine) > 3
                                                                       else "")
            out.append(arm.at("home").error(f"robot {desc.name}, manipulator {arm.name}: the home configuration "
                                            f"is in self-collision: {text}", "home_collision", desc.name))
    return out


def _arm_links(desc: RobotDescription, arm: str) -> tuple[str, ...]:
    return prepare(desc).chains[arm].links


def _self_collisions(desc: RobotDescription, model: "RobotModel | None") -> list[list[str]]:
    """Pairs of robot links that collide with every arm at home and every hand open (sorted)."""
    from ..sim.collision import CollisionWorld
    from ..sim.robot import RobotModel

    try:
        m = model if model is not None else RobotModel(desc)
        world = CollisionWorld(m)
    except GroundingError as e:
        raise desc.where("urdf").error(f"robot {desc.name}: {e}", "unloadable", desc.name) from None
    links = set(m.link_names)
    res = world.check(m.home_values())
    return sorted([a, b] for a, b in res.pairs if a in links and b in links)


def lint_robots(kb: "KnowledgeBase") -> list[RobotError]:
    """:func:`robot_problems` of every robot of the kb, robot by robot.

    A URDF in a ``package://`` folder that is not installed is a warning for a robot of the packaged
    ontology (an optional extra such as example-robot-data), an error for any other robot.
    """
    from kb.ontology import PACKAGED_ONTOLOGY

    out: list[RobotError] = []
    for name in sorted(kb.robots()):
        for e in robot_problems(kb, name):
            e.robot = e.robot or name
            if e.kind == "missing_package" and e.path is not None and \
                    Path(e.path).resolve().is_relative_to(Path(PACKAGED_ONTOLOGY).resolve()):
                e.severity = "warning"
            out.append(e)
    return out
