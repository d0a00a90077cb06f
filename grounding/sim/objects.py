"""Objects of the physics scene: :class:`ObjectSpec` and building them into SAPIEN.

Naming: an object's base body is called by the object's name; its other links
are ``"<object>/<link>"`` (:func:`part_name`); the floor is ``"ground"``.
Masses are spread over an object's shapes by volume; a rigid object with a
mesh gets its mass, centre of mass and inertia from trimesh
(:func:`mass_properties`), and a mesh collides as its convex hull or its
CoACD convex parts (:func:`convex_parts`, cached). SAPIEN's joint axis is
the ``x`` axis of the joint frame and its cylinders lie along ``x``; both are
rotated here so that ``kb.values`` conventions (axis in the joint frame,
cylinders along ``z``) hold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

import numpy as np
import sapien

from kb.errors import GroundingError
from kb.convex import COACD as COACD, cache_dir as cache_dir, convex_parts as convex_parts
from kb.meshes import primitive_mesh, shape_mesh, solid
from kb.pose import Pose, quat_from_axis_angle
from kb.values import Geometry, Joint, Shape

GROUND = "ground"
_X_TO_Z = Pose((0, 0, 0), quat_from_axis_angle((0, 1, 0), -math.pi / 2))  # SAPIEN cylinders lie along x


def to_sapien(pose: Pose) -> sapien.Pose:
    """``kb`` pose → ``sapien.Pose`` (both ``w x y z``)."""
    return sapien.Pose(list(pose.p), list(pose.q))


def from_sapien(pose: sapien.Pose) -> Pose:
    """``sapien.Pose`` → ``kb`` pose."""
    return Pose(tuple(float(v) for v in pose.p), tuple(float(v) for v in pose.q))  # type: ignore[arg-type]


def part_name(obj: str, link: str) -> str:
    """Name of one body of an object: the object's name for ``base``, else ``obj/link``."""
    return obj if link == "base" else f"{obj}/{link}"


@dataclass(frozen=True)
class ObjectSpec:
    """One object to place in a scene.

    :param name: unique name (no ``/``).
    :param geometry: shapes by link and joints (``kb.values.Geometry``).
    :param pose: world pose of the object frame (bottom centre, ``+z`` up).
    :param mass: total mass in kg, spread over the shapes by volume.
    :param static: tables and posts; an articulated static object has a fixed root.
    :param joint_values: initial joint values by joint name (others at ``rest``).
    :param friction: static and dynamic friction coefficient of its surfaces.
    """

    name: str
    geometry: Geometry
    pose: Pose
    mass: float = 0.2
    static: bool = False
    joint_values: Mapping[str, float] = field(default_factory=dict)
    friction: float = 0.8

    def __post_init__(self) -> None:
        if not self.name or "/" in self.name or self.name == GROUND:
            raise GroundingError(f"object name {self.name!r} must be non-empty, without '/', and not {GROUND!r}")
        if not self.geometry.shapes:
            raise GroundingError(f"object {self.name!r} has no shapes")
        if not self.static and self.mass <= 0:
            raise GroundingError(f"object {self.name!r}: mass {self.mass} must be positive")
        known = {j.name for j in self.geometry.joints}
        unknown = sorted(set(self.joint_values) - known)
        if unknown:
            raise GroundingError(f"object {self.name!r} has no joint {', '.join(map(repr, unknown))} "
                                 f"(joints: {', '.join(sorted(known)) or 'none'})")
        if not self.geometry.joints:
            stray = sorted({s.link for s in self.geometry.shapes} - {"base"})
            if stray:
                raise GroundingError(f"rigid object {self.name!r} has shapes on links {stray} but no joints")
        object.__setattr__(self, "joint_values", MappingProxyType(dict(self.joint_values)))


def shape_volume(shape: Shape) -> float:
    """Volume of a shape in m³ (a mesh's own volume if it is watertight, else its convex hull's)."""
    if shape.kind == "box":
        return float(np.prod(shape.size))
    if shape.kind == "cylinder":
        return math.pi * shape.radius**2 * shape.height
    if shape.kind == "sphere":
        return 4.0 / 3.0 * math.pi * shape.radius**3
    return float(solid(shape_mesh(shape)).volume)


