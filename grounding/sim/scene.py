"""The physics scene: a robot and objects in a CPU-only SAPIEN scene.

Build one from :class:`ObjectSpec` values (``kb.values.Geometry`` + pose)::

    sim = SimScene("justin", [ObjectSpec("table", table_geom, Pose((0.7, 0, 0)), static=True),
                              ObjectSpec("bottle", bottle_geom, Pose((0.6, -0.2, 0.75)), mass=0.3)])

Rigid objects become actors (static or dynamic); objects whose geometry has
joints become articulations (fixed root if ``static``) whose prismatic and
revolute joints carry their limits and, when ``Joint.stiffness > 0``, a spring
drive back to ``Joint.rest`` (a pump returns up by itself).

Naming: an object's base body is called by the object's name; its other links
are ``"<object>/<link>"``; robot links keep their URDF names; the floor is
``"ground"``. These are the names collision and contact reports use.

Robot links have gravity disabled (ideal gravity compensation), so the PD
joint drives only fight contact and payload forces. The scene also records
which object each hand holds (:class:`Attachment`), set by
:mod:`grounding.sim.execute`'s ``bind``/``release`` and read by collision
checking and motion planning.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Iterable, Mapping

import numpy as np
import sapien

from kb.errors import GroundingError
from kb.pose import Pose
from kb.robots import MOBILE_BASE

from ..physics import PHYSICS, Physics
from .objects import (GROUND, ObjectSpec, add_shape, build_articulation, from_sapien, mass_properties, part_name,
                      shape_volume, to_sapien)
from .robot import JointValues, RobotModel, load_articulation

__all__ = ["GROUND", "PHYSICS", "Attachment", "ObjectSpec", "Physics", "SimScene", "Snapshot", "from_sapien",
           "part_name", "to_sapien"]


@dataclass(frozen=True)
class Attachment:
    """An object held by a hand.

    :param obj: the object.
    :param arm: the hand's manipulator.
    :param relative: pose of the held link in the tool frame (the object frame for ``base``).
    :param constrained: whether a grasp constraint holds it (see :meth:`SimScene.attach`).
    :param link: the link the hand holds (a shear's second handle: its blade link).
    """

    obj: str
    arm: str
    relative: Pose
    constrained: bool = False
    link: str = "base"


#: stiffness, damping and force limit of a mobile base's joint drives: the whole robot hangs on them
#: (measured on the PR2 along a 2.7 m drive at 1 m/s: tracking error below 1 cm)
BASE_DRIVE = (2.0e5, 2.0e4, 1.0e5)


class SimScene:
    """A SAPIEN CPU scene holding one robot (by registry name) and named objects.

    :param robot: a :class:`RobotModel` or the name of a robot of the packaged ontology.
    :param objects: objects to add.
    :param timestep: physics step in seconds (default 1/480 s; ``physics`` gives it otherwise).
    :param physics: rate, solver and settling rule (default: :data:`PHYSICS` ``["fine"]`` at ``timestep``).
        The solver is chosen when the scene is made; SAPIEN's global default is left as it was.
    :param ground: add the floor plane at ``z = 0``.
    :param finger_friction: friction coefficient of the finger links.
    :param arm_drive: ``(stiffness, damping)`` of the arm joint drives.
    """

    def __init__(self, robot: RobotModel | str, objects: Iterable[ObjectSpec] = (), *,
                 timestep: float = 1.0 / 480.0, ground: bool = True, finger_friction: float = 1.5,
                 arm_drive: tuple[float, float] = (4000.0, 400.0), physics: Physics | None = None) -> None:
        self.robot = robot if isinstance(robot, RobotModel) else RobotModel(robot)
        self.physics = physics or Physics()
        timestep = self.physics.timestep if physics is not None else timestep
        config = sapien.physx.get_scene_config()
        default_tgs = config.enable_tgs
        config.enable_tgs = self.physics.tgs  # read when the system is made
        sapien.physx.set_scene_config(config)
        try:
            system = sapien.physx.PhysxCpuSystem()
        finally:
            config.enable_tgs = default_tgs
            sapien.physx.set_scene_config(config)
        self.scene = sapien.Scene([system])
        self.scene.set_timestep(timestep)
        self.timestep = timestep
        if ground:
            self.scene.add_ground(0, render=False)
        urdf = self.robot.urdf
        self.articulation = load_articulation(self.scene, urdf, self.robot.physics_srdf, fingers=self.robot.finger_link_names,
                                              finger_friction=finger_friction)
        for link in self.articulation.get_links():
            link.disable_gravity = True
        self._free_iterations = self.articulation.solver_position_iterations  # SAPIEN's default
        self._joints = {j.name: j for j in self.articulation.get_active_joints()}
        self._joint_order = [j.name for j in self.articulation.get_active_joints()]
        if tuple(self._joint_order) != self.robot.joint_names:
            raise GroundingError(f"{urdf}: joint order differs between two loads of robot {self.robot.name!r}")
        for m in self.robot.manipulators.values():
            stiffness, damping, force = (*arm_drive, 1000.0) if m.name != MOBILE_BASE else BASE_DRIVE
            for j in m.joints:
                self._joints[j].set_drive_property(stiffness, damping, force, "force")
            for j in m.finger_joints:
                self._joints[j].set_drive_property(2000.0, 100.0, 20.0, "force")
        self._specs: dict[str, ObjectSpec] = {}
        self._actors: dict[str, sapien.Entity] = {}
        self._arts: dict[str, sapien.physx.PhysxArticulation] = {}
        self._held: dict[str, Attachment] = {}
        self._grasp_drives: dict[str, sapien.physx.PhysxDriveComponent] = {}
        self.set_robot_values(self.robot.home_values())
        for spec in objects:
            self.add_object(spec)

    # -- objects ---------------------------------------------------------------------
    @property
    def attachments(self) -> Mapping[str, Attachment]:
        """Held objects by arm name (read-only; see :meth:`attach` / :meth:`detach`)."""
        return MappingProxyType(self._held)

    @property
    def objects(self) -> tuple[str, ...]:
        return tuple(self._specs)

    def spec(self, name: str) -> ObjectSpec:
        """The spec an object was built from (its pose there is the initial one)."""
        self._check(name)
        return self._specs[name]

    def _check(self, name: str) -> None:
        if name not in self._specs:
            raise GroundingError(f"no object {name!r} in the scene (objects: {', '.join(self._specs) or 'none'})")

    def add_object(self, spec: ObjectSpec) -> None:
        """Build ``spec`` into the scene."""
        if spec.name in self._specs:
            raise GroundingError(f"object {spec.name!r} is already in the scene")
        volume = sum(shape_volume(s) for s in spec.geometry.shapes)
        density = (spec.mass / volume) if spec.mass > 0 else 1000.0
        material = sapien.physx.PhysxMaterial(spec.friction, spec.friction, 0.0)
        if spec.geometry.articulated:
            self._arts[spec.name] = build_articulation(self.scene, spec, density, material)
        else:
            builder = self.scene.create_actor_builder()
            for s in spec.geometry.shapes:
                add_shape(builder, s, density, material)
            if not spec.static and any(s.kind == "mesh" for s in spec.geometry.shapes):
                cmass, inertia = mass_properties(list(spec.geometry.shapes), spec.mass)
                builder.set_mass_and_inertia(spec.mass, to_sapien(cmass), list(inertia))
            builder.set_initial_pose(to_sapien(spec.pose))
            self._actors[spec.name] = builder.build_static(spec.name) if spec.static else builder.build(spec.name)
        self._specs[spec.name] = spec

    def remove_object(self, name: str) -> None:
        """Take an object out of the scene (and out of any hand)."""
        self._check(name)
        for arm in [a for a, att in self.attachments.items() if att.obj == name]:
            self.detach(arm)
        if name in self._arts:
            self.scene.remove_articulation(self._arts.pop(name))
        else:
            self.scene.remove_actor(self._actors.pop(name))
        del self._specs[name]

    def is_articulated(self, name: str) -> bool:
        self._check(name)
        return name in self._arts

    def get_pose(self, name: str) -> Pose:
        """World pose of an object's frame (its base link for articulations)."""
        self._check(name)
        if name in self._arts:
            return from_sapien(self._arts[name].get_root_pose())
        return from_sapien(self._actors[name].get_pose())

    def set_pose(self, name: str, pose: Pose) -> None:
        """Teleport an object (velocities are zeroed)."""
        self._check(name)
        if name in self._arts:
            art = self._arts[name]
            art.set_root_pose(to_sapien(pose))
            art.set_root_linear_velocity([0, 0, 0])
            art.set_root_angular_velocity([0, 0, 0])
            art.set_qvel(np.zeros(art.dof, dtype=np.float32))
            return
        entity = self._actors[name]
        entity.set_pose(to_sapien(pose))
        body = entity.find_component_by_type(sapien.physx.PhysxRigidDynamicComponent)
        if body is not None and not body.kinematic:
            body.set_linear_velocity([0, 0, 0])
            body.set_angular_velocity([0, 0, 0])

    def link_pose(self, name: str, link: str) -> Pose:
        """World pose of one link of an object (``base`` = the object frame)."""
        self._check(name)
        if link == "base" or name not in self._arts:
            if link != "base":
                raise GroundingError(f"rigid object {name!r} has only the link 'base', not {link!r}")
            return self.get_pose(name)
        for lk in self._arts[name].get_links():
            if lk.name == part_name(name, link):
                return from_sapien(lk.entity_pose)
        raise GroundingError(f"object {name!r} has no link {link!r} (links: {', '.join(self._specs[name].geometry.links)})")

    def joint_values(self, name: str) -> dict[str, float]:
        """Current joint values of an articulated object by joint name (empty for rigid ones)."""
        self._check(name)
        if name not in self._arts:
            return {}
        art = self._arts[name]
        return {j.name: float(v) for j, v in zip(art.get_active_joints(), art.get_qpos())}

    def set_joint_values(self, name: str, values: Mapping[str, float]) -> None:
        """Teleport joints of an articulated object (velocities zeroed; springs keep their rest target)."""
        art = self._art(name)
        q = self.joint_values(name)
        for k, v in values.items():
            if k not in q:
                raise GroundingError(f"object {name!r} has no joint {k!r} (joints: {', '.join(q)})")
            q[k] = float(v)
        art.set_qpos(np.array([q[j.name] for j in art.get_active_joints()], dtype=np.float32))
        art.set_qvel(np.zeros(art.dof, dtype=np.float32))

    def drive_joints(self, name: str, targets: Mapping[str, float], *, stiffness: float = 500.0,
                     damping: float = 50.0, force_limit: float = 100.0) -> None:
        """Drive joints of an articulated object towards ``targets`` (a motor instead of the spring)."""
        art = self._art(name)
        for k, v in targets.items():
            joint = art.find_joint_by_name(k)
            if joint is None:
                raise GroundingError(f"object {name!r} has no joint {k!r}")
            joint.set_drive_property(stiffness, damping, force_limit, "force")
            joint.set_drive_target(float(v))

    def _art(self, name: str) -> sapien.physx.PhysxArticulation:
        self._check(name)
        if name not in self._arts:
            raise GroundingError(f"object {name!r} is rigid; it has no joints")
        return self._arts[name]

    def body(self, name: str) -> sapien.physx.PhysxRigidBaseComponent:
        """The physics body called ``name`` (object, ``obj/link`` or robot link)."""
        obj, _, link = name.partition("/")
        if obj in self._actors and not link:
            return self._actors[obj].find_component_by_type(sapien.physx.PhysxRigidBaseComponent)
        if obj in self._arts:
            for lk in self._arts[obj].get_links():
                if lk.name == part_name(obj, link or "base"):
                    return lk
        for lk in self.articulation.get_links():
            if lk.name == name:
                return lk
        raise GroundingError(f"no body {name!r} in the scene")

    # -- robot -----------------------------------------------------------------------
    def robot_values(self) -> dict[str, float]:
        """All robot joint values by name."""
        return self.robot.values_of(self.articulation.get_qpos())

    def set_robot_values(self, values: Mapping[str, float], *, drive: bool = True) -> None:
        """Teleport robot joints by name (velocities zeroed); with ``drive`` the drive targets follow."""
        q = self.robot.full_qpos(values, base=self.articulation.get_qpos())
        self.articulation.set_qpos(q.astype(np.float32))
        self.articulation.set_qvel(np.zeros(len(q), dtype=np.float32))
        if drive:
            for name in values:
                self._joints[name].set_drive_target(float(q[self.robot.indices([name])[0]]))

    def arm_q(self, arm: str) -> np.ndarray:
        """Current joint values of one arm (root to tip)."""
        m = self.robot.arm(arm)
        return np.asarray(self.articulation.get_qpos(), dtype=float)[self.robot.indices(m.joints)]

    def set_arm_q(self, arm: str, q: JointValues) -> None:
        """Teleport one arm (and its drive targets)."""
        m = self.robot.arm(arm)
        self.set_robot_values(dict(zip(m.joints, (float(v) for v in q))))

    def opening(self, arm: str) -> float:
        """Current gap between the fingers of ``arm``'s hand (metres)."""
        m = self.robot.arm(arm)
        q = np.asarray(self.articulation.get_qpos(), dtype=float)[self.robot.indices(m.finger_joints)]
        return m.opening_of(q)

    def set_opening(self, arm: str, opening: float) -> None:
        """Teleport the fingers to a gap of ``opening`` metres."""
        m = self.robot.arm(arm)
        self.set_robot_values(dict(zip(m.finger_joints, m.fingers_for(opening))))

    def joint(self, name: str) -> sapien.physx.PhysxArticulationJoint:
        """The robot's SAPIEN joint called ``name``."""
        try:
            return self._joints[name]
        except KeyError:
            raise GroundingError(f"robot {self.robot.name!r} has no joint {name!r}") from None

    def tcp_pose(self, arm: str) -> Pose:
        """World pose of ``arm``'s tool frame in the physics scene (measured, not commanded)."""
        return from_sapien(self.body(self.robot.arm(arm).tcp_link).entity_pose)

    # -- holding -----------------------------------------------------------------------
    def attach(self, arm: str, obj: str, *, constrained: bool, link: str = "base") -> Attachment:
        """Record that ``arm`` holds ``link`` of ``obj`` at their current relative pose.

        With ``constrained``, a SAPIEN drive (``scene.create_drive``) between
        the palm and that link, stiff in all six directions (1e5 N/m,
        1e4 N·m/rad), keeps that relative pose in the physics. Two hands may
        hold different links of one object (a shear's two handles).
        """
        m = self.robot.arm(arm)
        self._check(obj)
        if arm in self.attachments:
            raise GroundingError(f"{arm} already holds {self.attachments[arm].obj!r}")
        held_by = [a.arm for a in self.attachments.values() if a.obj == obj and a.link == link]
        if held_by:
            raise GroundingError(f"{part_name(obj, link)!r} is already held by {held_by[0]}")
        if self._specs[obj].static:
            raise GroundingError(f"cannot attach static object {obj!r}")
        held = self.link_pose(obj, link)
        att = Attachment(obj, arm, self.tcp_pose(arm).inv() * held, constrained, link)
        if constrained:
            palm = self.body(m.hand_links[0])
            in_palm = from_sapien(palm.entity_pose).inv() * held
            body = self.body(part_name(obj, link))
            drive = self.scene.create_drive(palm, to_sapien(in_palm), body, sapien.Pose())
            for axis in ("x", "y", "z"):
                getattr(drive, f"set_drive_property_{axis}")(1e5, 1e3)
            drive.set_drive_property_twist(1e4, 1e2)
            drive.set_drive_property_swing(1e4, 1e2)
            drive.set_drive_target(sapien.Pose())
            self._grasp_drives[arm] = drive
        self._held[arm] = att
        self.articulation.set_solver_position_iterations(self.physics.holding_iterations)
        return att

    def remeasure(self, arm: str) -> Attachment | None:
        """Re-record the held object's pose in ``arm``'s tool frame (after the fingers settled)."""
        att = self._held.get(arm)
        if att is None:
            return None
        rel = self.tcp_pose(arm).inv() * self.link_pose(att.obj, att.link)
        att = Attachment(att.obj, arm, rel, att.constrained, att.link)
        self._held[arm] = att
        return att

    def detach(self, arm: str) -> Attachment | None:
        """Forget what ``arm`` holds and remove its grasp constraint; return the old attachment."""
        drive = self._grasp_drives.pop(arm, None)
        if drive is not None:
            drive.entity.remove_component(drive)
        att = self._held.pop(arm, None)
        if not self._held:
            self.articulation.set_solver_position_iterations(self._free_iterations)
        return att

    # -- physics -----------------------------------------------------------------------
    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` steps."""
        for _ in range(n):
            self.scene.step()

    def settle(self, max_steps: int) -> int:
        """Step until the scene has settled (:class:`Physics`: every dynamic body and robot joint slower than
        ``settle_speed`` for ``settle_quiet`` steps in a row), at most ``max_steps`` steps; the steps taken.
        A count of steps bounds it, never the clock."""
        bodies = [b for b in self.scene.physx_system.get_rigid_dynamic_components() if not b.kinematic]
        links = [lk for a in self._arts.values() for lk in a.get_links()]
        limit, quiet = self.physics.settle_speed, 0
        for n in range(max_steps):
            self.scene.step()
            fast = float(np.max(np.abs(self.articulation.get_qvel()), initial=0.0)) > limit or any(
                float(np.max(np.abs(b.get_linear_velocity()))) > limit
                or float(np.max(np.abs(b.get_angular_velocity()))) > limit for b in (*bodies, *links))
            quiet = 0 if fast else quiet + 1
            if quiet >= self.physics.settle_quiet:
                return n + 1
        return max_steps

    def contacts(self, name: str, *, tol: float = 1e-3) -> set[str]:
        """Names of bodies touching ``name`` (or any part ``name/...``) after the last step."""
        found: set[str] = set()
        for c in self.scene.get_contacts():
            a, b = c.bodies[0].entity.name, c.bodies[1].entity.name
            if not any(p.separation < tol for p in c.points):
                continue
            for me, other in ((a, b), (b, a)):
                if me == name or me.startswith(name + "/"):
                    found.add(other)
        return found

    def snapshot(self) -> "Snapshot":
        """Physics state, robot drive targets and attachments, for :meth:`restore`."""
        targets = {n: float(j.get_drive_target()[0]) for n, j in self._joints.items()}
        return Snapshot(self.scene.physx_system.pack(), targets, dict(self.attachments))

    def restore(self, snap: "Snapshot") -> None:
        """Return to a :meth:`snapshot` (objects added since then must be removed first);
        grasp constraints are recreated from the snapshot's attachments."""
        for arm in list(self.attachments):
            self.detach(arm)
        self.scene.physx_system.unpack(snap.physx)
        for n, v in snap.drive_targets.items():
            self._joints[n].set_drive_target(v)
        for arm, att in snap.attachments.items():
            self.attach(arm, att.obj, constrained=att.constrained, link=att.link)
            self._held[arm] = att  # keep the recorded relative pose exactly


@dataclass(frozen=True)
class Snapshot:
    """A restorable state of a :class:`SimScene`."""

    physx: bytes
    drive_targets: Mapping[str, float]
    attachments: Mapping[str, Attachment]
