"""The planning scene of a robot: simulated states, collision checks and motions, never the world.

:class:`PlanningScene` owns a private, never-stepped SAPIEN scene built from
the world's object specs and a :class:`~grounding.sim.MotionPlanner` whose FCL
worlds mirror it. Asked about a :class:`~grounding.simstate.SimState`, it
teleports its scene there (objects, joints, robot) and answers: tool poses,
collision checks (held objects part of the arms), IK with joint limits and
motions — a straight line for near goals, else IK + RRTConnect with a
post-check. The operations themselves are in :mod:`grounding.robot`.

Expected contacts are allowed explicitly and narrowly (:meth:`PlanningScene.allowed`):
the fingers (not the palm) may touch the object the hand is closing on, or
moving to on a final straight approach (a planned path to a pre-grasp pose
must stay clear of it: in the physics a brush tips it over); a motion may
keep the contacts that exist at its start between the moving hand (or what it holds) and the world (a lifted bottle leaving the
table); a hand on a fixed object (a dispenser's pump) may touch the link it
holds; a held tool may touch what its alternative consumes (the ribbon a shear
cuts).
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np

from kb.errors import GroundingError
from kb.pose import Pose
from kb.values import SupportArea

from .reasons import Reason
from .sim import (Allow, Attachment, CollisionResult, MotionPlanner, MotionResult, MotionSafetyTimeout,
                  MotionStatus, ObjectSpec, RobotModel, SimScene, linear_poses)
from .sim.motion import LINE_BISECTIONS, track_line
from .sim.scene import part_name
from .simstate import OpContext, OpOutcome, Segment, Settings, SimState, Stats

__all__ = ["IK_DISTINCT", "PlanningScene"]

#: two IK solutions closer than this (radians) in every joint are the same solution (an IK retry skips them)
IK_DISTINCT = 0.2


class PlanningScene:
    """A robot and the world's objects in a private scene, for questions about simulated states.

    :param model: the robot's kinematic model.
    :param specs: the objects of the world (as built by :func:`grounding.world_scene.object_specs`).
    :param supports: support areas by object name (where a released object is set down).
    :param settings: grounding settings.
    :param stats: where query times and counts are added up.
    :param provides: the operation names the kb says this robot provides (``None``: all).
    """

    def __init__(self, model: RobotModel, specs: Sequence[ObjectSpec], *,
                 supports: Mapping[str, SupportArea] | None = None, settings: Settings | None = None,
                 stats: Stats | None = None, provides: Sequence[str] | None = None) -> None:
        self.model = model
        self.settings = settings or Settings()
        self.stats = stats or Stats()
        self.specs = {s.name: s for s in specs}
        self.supports = dict(supports or {})
        self.provides = None if provides is None else frozenset(provides)
        self.scene = SimScene(model, specs)
        self.planner = MotionPlanner(model, budget=self.settings.motion_budget,
                                     safety_time=self.settings.motion_safety_time)
        self._present = set(self.specs)
        self._applied: SimState | None = None
        #: world objects named by the failed collision checks since the caller last cleared it
        #: (what a failure depends on: :mod:`grounding.repeats`)
        self.touched: set[str] = set()
        self.last_hit: CollisionResult | None = None  # the last failed check of :meth:`check`
        self._rigid: dict[str, frozenset[str]] = {}  # links rigid with each arm's tool frame (grounding.rigid)

    # -- state -------------------------------------------------------------------------
    def initial_state(self) -> SimState:
        """The world as the specs describe it, the robot at home with open hands."""
        return SimState({n: s.pose for n, s in self.specs.items()},
                        {n: self.scene.joint_values(n) for n in self.specs if self.scene.is_articulated(n)},
                        self.model.home_values())

    def arm_q(self, state: SimState, arm: str) -> np.ndarray:
        return np.array([state.robot[j] for j in self.model.arm(arm).joints])

    def tcp(self, state: SimState, arm: str) -> Pose:
        return self.model.fk(arm, self.arm_q(state, arm), base=self.model.base_of(state.robot))

    def link_world(self, state: SimState, obj: str, link: str = "base") -> Pose:
        """World pose of ``link`` of ``obj`` in ``state``."""
        spec = self._spec(obj)
        try:
            return state.pose(obj) * spec.geometry.link_pose(link, state.joint_values(obj))
        except KeyError as e:
            raise GroundingError(f"object {obj!r}: {e.args[0]}") from None

    def _spec(self, obj: str) -> ObjectSpec:
        if obj not in self.specs:
            raise GroundingError(f"no object {obj!r} in the simulation (objects: {', '.join(sorted(self.specs))})")
        return self.specs[obj]

    def attachments(self, state: SimState) -> dict[str, Attachment]:
        """Held objects that ride with their hand, as the collision layer takes them."""
        return {a: Attachment(h.obj, a, h.relative, False, h.link) for a, h in state.held.items() if not h.fixed}

    def apply(self, state: SimState) -> None:
        """Teleport the planning scene to ``state`` (objects, joints, robot)."""
        if self._applied is state:
            return
        for name, spec in self.specs.items():
            gone = name in state.removed
            if gone and name in self._present:
                self.scene.remove_object(name)
                self._present.discard(name)
            elif not gone and name not in self._present:
                self.scene.add_object(spec)
                self._present.add(name)
            if not gone:
                self.scene.set_pose(name, state.poses[name])
                if name in state.joints and state.joints[name]:
                    self.scene.set_joint_values(name, state.joints[name])
        self.scene.set_robot_values(state.robot, drive=False)
        self._applied = state

    def with_arm(self, state: SimState, arm: str, q: np.ndarray) -> SimState:
        """``state`` with ``arm`` at ``q`` and what it holds carried along."""
        robot = dict(state.robot)
        robot.update(zip(self.model.arm(arm).joints, (float(v) for v in q)))
        return self.carry(state.replace(robot=robot))

    def carry(self, state: SimState) -> SimState:
        """Object poses of held (riding) objects from the hands holding them.

        An object in two hands follows the one on its base link, else the first arm (as the
        collision layer does).
        """
        poses = dict(state.poses)
        for obj in sorted({h.obj for h in state.held.values() if not h.fixed}):
            arms = [a for a in self.model.arms if a in state.held and state.held[a].obj == obj]
            primary = next((a for a in arms if state.held[a].link == "base"), arms[0])
            h = state.held[primary]
            geo = self._spec(obj).geometry
            poses[obj] = self.tcp(state, primary) * h.relative * geo.link_pose(h.link, state.joint_values(obj)).inv()
        return state.replace(poses=poses)

    # -- checks ------------------------------------------------------------------------
    def check(self, state: SimState, allow: Sequence[Allow] = ()) -> CollisionResult:
        """Collision check of ``state`` (held objects part of the arms)."""
        self.apply(state)
        w = self.planner.exact
        w.sync(self.scene, attachments=self.attachments(state))
        with self.stats.timing("collision"):
            res = w.check(allow=list(allow))
        if not res.ok:
            self._touch(res)
            self.last_hit = res
        return res

    def _touch(self, res: CollisionResult) -> None:
        """Add the world objects of ``res``'s pairs (``walls`` for ``walls/back``) to :attr:`touched`."""
        self.touched.update(o for pair in res.pairs for o in (x.split("/")[0] for x in pair) if o in self.specs)

    def _robot_link(self, name: str) -> bool:
        return name in self.model.link_names

    def collision(self, res: CollisionResult, at: str = "", **fields: Any) -> Reason:
        """A ``collision`` reason for ``res``: its first pair with robot links (or what a hand holds) first."""
        if res.pair is None:
            return Reason("collision", at=at, detail=res.reason or "", **fields)
        a, b = res.pair
        held = {h.obj for h in self._applied.held.values()} if self._applied is not None else set()
        if (self._robot_link(b) and not self._robot_link(a)) or (b.split("/")[0] in held and not self._robot_link(a)):
            a, b = b, a
        return Reason("collision", pair=(a, b), more=len(res.pairs) - 1, at=at, **fields)

    def allowed(self, state: SimState, arms: Sequence[str], *, touching: str | None = None,
                consumed: Sequence[str] = ()) -> list[Allow]:
        """Contacts a motion of ``arms`` may keep or make (see the module docstring)."""
        tools = sorted({h.obj for h in state.held.values()})
        allow: list[Allow] = [(c, t) for c in consumed if c in self.specs and c not in state.removed for t in tools]
        for a, h in state.held.items():
            if h.fixed:
                allow.append((f"{a}/hand", part_name(h.obj, h.link)))
        if touching is not None and touching in self.specs and touching not in state.removed:
            allow += [(touching, f) for a in arms for f in self.model.arm(a).finger_links]
        res = self.check(state, allow)
        if res.ok:
            return allow
        rigid = {lk for a in arms for lk in self.model.arm(a).links} - \
            {lk for a in arms for lk in self.model.arm(a).hand_links}
        for a, b in res.pairs:
            if a not in rigid and b not in rigid:
                allow.append((a, b))
        return allow

    # -- motion helpers ------------------------------------------------------------------
    def _near(self, start: Pose, goal: Pose) -> bool:
        d, ang = start.distance(goal)
        return d <= self.settings.cartesian_reach and math.degrees(ang) <= self.settings.cartesian_angle

    def _motion_reason(self, res: MotionResult, arm: str, goal: Pose) -> Reason:
        """The reason for a failed motion query: every failed :class:`MotionStatus` is a kind (``collision`` at
        the start, goal or along the path, ``no_ik``, ``no_path`` when the RRT spent its budget), with the
        status kept in ``status``. ``SAFETY_TIMEOUT`` is no answer, so it is no reason: it raises."""
        if res.status is MotionStatus.SAFETY_TIMEOUT:  # no answer: never a geometric failure of this alternative
            raise MotionSafetyTimeout(f"motion planning stopped by its safety net: {res.reason}; no geometric "
                                      f"answer, so the run is aborted (raise the setting motion_safety_time, or "
                                      f"lower motion_budget)", arm=arm, seconds=res.seconds, checks=res.checks,
                                      limit=self.planner.safety_time)
        at = {MotionStatus.GOAL_IN_COLLISION: "goal", MotionStatus.START_IN_COLLISION: "start",
              MotionStatus.COLLISION: "path"}.get(res.status)
        if res.collision is not None and at is not None:
            return self.collision(res.collision, at, arm=arm, target=goal.p, status=res.status.value)
        if res.status is MotionStatus.NO_IK:
            return Reason("no_ik", arm=arm, target=goal.p, at="line", status=res.status.value, detail=res.reason)
        return Reason("no_path", arm=arm, target=goal.p, status=res.status.value, detail=res.reason)

    def _ik(self, state: SimState, arm: str, goal: Pose, allow: Sequence[Allow],
            rng: np.random.Generator, avoid: np.ndarray | None = None) -> tuple[np.ndarray | None, Reason | None]:
        """A collision-free IK solution for ``goal`` (the most comfortable of ``best_of``), or why there is none.

        ``avoid``: configurations (one per row) tried before; a solution within :data:`IK_DISTINCT` of one
        of them in every joint is the same solution and is not taken."""
        self.apply(state)
        w = self.planner.exact
        w.sync(self.scene, attachments=self.attachments(state))
        hits: list[CollisionResult] = []

        def accept(q: np.ndarray) -> bool:
            if avoid is not None and len(avoid) and \
                    bool(np.any(np.max(np.abs(np.asarray(avoid) - q), axis=1) < IK_DISTINCT)):
                return False
            with self.stats.timing("collision"):
                r = w.check_arm(arm, q, allow=list(allow))
            if not r.ok:
                hits.append(r)
                self._touch(r)
            return r.ok

        s = self.settings
        with self.stats.timing("ik"):
            q = self.model.ik(arm, goal, seed_q=self.arm_q(state, arm), rng=rng, attempts=s.ik_attempts,
                              base=self.model.base_of(state.robot),
                              accept=accept, best_of=s.best_of)
        if q is not None:
            return q, None
        if hits:
            last = self.collision(hits[-1])
            return None, Reason("collision", arm=arm, target=goal.p, at="ik", pair=last.pair, more=last.more)
        return None, Reason("no_ik", arm=arm, target=goal.p)

    def _track_line(self, arm: str, poses: Sequence[Pose], q0: np.ndarray, max_jump: float = 0.25, *,
                    base: Mapping[str, float] | None = None, together: bool = False) -> np.ndarray | None:
        """The configuration at the end of tracking ``poses`` from ``q0`` as the straight-line planner does
        (:func:`~grounding.sim.motion.track_line`; ``base``: a mobile base's joint values; ``together``: the arm
        moves in step with another, whose steps the planner does not halve)."""
        with self.stats.timing("ik"):
            rows = track_line(self.model, arm, poses, q0, max_jump=max_jump, base=base,
                              bisections=0 if together else LINE_BISECTIONS)
        return None if rows is None else rows[-1]

    def move_arm(self, state: SimState, arm: str, goal: Pose, ctx: OpContext, *, allow: Sequence[Allow],
                 line: bool | None = None) -> OpOutcome:
        """Move ``arm``'s tool frame to ``goal``: a straight line when near, else IK + RRTConnect."""
        start = self.tcp(state, arm)
        straight = self._near(start, goal) if line is None else line
        q0 = self.arm_q(state, arm)
        if ctx.dry:  # goal configuration only: IK (continuous for a straight line) + collision check
            if straight:
                q = self._track_line(arm, linear_poses(start, goal), q0, base=self.model.base_of(state.robot))
                if q is None:
                    return OpOutcome.failed(state, Reason("no_ik", arm=arm, target=goal.p, at="line"), arm)
                after = self.with_arm(state, arm, q)
                hit = self.check(after, allow)
                if not hit.ok:
                    return OpOutcome.failed(state, self.collision(hit, "goal", arm=arm, target=goal.p), arm)
                return OpOutcome(True, after)
            q, why = self._ik(state, arm, goal, allow, ctx.rng, ctx.memo.get("avoid"))
            if q is None:
                assert why is not None
                return OpOutcome.failed(state, why, arm)
            ctx.memo["goal"] = q
            return OpOutcome(True, self.with_arm(state, arm, q))
        self.apply(state)
        atts = self.attachments(state)
        if straight:
            with self.stats.timing("motion"):
                res = self.planner.cartesian(self.scene, arm, linear_poses(start, goal), start_q=q0,
                                             allow=allow, attachments=atts)
            if not res.ok:
                return OpOutcome.failed(state, self._motion_reason(res, arm, goal), arm)
            return self._moved(state, {arm: res.path})
        if "goal" in ctx.memo:  # found and checked before any motion planning (filter-first)
            q = ctx.memo["goal"]
        else:
            found, why = self._ik(state, arm, goal, allow, ctx.rng)
            if found is None:
                assert why is not None
                return OpOutcome.failed(state, why, arm)
            q = found
        if ctx.lines:
            return self.unplanned(state, arm, q)
        seed = int(ctx.rng.integers(1, 2**31 - 1))
        with self.stats.timing("motion"):
            res = self.planner.plan(self.scene, arm, q, start_q=q0, seed=seed, allow=allow, attachments=atts)
        if res.checks:
            self.stats.record_work("motion", res.status.value, res.checks, res.seconds)
        if not res.ok:  # a safety timeout raises here (see _motion_reason)
            return OpOutcome.failed(state, self._motion_reason(res, arm, goal), arm)
        return self._moved(state, {arm: res.path})

    def unplanned(self, state: SimState, arm: str, q: np.ndarray) -> OpOutcome:
        """Where an RRT-Connect query of ``arm`` to ``q`` ends, without planning it (``OpContext.lines``): its
        path's last row is the goal within the joint limits (:meth:`~grounding.sim.MotionPlanner.plan`)."""
        m = self.model.arm(arm)
        return OpOutcome(True, self.with_arm(state, arm, np.clip(np.asarray(q, dtype=float), m.lower, m.upper)))

    def move_joints(self, state: SimState, arm: str, q: np.ndarray, rng: np.random.Generator, *,
                    allow: Sequence[Allow], goal: Pose, kind: str = "motion") -> OpOutcome:
        """Plan ``arm`` (with what it holds) from where ``state`` has it to the configuration ``q``: RRT-Connect,
        bounded by work (``Settings.motion_budget``), timed and its work recorded as ``kind`` (``motion``; a
        mobile base's drive: ``base_motion``). ``goal``: the tool frame there, what a failure names."""
        self.apply(state)
        seed = int(rng.integers(1, 2**31 - 1))
        with self.stats.timing(kind):
            res = self.planner.plan(self.scene, arm, q, start_q=self.arm_q(state, arm), seed=seed, allow=allow,
                                    attachments=self.attachments(state))
        if res.checks:
            self.stats.record_work(kind, res.status.value, res.checks, res.seconds)
        if not res.ok:  # a safety timeout raises here (see _motion_reason)
            return OpOutcome.failed(state, self._motion_reason(res, arm, goal), arm)
        return self._moved(state, {arm: res.path})

    def _moved(self, state: SimState, paths: Mapping[str, np.ndarray]) -> OpOutcome:
        after = state
        for arm, path in paths.items():
            after = self.with_arm(after, arm, path[-1])
        return OpOutcome(True, after, segments=(Segment("path", tuple(paths), paths=dict(paths)),))
