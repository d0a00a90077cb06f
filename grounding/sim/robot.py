"""Robot models: manipulators, FK and IK for a robot described in the ontology.

A :class:`RobotModel` is built from a :class:`kb.robots.RobotDescription`
(what the Turtle file states: URDF/SRDF, base pose, per manipulator the joint
chain from ``root`` to ``tip`` link, tool frame, gripper joints, finger links,
home). :func:`grounding.robots.prepare.prepare` checks that description
against the URDF and writes the processed files every library loads; this
model loads them into a private, physics-only SAPIEN scene and uses SAPIEN's
built-in pinocchio model for kinematics. Joints are always addressed by name:
SAPIEN orders active joints breadth-first (interleaving two arms) and mplib
orders them depth-first, so no index is ever shared between libraries.

Conventions:

* Poses given to and returned by :meth:`RobotModel.fk` and
  :meth:`RobotModel.ik` are world poses of the tool frame ``<arm>_tcp``
  (the robot's root stands at its ``pc:basePose``).
* The tool frame lies midway between the finger pads; ``+z`` points out of
  the palm (approach), ``+y`` is the opening direction.
* A hand's configuration is its *opening*: the gap between the finger pads
  in metres. The relation between opening and gripper joint values is the one
  forward kinematics measures on the URDF (:mod:`grounding.robots.measure`):
  the joints move together from their closed to their open values, joints
  that mimic them follow, and the opening is that measured gap curve,
  inverted numerically. So revolute jaws open as their geometry says, and a
  hand whose fingers stop apart when closed reaches no gap below its closed gap.
"""

from __future__ import annotations

import functools
import logging
import math
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Callable, Iterable, Mapping, Sequence, Union

import numpy as np
import sapien

from grounding.robots.measure import measure_hand
from grounding.robots.prepare import PreparedRobot, prepare
from kb.errors import GroundingError, PragmataError
from kb.pose import Pose
from kb.robots import MOBILE_BASE, RobotDescription
from kb.lazy_import import lazy

log = logging.getLogger(__name__)

TWO_PI = 2.0 * math.pi
#: how exactly :meth:`RobotModel.track` (straight motions) reaches each pose: metres, radians
TRACK_POS_TOL, TRACK_ANG_TOL = 0.001, math.radians(0.5)

JointValues = Union[Sequence[float], np.ndarray]
"""Joint values of one arm, root to tip: a sequence or a 1-D array."""


@functools.lru_cache(maxsize=8)
def packaged_description(name: str) -> RobotDescription:
    """The description of robot ``name`` in the packaged ontology (for tools and tests that name a robot)."""
    from kb import load_kb

    return load_kb(use_env=False).robot(name)


