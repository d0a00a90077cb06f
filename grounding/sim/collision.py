"""Collision checking of robot configurations in a planning world that mirrors the scene.

A :class:`CollisionWorld` is an mplib ``PlanningWorld`` (FCL) holding the
robot (from the same URDF/SRDF as the physics scene) and one collision object
per object body; :meth:`CollisionWorld.sync` copies the current object poses,
joint values, robot configuration and held objects from a
:class:`~grounding.sim.scene.SimScene`. Checking never touches the physics
scene, so it cannot disturb the world (≈ 30 µs per check).

Held objects (:class:`~grounding.sim.scene.Attachment`) are attached to the
tool frame at their relative pose; contact between a held object and its own
hand's palm and fingers is allowed. An object held by two hands (a shear, one
hand per handle) rides rigidly with one of them (the hand on its base link,
else the first arm), frozen at its current joint values; the other hand may
touch the link it holds.

Expected outcomes are values: :meth:`CollisionWorld.check` returns a
:class:`CollisionResult` whose ``pairs`` name the colliding bodies — robot
links by URDF name, object bodies as ``obj`` or ``obj/link``, the floor as
``ground``.

Contacts that happen by design are excluded per check with ``allow``, a list
whose items are

* a name — every collision of that body is ignored, or
* a pair ``(a, b)`` — collisions between ``a`` and ``b`` are ignored,

where a name is an object (all its bodies), an object body ``obj/link``, a
robot link, a manipulator (all its links), or ``<arm>/hand`` (palm and
fingers). Example, grasping a bottle that stands on a table:
``allow=[("bottle", "right_arm/hand"), ("bottle", "table")]``.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from enum import Enum
from typing import Iterable, Iterator, Mapping, Union

import numpy as np

from kb import mplib_core as _mplib_core  # noqa: F401  (before mplib.pymp: mplib's planner is not imported)
from mplib.pymp import ArticulatedModel, PlanningWorld
from mplib.pymp.collision_detection import AllowedCollision

from kb.collide import fcl_geometry as fcl_geometry, fcl_object as fcl_object, fcl_parts as fcl_parts
from kb.collide import mpose as _mpose
from kb.errors import GroundingError
from kb.pose import Pose
from kb.values import Geometry, Shape

from .robot import JointValues, RobotModel
from .scene import GROUND, Attachment, SimScene, part_name

Allow = Union[str, tuple[str, str]]
"""One item of an ``allow`` list (see the module docstring)."""


class CollisionStatus(Enum):
    """Outcome of a collision check."""

    FREE = "free"
    COLLISION = "collision"


@dataclass(frozen=True)
class CollisionResult:
    """Result of one check: ``FREE`` or ``COLLISION`` with the colliding pairs (sorted)."""

    status: CollisionStatus
    reason: str = ""
    pairs: tuple[tuple[str, str], ...] = ()

    @property
    def ok(self) -> bool:
        return self.status is CollisionStatus.FREE

    @property
    def pair(self) -> tuple[str, str] | None:
        """The first colliding pair, if any."""
        return self.pairs[0] if self.pairs else None

    def involves(self, name: str) -> bool:
        """Whether ``name`` (or one of its bodies ``name/...``) is in a colliding pair."""
        return any(n == name or n.startswith(name + "/") for p in self.pairs for n in p)


FREE = CollisionResult(CollisionStatus.FREE)


class CollisionWorld:
    """An FCL planning world with the robot, object bodies and held objects.

    :param robot: the robot model (its URDF/SRDF are loaded once more here).
    :param padding: grow every object (not the robot) by this many metres.
    :param move_group: the arm whose joints a planner moves (default: the first arm).
    """

    def __init__(self, robot: RobotModel, *, padding: float = 0.0, move_group: str | None = None) -> None:
        self.robot = robot
        self.padding = padding
        self.model = ArticulatedModel(str(robot.urdf), str(robot.srdf), name=robot.name,
                                      link_names=[], joint_names=[], verbose=False)
        arm = robot.arm(move_group or robot.arms[0])
        self.move_group = arm.name
        self.model.set_move_group(arm.tcp_link)
        pin = self.model.get_pinocchio_model()
        self._names = list(pin.get_joint_names())
        self._index = {n: i for i, n in enumerate(self._names)}
        self._links = list(pin.get_link_names())
        self._collision_links = frozenset(self.model.get_fcl_model().get_collision_link_names())
        self._q = np.zeros(len(self._names))
        missing = set(arm.joints) - set(self.model.get_move_group_joint_names())
        if missing:
            raise GroundingError(f"{robot.urdf}: move group of {arm.name!r} lacks {sorted(missing)}")
        self.world = PlanningWorld([self.model], [])
        self.acm = self.world.get_allowed_collision_matrix()
        self._parts: dict[str, list[str]] = {}  # object -> its FCL object names
        self._held: dict[str, Attachment] = {}
        self._built: dict[str, tuple[object, ...]] = {}  # object -> what its FCL objects were made from
        #: :meth:`sync` calls, and objects it (re)built because they were new or had moved
        self.syncs = 0
        self.rebuilt = 0
        self._add_ground()
        self.set_robot_values(robot.home_values())

    def _add_ground(self) -> None:
        slab = Shape("box", Pose((0, 0, -0.05)), size=(20.0, 20.0, 0.1))
        self.world.add_object(fcl_object(GROUND, Pose(), [slab], self.padding))
        self.acm.set_entry(GROUND, [lk for lk in self.robot.body_links if lk in self._links], True)

    # -- robot --------------------------------------------------------------------
    def set_robot_values(self, values: Mapping[str, float]) -> None:
        """Set robot joints by name (others keep their values)."""
        for name, v in values.items():
            if name not in self._index:
                raise GroundingError(f"robot {self.robot.name!r} has no joint {name!r}")
            self._q[self._index[name]] = v
        self.model.set_qpos(self._q, True)

    def robot_values(self) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self._names, self._q)}

    def set_arm_q(self, arm: str, q: JointValues) -> None:
        self.set_robot_values(dict(zip(self.robot.arm(arm).joints, (float(v) for v in q))))

    def arm_indices(self, arm: str) -> np.ndarray:
        """Positions of ``arm``'s joints in mplib's joint order."""
        return np.array([self._index[j] for j in self.robot.arm(arm).joints], dtype=int)

    def full_q(self) -> np.ndarray:
        """The current full configuration in mplib's joint order (a copy)."""
        return self._q.copy()

    def set_full_q(self, q: np.ndarray) -> None:
        """Set the full configuration (mplib's joint order, as :meth:`full_q` gives it)."""
        self._q = np.array(q, dtype=float)
        self.model.set_qpos(self._q, True)

    # -- objects --------------------------------------------------------------------
    def clear_objects(self) -> None:
        """Remove every object and held object (the ground stays)."""
        for parts in self._parts.values():
            for p in parts:
                self.world.remove_object(p)
        self._parts.clear()
        self._held.clear()
        self._built.clear()

    def set_object(self, name: str, geometry: Geometry, link_poses: Mapping[str, Pose]) -> None:
        """Add or replace object ``name``; ``link_poses`` are world poses of its links (``base`` at least)."""
        self.remove_object(name)
        parts = []
        for link in geometry.links:
            shapes = [s for s in geometry.shapes if s.link == link]
            if not shapes:
                continue
            if link not in link_poses:
                raise GroundingError(f"object {name!r}: no pose given for link {link!r}")
            pname = part_name(name, link)
            self.world.add_object(fcl_object(pname, link_poses[link], shapes, self.padding))
            parts.append(pname)
        self._parts[name] = parts
        self._allow_own_parts(parts)

    def _allow_own_parts(self, parts: list[str]) -> None:
        """The links of one articulated object touch at their joints: never report those."""
        for i, a in enumerate(parts):
            for b in parts[i + 1:]:
                self.acm.set_entry(a, b, True)

    def remove_object(self, name: str) -> None:
        for p in self._parts.pop(name, []):
            self.world.remove_object(p)
        self._held.pop(name, None)
        self._built.pop(name, None)

    def attach(self, att: Attachment, geometry: Geometry, joint_values: Mapping[str, float] | None = None) -> None:
        """Hold object ``att.obj`` rigidly in ``att.arm``'s hand, its *object frame* at ``att.relative``
        in the tool frame (replaces its free copy); links posed by ``joint_values``."""
        m = self.robot.arm(att.arm)
        self.remove_object(att.obj)
        tcp = self._links.index(m.tcp_link)
        parts = []
        for link in geometry.links:
            shapes = [s for s in geometry.shapes if s.link == link]
            if not shapes:
                continue
            pname = part_name(att.obj, link)
            rel = att.relative * geometry.link_pose(link, dict(joint_values or {}))
            self.world.add_object(fcl_object(pname, Pose(), shapes, self.padding))
            self.world.attach_object(pname, self.robot.name, tcp, _mpose(rel), list(m.hand_links))
            parts.append(pname)
        self._parts[att.obj] = parts
        self._allow_own_parts(parts)
        self._held[att.obj] = att

    @property
    def held(self) -> Mapping[str, Attachment]:
        return dict(self._held)

    def sync(self, scene: SimScene, *, attachments: Mapping[str, Attachment] | None = None,
             robot: bool = True) -> None:
        """Mirror ``scene``: objects at their current poses and joint values, held objects, and
        (with ``robot``) the robot's configuration. ``attachments`` overrides ``scene.attachments``.

        An object whose geometry, poses, joint values and holding hands are what the world already has
        is kept as it is (the answers are the same as after building it again); the others are built
        again (:attr:`rebuilt` counts them)."""
        self.syncs += 1
        held = dict(scene.attachments if attachments is None else attachments)
        by_obj: dict[str, list[Attachment]] = {}
        for arm in self.robot.arms:  # arm order makes the choice below deterministic
            if arm in held:
                by_obj.setdefault(held[arm].obj, []).append(held[arm])
        for name in [n for n in self._parts if n not in scene.objects]:
            self.remove_object(name)
        for name in scene.objects:
            geom = scene.spec(name).geometry
            values = scene.joint_values(name)
            atts = by_obj.get(name)
            if not atts:
                poses = {lk: scene.link_pose(name, lk) for lk in geom.links}
                key: tuple[object, ...] = (geom, tuple(sorted(poses.items())))
                if self._built.get(name) != key:
                    self.set_object(name, geom, poses)
                    self._built[name] = key
                    self.rebuilt += 1
                continue
            key = (geom, tuple(sorted(values.items())), tuple(atts))
            if self._built.get(name) == key:
                continue
            # the geometry rides with one hand (the one holding the base, else the first arm);
            # a second hand on another link may touch that link
            primary = next((a for a in atts if a.link == "base"), atts[0])
            frame = primary.relative * geom.link_pose(primary.link, values).inv()
            self.attach(Attachment(name, primary.arm, frame), geom, values)
            for other in atts:
                if other is not primary:
                    part = part_name(name, other.link)
                    if part in self._parts[name]:
                        self.acm.set_entry(part, list(self.robot.arm(other.arm).hand_links), True)
            self._built[name] = key
            self.rebuilt += 1
        if robot:
            self.set_robot_values(scene.robot_values())

    # -- checking ---------------------------------------------------------------------
    def expand(self, name: str) -> list[str]:
        """The collision-world names an ``allow`` name stands for."""
        if name in self._parts:
            return list(self._parts[name])
        if name.endswith("/hand") and name[:-5] in self.robot.manipulators:
            return list(self.robot.arm(name[:-5]).hand_links)
        if name in self.robot.manipulators:
            return [lk for lk in self.robot.arm(name).links if lk in self._links]
        if name in self._links or name == GROUND or any(name in p for p in self._parts.values()):
            return [name]
        raise GroundingError(f"cannot allow collisions of {name!r}: not an object, object body, "
                             f"robot link, manipulator or '<arm>/hand' here")

    @contextlib.contextmanager
    def allowing(self, allow: Iterable[Allow]) -> Iterator[None]:
        """Temporarily allow the collisions named by ``allow`` (restored on exit)."""
        undo: list[tuple[str, str, str, AllowedCollision | None]] = []
        try:
            for item in allow:
                if isinstance(item, str):
                    for n in self.expand(item):
                        undo.append(("default", n, "", self.acm.get_default_entry(n)))
                        self.acm.set_default_entry(n, True)
                else:
                    a, b = item
                    for x in self.expand(a):
                        for y in self.expand(b):
                            undo.append(("pair", x, y, self.acm.get_entry(x, y)))
                            self.acm.set_entry(x, y, True)
            yield
        finally:
            self._undo(undo)

    def moving_names(self, arms: Iterable[str]) -> frozenset[str] | None:
        """The collision-world names whose poses follow the joints of ``arms``: their links and the object
        parts they hold (``None`` for a manipulator that is not an arm, a mobile base: everything follows it)."""
        arms = set(arms)
        if not arms <= set(self.robot.arms):
            return None
        links = {lk for a in arms for lk in self.robot.arm(a).links}
        held = {p for obj, att in self._held.items() if att.arm in arms for p in self._parts.get(obj, ())}
        return frozenset(links | held)

    @contextlib.contextmanager
    def only_moving(self, arms: Iterable[str]) -> Iterator[bool]:
        """Within, check only the pairs with a body that moves with ``arms``' joints (:meth:`moving_names`);
        yields whether it narrowed anything (restored on exit).

        Every other pair (two links that do not move with them, or one of those and an object or what
        another arm holds) keeps its geometry whatever ``arms``' joints do: for every configuration that
        differs from the present one in those joints only, such a pair collides exactly when it collides
        now. So where the present configuration was found free, every check within answers as without
        this, at less cost (the other arm's links against the torso and every object, for one). Use it only
        there, and only while nothing but ``arms``' joints changes.
        """
        moving = self.moving_names(arms)
        if moving is None:
            yield False
            return
        fixed = sorted({n for n in self._collision_links if n not in moving}
                       | {p for obj in self._held for p in self._parts.get(obj, ()) if p not in moving})
        world = sorted({GROUND} | {p for obj, parts in self._parts.items() if obj not in self._held for p in parts})
        undo: list[tuple[str, str, str, AllowedCollision | None]] = []
        try:
            for i, x in enumerate(fixed):
                for y in (*fixed[i + 1:], *world):  # two world objects are never checked against each other
                    undo.append(("pair", x, y, self.acm.get_entry(x, y)))
                    self.acm.set_entry(x, y, True)
            yield bool(undo)
        finally:
            self._undo(undo)

    def _undo(self, undo: list[tuple[str, str, str, AllowedCollision | None]]) -> None:
        for kind, x, y, prior in reversed(undo):
            if kind == "default":
                if prior is None:
                    self.acm.remove_default_entry(x)
                else:
                    self.acm.set_default_entry(x, prior == AllowedCollision.ALWAYS)
            elif prior is None:
                self.acm.remove_entry(x, y)
            else:
                self.acm.set_entry(x, y, prior == AllowedCollision.ALWAYS)

    def _name(self, obj: str, link: str) -> str:
        return link if obj == self.robot.name else obj

    def colliding(self) -> bool:
        """Whether anything collides at the current configuration (ACM applied): :meth:`colliding_pairs`
        without naming them, about a fifth cheaper."""
        return bool(self.world.is_state_colliding())

    def colliding_pairs(self) -> tuple[tuple[str, str], ...]:
        """Colliding pairs at the current configuration (ACM applied), sorted."""
        pairs = set()
        for c in self.world.check_collision():
            a, b = self._name(c.object_name1, c.link_name1), self._name(c.object_name2, c.link_name2)
            pairs.add((a, b) if a <= b else (b, a))
        return tuple(sorted(pairs))

    def check(self, values: Mapping[str, float] | None = None, *,
              allow: Iterable[Allow] = ()) -> CollisionResult:
        """Check the robot at ``values`` (joint values by name; the others as they are).

        The world's configuration is restored afterwards: a check never moves
        the robot for later checks (use :meth:`set_robot_values` for that).

        :returns: ``FREE``, or ``COLLISION`` with every colliding pair and a reason naming the first.
        """
        saved = self._q.copy() if values else None
        try:
            if values:
                self.set_robot_values(values)
            with self.allowing(allow):
                pairs = self.colliding_pairs()
        finally:
            if saved is not None:
                self._q = saved
                self.model.set_qpos(self._q, True)
        if not pairs:
            return FREE
        a, b = pairs[0]
        more = f" (and {len(pairs) - 1} more pair{'s' if len(pairs) > 2 else ''})" if len(pairs) > 1 else ""
        return CollisionResult(CollisionStatus.COLLISION, f"{a} collides with {b}{more}", pairs)

    def check_arm(self, arm: str, q: JointValues, *, allow: Iterable[Allow] = ()) -> CollisionResult:
        """Check with ``arm`` at ``q`` (its chain's values) and every other joint as it is (restored afterwards)."""
        return self.check(dict(zip(self.robot.arm(arm).joints, (float(v) for v in q))), allow=allow)


def check_scene(scene: SimScene, values: Mapping[str, float] | None = None, *,
                allow: Iterable[Allow] = (), world: CollisionWorld | None = None) -> CollisionResult:
    """One-shot check of ``scene``'s robot (moved to ``values``) against its objects.

    Builds an unpadded :class:`CollisionWorld` unless ``world`` is given (then it is re-synced).
    """
    w = world or CollisionWorld(scene.robot)
    w.sync(scene)
    return w.check(values, allow=allow)
