"""Small object geometries and tool poses shared by the grounding tests."""

from __future__ import annotations

from kb.pose import Pose
from kb.values import Geometry, Joint, Shape

TABLE_TOP = 0.75


def table_geometry(size: tuple[float, float] = (0.6, 1.2)) -> Geometry:
    """A table whose top is at ``TABLE_TOP``; its frame is on the floor under the top's centre."""
    return Geometry((
        Shape("box", Pose((0, 0, TABLE_TOP - 0.025)), size=(size[0], size[1], 0.05)),
        Shape("box", Pose((0, 0, (TABLE_TOP - 0.05) / 2)), size=(0.08, 0.08, TABLE_TOP - 0.05)),
    ))


def bottle_geometry(radius: float = 0.03, height: float = 0.2) -> Geometry:
    """A bottle-like cylinder standing on its frame."""
    return Geometry((Shape("cylinder", Pose((0, 0, height / 2)), radius=radius, height=height),))


def box_geometry(size: tuple[float, float, float]) -> Geometry:
    return Geometry((Shape("box", Pose((0, 0, size[2] / 2)), size=size),))


def dispenser_geometry() -> Geometry:
    """A pump dispenser: a body with a spring-loaded prismatic pump on top."""
    return Geometry(
        (
            Shape("box", Pose((0, 0, 0.1)), size=(0.1, 0.1, 0.2)),
            Shape("cylinder", Pose((0, 0, 0.04)), radius=0.015, height=0.08, link="pump"),
        ),
        (Joint("pump_joint", "prismatic", "base", "pump", origin=Pose((0, 0, 0.2)), axis=(0, 0, 1),
               lower=-0.03, upper=0.0, rest=0.0, stiffness=200.0, damping=5.0),),
    )


def shear_geometry() -> Geometry:
    """A hedge shear lying flat: a 0.45 m base handle along +x and a blade handle beside it,
    both on the table, hinged at the frame's origin about +z (0 = closed, negative = open)."""
    return Geometry(
        (
            Shape("box", Pose((0.225, 0, 0.02)), size=(0.45, 0.03, 0.04)),
            Shape("box", Pose((0.225, 0, 0.02)), size=(0.45, 0.03, 0.04), link="blade"),
        ),
        (Joint("hinge", "revolute", "base", "blade", origin=Pose((0, 0, 0.0)), axis=(0, 0, 1),
               lower=-1.2, upper=0.0, rest=-0.4, damping=0.5),),
    )


def top_grasp(x: float, y: float, z: float, yaw_deg: float = 0.0) -> Pose:
    """Tool pose pointing straight down (approach −z) at ``(x, y, z)``."""
    return Pose.from_xyz_rpy((x, y, z), (180, 0, yaw_deg))


def side_grasp(x: float, y: float, z: float, yaw_deg: float = 0.0) -> Pose:
    """Tool pose approaching horizontally along ``yaw_deg`` (0 = +x), fingers opening horizontally."""
    return Pose.from_xyz_rpy((x, y, z), (0, 0, yaw_deg)) * Pose.from_xyz_rpy((0, 0, 0), (0, 90, 0))