def mass_properties(shapes: list[Shape], mass: float) -> tuple[Pose, tuple[float, float, float]]:
    """Centre of mass with principal axes (a pose in the body frame) and principal moments, by trimesh.

    The mass is spread uniformly over the solid volume of all shapes (a mesh
    that is not watertight counts as its convex hull).
    """
    import trimesh

    solids = [solid(shape_mesh(s)) if s.kind == "mesh" else primitive_mesh(s) for s in shapes]
    body: trimesh.Trimesh = solids[0].copy() if len(solids) == 1 else trimesh.util.concatenate(solids)  # type: ignore[assignment]
    body.density = mass / float(body.volume)
    moments, axes = trimesh.inertia.principal_axis(body.moment_inertia)
    rot = np.asarray(axes, dtype=float).T  # columns: principal axes
    if np.linalg.det(rot) < 0:
        rot[:, 2] = -rot[:, 2]
    frame = np.eye(4)
    frame[:3, :3], frame[:3, 3] = rot, np.asarray(body.center_mass)
    low = max(float(np.max(moments)) * 1e-3, 1e-9)  # PhysX wants positive moments
    return Pose.from_matrix(frame), tuple(max(float(v), low) for v in moments)  # type: ignore[return-value]


def add_shape(builder: sapien.ActorBuilder, shape: Shape, density: float,
              material: sapien.physx.PhysxMaterial) -> None:
    """Add ``shape`` as a collision shape (offset in the body frame) to an actor or link builder.

    A mesh becomes its convex hull or its convex parts (:func:`convex_parts`),
    whose vertices are in the body frame already.
    """
    if shape.kind == "box":
        builder.add_box_collision(to_sapien(shape.offset), [s / 2 for s in shape.size], material, density)
    elif shape.kind == "cylinder":
        builder.add_cylinder_collision(to_sapien(shape.offset * _X_TO_Z), shape.radius, shape.height / 2,
                                       material, density)
    elif shape.kind == "sphere":
        builder.add_sphere_collision(to_sapien(shape.offset), shape.radius, material, density)
    else:
        for part in convex_parts(shape):
            builder.add_convex_collision_from_file(str(part), sapien.Pose(), [1.0, 1.0, 1.0], material, density)


def axis_frame(axis: tuple[float, float, float]) -> Pose:
    """A rotation taking ``+x`` (SAPIEN's joint axis) onto ``axis``."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    helper = np.array([0.0, 0.0, 1.0]) if abs(a[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    b = np.cross(helper, a)
    b /= np.linalg.norm(b)
    c = np.cross(a, b)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2] = a, b, c
    return Pose.from_matrix(m)


def build_articulation(scene: sapien.Scene, spec: ObjectSpec, density: float,
                       material: sapien.physx.PhysxMaterial) -> sapien.physx.PhysxArticulation:
    """Build an articulated object: links named ``obj/link``, joints with limits and spring drives."""
    geom = spec.geometry
    builder = scene.create_articulation_builder()
    links: dict[str, object] = {}

    def make(link: str, parent: object | None, joint: Joint | None) -> None:
        lb = builder.create_link_builder(parent)  # type: ignore[arg-type]
        lb.set_name(part_name(spec.name, link))
        shapes = [s for s in geom.shapes if s.link == link]
        for s in shapes:
            add_shape(lb, s, density, material)
        if not shapes:
            lb.set_mass_and_inertia(0.01, sapien.Pose(), [1e-6, 1e-6, 1e-6])
        if joint is not None:
            lb.set_joint_name(joint.name)
            frame = axis_frame(joint.axis)
            kind = "prismatic" if joint.kind == "prismatic" else "revolute_unwrapped"
            lb.set_joint_properties(kind, [[joint.lower, joint.upper]], to_sapien(joint.origin * frame),
                                    to_sapien(frame), friction=0.0, damping=0.0)
        links[link] = lb

    make("base", None, None)
    pending = list(geom.joints)
    while pending:
        ready = [j for j in pending if j.parent in links]
        if not ready:
            raise GroundingError(f"object {spec.name!r}: joints {[j.name for j in pending]} "
                                 f"hang from unknown links")
        for j in ready:
            make(j.child, links[j.parent], j)
            pending.remove(j)
    builder.set_initial_pose(to_sapien(spec.pose))
    art = builder.build(fix_root_link=spec.static)
    art.set_name(spec.name)
    values = {j.name: spec.joint_values.get(j.name, j.rest) for j in geom.joints}
    for j in geom.joints:
        joint = art.find_joint_by_name(j.name)
        joint.set_drive_property(j.stiffness, j.damping, 1e6, "force")
        joint.set_drive_target(j.rest)
    art.set_qpos(np.array([values[a.name] for a in art.get_active_joints()], dtype=np.float32))
    return art
