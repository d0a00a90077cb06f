"""From the world graph to the geometric layer: object specs and the robot model.

:func:`object_specs` turns every present object of ``kb.world`` into an
:class:`~grounding.sim.ObjectSpec`: its geometry (``pc:shape``/``pc:joint`` of
its class), world pose, mass, ``pc:static`` and joint values. An instance of
``_object`` with a pose but no geometry is bad data (:class:`GroundingError`
naming it); instances without a pose (contents, manipulators, a cut ribbon)
are not present geometrically and are skipped.

:func:`load_robot` builds the kinematic model of the robot the kb describes
(:mod:`kb.robots`: its URDF/SRDF, base pose and manipulators); every robot is
loaded through this one path. Models are cached per description: a robot
described the same way is loaded once per process.
"""

from __future__ import annotations

import dataclasses
import functools

from kb import KnowledgeBase
from kb.errors import GroundingError, OntologyError
from kb.robots import RobotDescription

from .sim import ObjectSpec, RobotModel

__all__ = ["load_robot", "model_of", "object_specs", "robot_description", "robot_of"]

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


@functools.lru_cache(maxsize=8)
def model_of(description: RobotDescription) -> RobotModel:
    """The kinematic model of a robot description (cached: descriptions are frozen values)."""
    return RobotModel(description)


def robot_description(kb: KnowledgeBase, name: str) -> RobotDescription:
    """Robot ``name`` as the kb describes it, standing where the world puts it (a scene's ``robot_pose``).

    :raises GroundingError: for a robot the kb does not know.
    :raises OntologyError: for a malformed description (Turtle file and line).
    """
    try:
        desc = kb.robot(name)
    except OntologyError as e:
        if e.path is not None:
            raise
        raise GroundingError(f"robot {name!r}: {e}") from None
    base = kb.world.robot_base() if kb.world.robot() == name else None
    return desc if base is None else dataclasses.replace(desc, base=base)


def load_robot(kb: KnowledgeBase, name: str) -> RobotModel:
    """The kinematic model of robot ``name`` as the kb describes it (see :func:`robot_description`).

    :raises GroundingError: for a robot the kb does not know.
    :raises OntologyError: for a description that does not fit its URDF (Turtle file and line).
    """
    return model_of(robot_description(kb, name))
