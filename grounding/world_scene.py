"""From the world graph to the geometric layer: object specs and the robot model.

:func:`object_specs` turns every present object of ``kb.world`` into an
:class:`~grounding.sim.ObjectSpec`: its geometry (``pc:shape``/``pc:joint`` of
its class), world pose, mass, ``pc:static`` and joint values. An instance of
``_object`` with a pose but no geometry is bad data (:class:`GroundingError`
naming it); instances without a pose (contents, manipulators, a cut ribbon)
are not present geometrically and are skipped.

:func:`load_robot` loads the robot the kb describes (``pc:urdf`` relative to
:data:`grounding.robots.ROBOT_DIR`) and checks that its manipulators are the
ones the kb names.
"""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import Iterator

from kb import KnowledgeBase
from kb.errors import GroundingError, OntologyError

from .robots import ROBOT_DIR
from .sim import ROBOTS, ObjectSpec, RobotDescription, RobotModel

__all__ = ["load_robot", "object_specs", "robot_of"]

OBJECT = "_object"
MANIPULATOR = "_manipulator"


def object_specs(kb: KnowledgeBase) -> tuple[ObjectSpec, ...]:
    """Every object of the world that has a pose, as an object spec (sorted by name).

    :raises GroundingError: for an object with a pose but no geometry, or bad geometry, naming it.
    """
    world = kb.world
    out = []
    for name, cls in world.classes().items():
        if MANIPULATOR in kb.ancestors(cls) or not world.has_pose(name):
            continue
        geometry = kb.get_prop(name, "geometry", default=None)
        if geometry is None:
            if OBJECT in kb.ancestors(cls):
                raise GroundingError(f"object {name!r} (a {cls}) has no geometry: its class and its ancestors "
                                     f"({', '.join(kb.ancestors(cls))}) state no pc:shape, so it cannot be put "
                                     "into the simulation")
            continue
        static = bool(kb.get_prop(name, "static", default=False))
        mass = float(kb.get_prop(name, "mass", default=0.2))
        try:
            out.append(ObjectSpec(name, geometry, world.pose(name), mass=mass, static=static,
                                  joint_values=world.joint_values(name)))
        except GroundingError as e:
            raise GroundingError(f"object {name!r} (a {cls}): {e}") from None
    return tuple(out)


def robot_of(kb: KnowledgeBase, robot: str | None = None) -> str:
    """The robot acting: ``robot`` if given (it must match the world's), else the world's.

    :raises GroundingError: when the world has no robot and none is given, or they differ.
    """
    have = kb.world.robot()
    if robot is None:
        if have is None:
            raise GroundingError("the world has no robot: name one in the scene file ('robot: justin') "
                                 "or with --robot")
        return have
    if have is not None and have != robot:
        raise GroundingError(f"the world was loaded for robot {have!r}, not {robot!r}; load the scene with "
                             f"robot={robot!r}")
    return robot


@contextlib.contextmanager
def _registered(desc: RobotDescription) -> Iterator[None]:
    """Make ``desc`` known to :data:`ROBOTS` while a model of it is built (then restore)."""
    before = ROBOTS.get(desc.name)
    ROBOTS[desc.name] = desc
    try:
        yield
    finally:
        if before is None:
            ROBOTS.pop(desc.name, None)
        else:
            ROBOTS[desc.name] = before


def load_robot(kb: KnowledgeBase, name: str) -> RobotModel:
    """The kinematic model of robot ``name`` as the kb describes it.

    A robot of the registry (:data:`grounding.sim.ROBOTS`) whose files the kb
    names is loaded from there; a robot whose ``pc:urdf`` names another file is
    loaded from that file (home configuration: the registry's if known, else zeros).

    :raises GroundingError: for an unknown robot, a URDF that does not load (naming the file),
        or manipulators that differ between the kb and the URDF.
    """
    try:
        info = kb.robot(name)
    except OntologyError as e:
        raise GroundingError(f"robot {name!r}: {e}") from None
    urdf = Path(info.urdf) if Path(info.urdf).is_absolute() else ROBOT_DIR / info.urdf
    srdf_text = info.srdf or Path(info.urdf).with_suffix(".srdf").name
    srdf = Path(srdf_text) if Path(srdf_text).is_absolute() else ROBOT_DIR / srdf_text
    arms = tuple(m.name for m in info.manipulators)
    known = ROBOTS.get(name)
    try:
        if known is not None and Path(known.urdf).resolve() == urdf.resolve():
            model = RobotModel(name)
        else:
            homes = {a: tuple(known.home[a]) if known is not None and a in known.home else (0.0,) * 7
                     for a in arms}
            try:
                desc = RobotDescription(name, urdf, srdf, arms, homes)
            except ValueError as e:
                raise GroundingError(f"robot {name!r} ({urdf}): {e}") from None
            with _registered(desc):
                model = RobotModel(name)
    except GroundingError as e:
        text = str(e)
        raise GroundingError(text if name in text else f"robot {name!r}: {text}") from None
    if set(model.arms) != set(arms):
        raise GroundingError(f"robot {name!r}: the kb names manipulators {', '.join(arms) or 'none'}, its URDF "
                             f"{urdf} has {', '.join(model.arms) or 'none'}")
    return model