@dataclass(frozen=True)
class Manipulator:
    """One arm with its hand, everything by name.

    :param name: manipulator name (``right_arm``, ``left_arm``, ``arm``).
    :param joints: the chain's joints, root to tip.
    :param lower: lower joint limits (radians or metres), in ``joints`` order.
    :param upper: upper joint limits.
    :param tcp_link: the tool-frame link.
    :param finger_joints: the gripper joints (the stated ones, then the joints that mimic them).
    :param finger_open: their values with the hand open.
    :param finger_closed: their values with the hand closed.
    :param max_opening: the gap between the finger pads with the hand open (metres, measured).
    :param finger_links: the links that touch a grasped object.
    :param hand_links: the tip link (first) and every link below it (what touches a grasped object).
    :param links: every link that moves with this arm.
    :param home: the parking configuration.
    """

    name: str
    joints: tuple[str, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    tcp_link: str
    finger_joints: tuple[str, ...]
    finger_open: tuple[float, ...]
    finger_closed: tuple[float, ...]
    max_opening: float
    finger_links: tuple[str, ...]
    hand_links: tuple[str, ...]
    links: tuple[str, ...]
    home: tuple[float, ...]
    closed_gap: float = 0.0
    """The gap between the finger pads with the hand closed (measured; 0: they touch)."""
    gap_curve: tuple[tuple[float, float], ...] = ()
    """``(fraction, gap)`` from closed (0) to open (1), measured (:attr:`HandMeasure.curve`)."""

    @property
    def dof(self) -> int:
        return len(self.joints)

    def within_limits(self, q: JointValues, tol: float = 1e-6) -> bool:
        """Whether every value of ``q`` lies within this arm's joint limits (± ``tol``)."""
        a = np.asarray(q, dtype=float)
        return bool(np.all(a >= np.asarray(self.lower) - tol) and np.all(a <= np.asarray(self.upper) + tol))

    def wrap(self, q: JointValues) -> np.ndarray | None:
        """Shift each angle by multiples of 2π into its limits; ``None`` if one cannot fit."""
        lo = np.asarray(self.lower)
        hi = np.asarray(self.upper)
        a = np.asarray(q, dtype=float)
        w = lo + np.mod(a - lo, TWO_PI)
        w = np.where(w > hi + 1e-9, w - TWO_PI, w)  # allow values a hair below lo
        if np.any(w < lo - 1e-6) or np.any(w > hi + 1e-6):
            return None
        return np.clip(w, lo, hi)

    def _curve(self) -> tuple[np.ndarray, np.ndarray]:
        if self.gap_curve:
            return np.array([c[0] for c in self.gap_curve]), np.array([c[1] for c in self.gap_curve])
        return np.array([0.0, 1.0]), np.array([self.closed_gap, self.max_opening])

    def fingers_for(self, opening: float) -> tuple[float, ...]:
        """Gripper joint values for a gap of ``opening`` metres (clipped to the closed gap .. the opening)."""
        t_s, g_s = self._curve()
        t = float(np.interp(opening, g_s, t_s))
        return tuple(c + t * (o - c) for o, c in zip(self.finger_open, self.finger_closed))

    def opening_of(self, values: Iterable[float]) -> float:
        """The gap (metres) that gripper joint values stand for (inverse of :meth:`fingers_for`)."""
        fractions = [(v - c) / (o - c) for v, o, c in zip(values, self.finger_open, self.finger_closed) if o != c]
        if not fractions:
            return self.closed_gap
        t_s, g_s = self._curve()
        return float(np.interp(min(max(float(np.mean(fractions)), 0.0), 1.0), t_s, g_s))


class RobotModel:
    """A robot built from its ontology description, with FK and IK per manipulator.

    :param description: the robot's description (``kb.robot(name)``), or the
        name of a robot of the packaged ontology.
    :raises OntologyError: for a description that does not fit its URDF (Turtle file and line).
    :raises GroundingError: for a URDF that SAPIEN cannot load (naming the file).
    """

    def __init__(self, description: RobotDescription | str) -> None:
        if isinstance(description, str):
            try:
                description = packaged_description(description)
            except PragmataError as e:
                raise GroundingError(str(e)) from None
        self.description = description
        self.name = description.name
        self.prepared: PreparedRobot = prepare(description)
        self.urdf: Path = self.prepared.urdf
        self.srdf: Path = self.prepared.srdf
        self._scene = sapien.Scene([sapien.physx.PhysxCpuSystem()])
        self.physics_srdf: Path = self.prepared.physics_srdf
        self.articulation = load_articulation(self._scene, self.urdf, self.physics_srdf)
        self.joint_names: tuple[str, ...] = tuple(j.name for j in self.articulation.get_active_joints())
        self.link_names: tuple[str, ...] = tuple(link.name for link in self.articulation.get_links())
        self._joint_index = {n: i for i, n in enumerate(self.joint_names)}
        self._link_index = {n: i for i, n in enumerate(self.link_names)}
        self._pin = self.articulation.create_pinocchio_model()
        limits: dict[str, tuple[float, float]] = {}
        for j in self.articulation.get_active_joints():
            lo, hi = j.get_limits()[0]
            limits[j.name] = (round(float(lo), 6), round(float(hi), 6))
        self.limits: Mapping[str, tuple[float, float]] = MappingProxyType(limits)
        self.body_links: tuple[str, ...] = tuple(lk for lk in self.prepared.body_links if lk in self._link_index)
        #: a mobile base's joints (x, y, yaw; :mod:`grounding.robots.prepare`), empty for a fixed base
        self.base_joints: tuple[str, ...] = self.prepared.base_joints
        manipulators = {arm.name: self._manipulator(arm.name) for arm in description.arms}
        if self.base_joints:  # driven, timed and traced like an arm (its "home" is where it starts)
            manipulators[MOBILE_BASE] = self._base()
        self.manipulators: Mapping[str, Manipulator] = MappingProxyType(manipulators)
        self._masks = {}
        for arm, m in self.manipulators.items():
            mask = np.zeros(len(self.joint_names), dtype=np.int32)
            mask[self.indices(m.joints)] = 1
            self._masks[arm] = mask

    # -- structure --------------------------------------------------------------
    def _manipulator(self, arm: str) -> Manipulator:
        desc = self.description.arm(arm)
        chain = self.prepared.chains[arm]
        hand = measure_hand(self.description, arm)
        missing = [j for j in chain.joints + hand.joints if j not in self._joint_index]
        if missing:
            raise GroundingError(f"{self.urdf}: SAPIEN loaded robot {self.name!r} without joints "
                                 f"{', '.join(missing)} of arm {arm!r}")
        return Manipulator(
            name=arm, joints=chain.joints,
            lower=tuple(self.limits[j][0] for j in chain.joints), upper=tuple(self.limits[j][1] for j in chain.joints),
            tcp_link=chain.tcp_link, finger_joints=hand.joints, finger_open=hand.open_values,
            finger_closed=hand.closed_values, max_opening=hand.opening, finger_links=desc.finger_links,
            hand_links=chain.hand_links, links=chain.links, home=desc.home, closed_gap=hand.closed_gap,
            gap_curve=hand.curve,
        )

    def _base(self) -> Manipulator:
        """The mobile base as a chain of its own (no hand): its paths are executed and traced like an arm's."""
        joints = self.base_joints
        return Manipulator(name=MOBILE_BASE, joints=joints, lower=tuple(self.limits[j][0] for j in joints),
                           upper=tuple(self.limits[j][1] for j in joints), tcp_link=self.description_root,
                           finger_joints=(), finger_open=(), finger_closed=(), max_opening=0.0, finger_links=(),
                           hand_links=(), links=self.link_names[len(joints):], home=self.prepared.base_start)

    @property
    def description_root(self) -> str:
        """The root link of the robot's own URDF (below the links pragmata adds)."""
        return self.link_names[len(self.base_joints)] if self.base_joints else self.link_names[0]

    @property
    def mobile(self) -> bool:
        """Whether the base moves (``pc:mobileBase``)."""
        return bool(self.base_joints)

    def base_of(self, values: Mapping[str, float]) -> dict[str, float]:
        """The base joints' values among ``values`` (empty for a fixed base)."""
        return {j: float(values[j]) for j in self.base_joints if j in values}

    @property
    def arms(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.description.arms)

    def arm(self, name: str) -> Manipulator:
        """The manipulator called ``name``; :class:`GroundingError` lists the valid names otherwise."""
        try:
            return self.manipulators[name]
        except KeyError:
            raise GroundingError(f"robot {self.name!r} has no manipulator {name!r}; "
                                 f"it has {', '.join(self.arms)}") from None

    @property
    def finger_link_names(self) -> tuple[str, ...]:
        """Every manipulator's finger links."""
        return tuple(f for m in self.manipulators.values() for f in m.finger_links)

    def indices(self, joints: Sequence[str]) -> np.ndarray:
        """Positions of ``joints`` (by name) in SAPIEN's active-joint order."""
        try:
            return np.array([self._joint_index[j] for j in joints], dtype=int)
        except KeyError as e:
            raise GroundingError(f"robot {self.name!r} has no joint {e.args[0]!r}") from None

    def home_values(self) -> dict[str, float]:
        """All joint values of the home configuration (hands open), by name."""
        values: dict[str, float] = {}
        for m in self.manipulators.values():
            values.update(zip(m.joints, m.home))
            values.update(zip(m.finger_joints, m.finger_open))
        return values

    def full_qpos(self, values: Mapping[str, float], base: np.ndarray | None = None) -> np.ndarray:
        """A SAPIEN-ordered qpos vector from joint values by name (others from ``base`` or 0)."""
        q = np.zeros(len(self.joint_names)) if base is None else np.array(base, dtype=float)
        for name, v in values.items():
            q[self.indices([name])[0]] = v
        return q

    def values_of(self, qpos: JointValues) -> dict[str, float]:
        """Joint values by name from a SAPIEN-ordered qpos vector."""
        return {n: float(v) for n, v in zip(self.joint_names, qpos)}

    # -- kinematics ---------------------------------------------------------------
    def link_pose(self, link: str, values: Mapping[str, float]) -> Pose:
        """World pose of ``link`` for joint values by name (missing joints are 0)."""
        if link not in self._link_index:
            raise GroundingError(f"robot {self.name!r} has no link {link!r}")
        self._pin.compute_forward_kinematics(self.full_qpos(values))
        p = self._pin.get_link_pose(self._link_index[link])
        return Pose(tuple(p.p), tuple(p.q))  # type: ignore[arg-type]

    def fk(self, arm: str, q: JointValues, *, base: Mapping[str, float] | None = None) -> Pose:
        """World pose of ``arm``'s tool frame at arm joint values ``q`` (one per chain joint).

        :param base: a mobile base's joint values (:meth:`base_of`; default: where it starts)."""
        m = self.arm(arm)
        if len(q) != m.dof:
            raise GroundingError(f"fk of {arm!r} needs {m.dof} joint values, got {len(q)}")
        return self.link_pose(m.tcp_link, {**self._base_values(base), **dict(zip(m.joints, q))})

    def _base_values(self, base: Mapping[str, float] | None) -> dict[str, float]:
        if not self.base_joints:
            return {}
        return dict(zip(self.base_joints, self.prepared.base_start)) if base is None else dict(base)

    def rest_poses(self, arm: str, away: tuple[float, float, float]) -> list[np.ndarray]:
        """Rest configurations of ``arm`` other than its home, farthest from the point ``away`` first.

        Derived from the robot's description alone: ``pc:home`` with one of the two joints nearest the
        chain's root (the shoulder) moved to either of its limits or half way there, the arm's other
        joints at home; joints another arm shares are left alone. A candidate is scored by the smallest
        distance of the arm's links (their frames, by forward kinematics) to ``away`` (the goal of the
        arm it was in the way of); only those farther than home's are returned (at most 8; ties keep the
        joint order: deterministic)."""
        m = self.arm(arm)
        home = np.asarray(m.home, dtype=float)
        shared = {j for n in self.arms if n != arm for j in self.arm(n).joints}
        values = self.home_values()
        point = np.asarray(away, dtype=float)

        def clearance(q: np.ndarray) -> float:
            v = {**values, **dict(zip(m.joints, (float(x) for x in q)))}
            return min(float(np.linalg.norm(np.asarray(self.link_pose(lk, v).p) - point)) for lk in m.links)

        found: list[tuple[float, int, np.ndarray]] = []
        for j in [j for j in range(m.dof) if m.joints[j] not in shared][:2]:
            for v in (m.lower[j], m.upper[j], (m.lower[j] + home[j]) / 2, (m.upper[j] + home[j]) / 2):
                q = home.copy()
                q[j] = v
                if abs(v - home[j]) > 1e-6:
                    found.append((clearance(q), len(found), q))
        base = clearance(home)
        return [q for c, _, q in sorted(found, key=lambda t: (-t[0], t[1])) if c > base + 1e-6]

    def ik(
        self,
        arm: str,
        target: Pose,
        *,
        seed_q: JointValues | None = None,
        rng: np.random.Generator,
        attempts: int = 20,
        accept: Callable[[np.ndarray], bool] | None = None,
        best_of: int = 1,
        pos_tol: float = 0.005,
        ang_tol: float = math.radians(2.0),
        max_iterations: int = 150,
        base: Mapping[str, float] | None = None,
    ) -> np.ndarray | None:
        """Arm joint values that put ``arm``'s tool frame at ``target``, or ``None``.

        The first attempt starts from ``seed_q`` (default: home), each further
        one from a configuration drawn uniformly within the limits from
        ``rng``, so a seeded generator gives the same answer every time.
        Each solution is wrapped into the joint limits (rejected if it cannot
        be), verified by FK (``pos_tol`` metres, ``ang_tol`` radians) and, if
        ``accept`` is given, offered to it (e.g. a collision check). With
        ``best_of=1`` the first solution that passes is returned; with
        ``best_of=n`` up to ``n`` passing solutions are collected and the most
        comfortable one is returned: the smallest sum of squared joint values,
        each scaled by its half range. That leaves room for the Cartesian
        motions that follow a grasp (measured: of 136 solutions for a side
        pre-grasp, the 10 most comfortable all allowed approach + lift, the 10
        with the largest limit margin 90 %, all 136 together 76 %).

        :param arm: manipulator name.
        :param target: world pose of the tool frame.
        :param seed_q: starting arm configuration.
        :param rng: source of the random restarts.
        :param attempts: number of CLIK runs (the seeded one included).
        :param accept: extra test a solution must pass.
        :param best_of: how many passing solutions to choose from.
        :param base: a mobile base's joint values (default: where it starts).
        :returns: joint values within limits, or ``None`` if no attempt succeeded.
        """
        m = self.arm(arm)
        idx = self.indices(m.joints)
        tcp = self._link_index[m.tcp_link]
        goal = sapien.Pose(list(target.p), list(target.q))
        lo, hi = np.asarray(m.lower), np.asarray(m.upper)
        first = np.asarray(m.home if seed_q is None else seed_q, dtype=float)
        if first.shape != (m.dof,):
            raise GroundingError(f"ik seed for {arm!r} needs {m.dof} values, got {len(first)}")
        full = self.full_qpos(self._base_values(base))
        found: list[np.ndarray] = []
        for k in range(max(1, attempts)):
            full[idx] = first if k == 0 else rng.uniform(lo, hi)
            q, _ok, _err = self._pin.compute_inverse_kinematics(
                tcp, goal, initial_qpos=full, active_qmask=self._masks[arm],
                max_iterations=max_iterations, dt=0.3, damp=1e-6)
            qa = m.wrap(np.asarray(q)[idx])
            if qa is None:
                continue
            d, ang = self.fk(arm, qa, base=base).distance(target)
            if d > pos_tol or ang > ang_tol:
                continue
            if accept is not None and not accept(qa):
                continue
            found.append(qa)
            if len(found) >= best_of:
                break
        if not found:
            return None
        return min(found, key=lambda q: comfort(q, lo, hi))

    def track(
        self,
        arm: str,
        target: Pose,
        q0: JointValues,
        *,
        iterations: int = 100,
        pos_tol: float = TRACK_POS_TOL,
        ang_tol: float = TRACK_ANG_TOL,
        null_gain: float = 0.1,
        damping: float = 1e-3,
        base: Mapping[str, float] | None = None,
    ) -> np.ndarray | None:
        """Move ``arm`` from ``q0`` to the nearby solution for ``target`` (for path following).

        Damped least-squares Newton steps from ``q0`` (each step limited to
        5 cm / 0.2 rad of tool motion), with a null-space pull towards the
        joint centres so a long straight motion does not drift into a limit;
        a joint that a step would push past its limit is frozen for that step
        and the others re-solve. Deterministic, no restarts.

        :returns: the joint values, or ``None`` if the tolerances are not met.
        """
        m = self.arm(arm)
        idx = self.indices(m.joints)
        tcp = self._link_index[m.tcp_link]
        lo, hi = np.asarray(m.lower), np.asarray(m.upper)
        centre, half = (lo + hi) / 2.0, (hi - lo) / 2.0
        full = self.full_qpos(self._base_values(base))
        q = np.clip(np.asarray(q0, dtype=float), lo, hi)
        goal_p = np.asarray(target.p)
        goal_r = target.rotation()
        for _ in range(iterations):
            full[idx] = q
            self._pin.compute_forward_kinematics(full)
            pose = self._pin.get_link_pose(tcp)
            p = np.asarray(pose.p, dtype=float)
            rot = Pose(tuple(p), tuple(float(v) for v in pose.q)).rotation()  # type: ignore[arg-type]
            e_p = goal_p - p
            e_r = _rotation_vector(goal_r @ rot.T)
            if np.linalg.norm(e_p) < pos_tol and np.linalg.norm(e_r) < ang_tol:
                return q
            scale = min(1.0, 0.05 / max(float(np.linalg.norm(e_p)), 1e-12),
                        0.2 / max(float(np.linalg.norm(e_r)), 1e-12))
            self._pin.compute_full_jacobian(full)
            js = self._pin.get_link_jacobian(tcp, local=False)[:, idx]  # spatial, at the world origin
            jac = np.vstack([js[:3] - _skew(p) @ js[3:], js[3:]])  # linear velocity of the tool point
            err = scale * np.concatenate([e_p, e_r])
            free = np.ones(len(idx), dtype=bool)
            for _pass in range(len(idx)):  # joints pushed into a limit drop out, the rest re-solve
                jf = jac * free
                inv = jf.T @ np.linalg.inv(jf @ jf.T + damping * np.eye(6))
                dq = inv @ err + (np.eye(len(idx)) - inv @ jf) @ (-null_gain * free * (q - centre) / half**2)
                blocked = free & (((q + dq) < lo) | ((q + dq) > hi))
                if not blocked.any():
                    break
                free &= ~blocked
            q = np.clip(q + dq, lo, hi)
        return None

    def random_q(self, arm: str, rng: np.random.Generator) -> np.ndarray:
        """A configuration of ``arm`` drawn uniformly within its limits."""
        m = self.arm(arm)
        return rng.uniform(np.asarray(m.lower), np.asarray(m.upper))


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _rotation_vector(r: np.ndarray) -> np.ndarray:
    """Axis × angle of rotation matrix ``r``."""
    cos = max(-1.0, min(1.0, (np.trace(r) - 1.0) / 2.0))
    angle = math.acos(cos)
    v = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    if angle < 1e-9:
        return v / 2.0
    if math.pi - angle < 1e-6:  # half turn: r = 2 a aᵀ - I
        sym = (r + np.eye(3)) / 2.0
        k = int(np.argmax(np.diag(sym)))
        return sym[:, k] / math.sqrt(sym[k, k]) * angle
    return v / (2.0 * math.sin(angle)) * angle


def comfort(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
    """Sum of squared joint values scaled by half ranges (0 at the centre, 1 per joint at a limit)."""
    centre = (lower + upper) / 2.0
    half = (upper - lower) / 2.0
    return float(np.sum(((q - centre) / half) ** 2))


SELF_COLLISION_BIT = 1 << 31
"""Collision-group bit set on every robot shape in physics: robot links never collide with each other there."""


def load_articulation(scene: sapien.Scene, urdf: Path, srdf: Path, *, fingers: Sequence[str] = (),
                      finger_friction: float | None = None) -> sapien.physx.PhysxArticulation:
    """Load a fixed-base robot into ``scene``; :class:`GroundingError` naming the file on failure.

    Self-collision is left to the planner (mplib, with every SRDF pair): in
    physics no two robot links collide. SAPIEN's loader spends one collision
    group bit per disabled SRDF pair and gives up at 31 (the PR2's SRDF has
    1163 pairs), and executed paths were checked against self-collision
    already, so ``srdf`` is the SRDF without pairs that
    :func:`grounding.robots.prepare.prepare` writes for physics (SAPIEN would
    otherwise read the planning SRDF beside the URDF).

    :param fingers: links that get ``finger_friction``.
    :param finger_friction: friction coefficient of the ``fingers`` (default: SAPIEN's default material).
    """
    if not Path(urdf).is_file():
        raise GroundingError(f"{urdf}: robot file not found")
    lazy("trimesh")  # the loader imports it but reads meshes by file name: executed only if something uses it
    loader = scene.create_urdf_loader()
    loader.fix_root_link = True
    if finger_friction is not None:
        for n in fingers:
            loader.set_link_material(n, finger_friction, finger_friction, 0.0)
    try:
        art = loader.load(str(urdf), str(srdf))
    except Exception as e:  # SAPIEN raises bare Exceptions and XML errors here
        raise GroundingError(f"{urdf}: cannot load robot ({type(e).__name__}: {e})") from e
    if art is None:
        raise GroundingError(f"{urdf}: no articulation in robot file")
    for link in art.get_links():
        for shape in link.get_collision_shapes():
            groups = list(shape.get_collision_groups())
            groups[2] |= SELF_COLLISION_BIT
            shape.set_collision_groups(groups)
    return art
