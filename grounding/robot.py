"""The robot's own operations, simulated kinematically in a planning state.

A template body only names operations (:mod:`grounding.ops`); the robot
decides how to do them. :data:`OPERATIONS` is the one table from operation
names to the :class:`Robot` methods that implement them (convention 4). Each
method takes a :class:`~grounding.simstate.SimState`, simulates its operation
— IK with joint limits, collision checks, collision-free motion planning —
and returns an :class:`~grounding.simstate.OpOutcome`: ok or failed with a
reason, the state after it and the trajectory pieces for execution. Nothing
here touches the world graph or the execution scene: the robot is a
:class:`~grounding.planning.PlanningScene`, a private, never-stepped SAPIEN
scene that it teleports to the state it is asked about, mirrored by the
motion planner's FCL worlds.

How the operations are done:

* ``plan_to``: the target is resolved in the current state — relative to an
  object's (link's) pose, or, for a held object (``Target.moving``), the
  object's goal composed with the grasp. A goal within
  ``Settings.cartesian_reach`` is reached in a straight line (a final
  approach, a lowering); a farther one by IK (limits respected, the most
  comfortable of ``best_of`` solutions) and RRTConnect with a post-check.
* Expected contacts are allowed explicitly and narrowly (see :mod:`grounding.planning`).
* ``move_hand``: the fingers must not hit anything but what the hand closes
  on; a pre-grasp opening (a closing ``move_hand`` followed by a narrower one)
  must leave the fingers clear even of that object.
* ``bind``: the object then moves with the hand and collides as part of the
  arm. A static articulated object (a dispenser) does not move: the hand
  follows its link as the joint moves (``follow``).
* ``release`` lets go; an object within 1 cm above a support area is set
  down on it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from kb.errors import GroundingError
from kb.pose import Pose

from .ops import Op, Target
from .planning import PlanningScene
from .reasons import Reason
from .rigid import repeats_at_goal, tcp_rigid_links
from .goalpass import Goals, copied
from .sim.collision import Allow
from .simstate import Held, OpContext, OpOutcome, Segment, SimState

__all__ = ["OPERATIONS", "OpContext", "Robot", "Simulation"]


#: where a failure of a straight motion or a hand's follows from the configuration an IK query chose before it
#: (:attr:`Reason.at <grounding.reasons.Reason.at>`): no IK along the line, a collision at its end or on it,
#: fingers that hit something as they open or close, or cut into the object at the pre-grasp opening
FOLLOWS_FROM_IK = ("line", "goal", "path", "opening", "closing", "pregrasp")


@dataclass(frozen=True, eq=False)
class Simulation:
    """The outcome of simulating one alternative's operations in order."""

    ok: bool
    state: SimState
    #: what to execute; for a failure, what was planned before the failed operation (none if the goal check failed)
    segments: tuple[Segment, ...] = ()
    reason: str = ""
    op: str = ""  # the operation that failed, as text
    op_index: int = -1
    manipulator: str = ""
    obj: str = ""
    #: "filter" when the goal check before motion planning failed; "unplanned" for a success whose motions were
    #: not planned (the next step fails at every alternative from its goals: :mod:`grounding.lookahead`)
    phase: str = ""
    why: Reason | None = None  # the failure as data (``reason`` is its sentence)
    parked: Sequence[str] = ()  # other arms parked out of the way (:meth:`Robot.simulate`)
    before: SimState | None = None  # for a failure: the state before the failed operation
    #: a filter-pass failure that followed from the IK solution drawn for an earlier operation, which the
    #: robot would draw again were any of its ``Settings.ik_retries`` left (another draw may avoid it)
    drawn: bool = False


class Robot(PlanningScene):
    """One robot's operations (:data:`OPERATIONS`) against the objects of its planning scene.

    Construction as :class:`~grounding.planning.PlanningScene`.
    """

    #: the last filter pass of :meth:`simulate` with ``goals_only`` that passed (reused by the next full one)
    _goals: tuple[Goals, ...] = ()

    # -- operations ----------------------------------------------------------------------
    def run(self, state: SimState, op: Op, ctx: OpContext) -> OpOutcome:
        """Simulate one operation by its name in :data:`OPERATIONS`."""
        if op.name not in OPERATIONS:
            raise GroundingError(f"unknown operation {op.name!r}; operations: {', '.join(OPERATIONS)}")
        if self.provides is not None and op.name not in self.provides:
            return OpOutcome.failed(state, Reason("not_provided", robot=self.model.name, detail=op.name),
                                    op.manipulators[0] if op.manipulators else "")
        for m in op.manipulators:
            self.model.arm(m)
        out = OPERATIONS[op.name](self, state, op, ctx)
        if not out.ok and not out.manipulator and op.manipulators:
            out = out.failed_as(out.state, op.manipulators[0], out.obj)
        return out

    def move_hand(self, state: SimState, op: Op, ctx: OpContext) -> OpOutcome:
        """Set the finger opening; the fingers must not hit anything but what the hand closes on."""
        m, opening = op.manipulators[0], float(op.args[0])
        arm = self.model.arm(m)
        robot = dict(state.robot)
        robot.update(zip(arm.finger_joints, arm.fingers_for(opening)))
        after = state.replace(robot=robot)
        before_opening = arm.opening_of(state.robot[j] for j in arm.finger_joints)
        closing = opening < before_opening - 1e-9
        allow = self.allowed(state, (m,), touching=state.reach.get(m) if closing else None, consumed=ctx.consumed)
        hit = self.check(after, allow)
        if not hit.ok:
            return OpOutcome.failed(state, self.collision(hit, "closing" if closing else "opening", arm=m),
                                    m, state.reach.get(m, ""))
        if closing and ctx.pregrasp:
            cut = self._cuts_into(state, after, m, allow)
            if cut is not None:
                return OpOutcome.failed(state, Reason("collision", arm=m, obj=cut[1].split("/")[0], pair=cut,
                                                      at="pregrasp", value=opening), m, cut[1].split("/")[0])
        return OpOutcome(True, after, segments=(Segment("hand", (m,), value=opening),))

    def _cuts_into(self, state: SimState, after: SimState, m: str,
                   allow: Sequence[Allow]) -> tuple[str, str] | None:
        """The (finger, object part) pair where the fingers at a pre-grasp opening already intersect the object
        they close on (``None`` if they do not).

        A pre-grasp is meant to leave the fingers clear of the object; contact
        between a hand and what it holds is otherwise allowed, so the object is
        checked here as if it were not held.
        """
        h = state.held.get(m)
        obj = h.obj if h is not None else state.reach.get(m)
        if obj is None or obj not in self.specs:
            return None
        free = after.replace(held={a: x for a, x in after.held.items() if x.obj != obj})
        fingers = set(self.model.arm(m).finger_links)
        keep = [a for a in allow if not (isinstance(a, tuple) and obj in a)]
        res = self.check(free, keep)
        pairs = [(a, b) for a, b in res.pairs if (a in fingers and b.split("/")[0] == obj) or
                 (b in fingers and a.split("/")[0] == obj)]
        if not pairs:
            return None
        a, b = pairs[0]
        return (a, b) if a in fingers else (b, a)

    def tool_goal(self, state: SimState, m: str, target: Target) -> tuple[Pose | None, Reason | None]:
        """The tool frame's world goal for ``target``, or why there is none."""
        base = target.pose if target.ref is None else self.link_world(state, target.ref, target.link) * target.pose
        if target.moving is None:
            return base, None
        h = state.held.get(m)
        if h is None or h.obj != target.moving:
            return None, Reason("not_held", arm=m, obj=target.moving)
        geo = self._spec(h.obj).geometry
        return base * geo.link_pose(h.link, state.joint_values(h.obj)) * h.relative.inv(), None

    def plan_to(self, state: SimState, op: Op, ctx: OpContext) -> OpOutcome:
        """Move a manipulator so that its tool frame (or the object it holds) reaches a target."""
        m, target = op.manipulators[0], op.args[0]
        if not isinstance(target, Target):
            raise GroundingError(f"plan_to needs a Target, got {target!r}")
        if not target.backoff:
            return self._plan_to(state, m, target, ctx)
        # the pose, then its backoffs while every IK solution collides (the same one in both passes)
        goals = (target.pose, *target.backoff)
        first: OpOutcome | None = None
        start = int(ctx.memo["backoff"][0]) if "backoff" in ctx.memo else 0
        for k in range(start, len(goals)):
            out = self._plan_to(state, m, replace(target, pose=goals[k], backoff=()), ctx)
            if out.ok:
                ctx.memo["backoff"] = np.array([k])
                return out
            first = first or out
            if out.why is None or out.why.kind != "collision" or out.why.at != "ik":
                break
        assert first is not None
        return first

    def _plan_to(self, state: SimState, m: str, target: Target, ctx: OpContext) -> OpOutcome:
        obj = target.moving or target.ref or ""
        goal, why = self.tool_goal(state, m, target)
        if goal is None:
            assert why is not None
            return OpOutcome.failed(state, why, m, obj)
        # The fingers may touch the object the hand moves to only on a final straight approach: a
        # planned path (to a pre-grasp pose) must stay clear of it, or the physics knocks it over.
        touching = target.ref if target.moving is None and target.ref not in state.holder(target.ref or "") \
            and self._near(self.tcp(state, m), goal) else None
        allow = self.allowed(state, (m,), touching=touching, consumed=ctx.consumed)
        out = self.move_arm(state, m, goal, ctx, allow=allow)
        if not out.ok:
            return out.failed_as(state, m, obj)
        reach = dict(out.state.reach)
        if target.moving is None and target.ref is not None:
            reach[m] = target.ref
        else:
            reach.pop(m, None)
        return OpOutcome(True, out.state.replace(reach=reach), segments=out.segments)

    def retreat(self, state: SimState, op: Op, ctx: OpContext) -> OpOutcome:
        """Move the tool frame straight by an offset (world axes or the tool's own)."""
        m = op.manipulators[0]
        offset, frame = op.args
        start = self.tcp(state, m)
        goal = start * Pose(tuple(offset)) if frame == "tool" else Pose(tuple(np.add(start.p, offset)), start.q)
        held = state.held.get(m)
        out = self.move_arm(state, m, goal, ctx, allow=self.allowed(state, (m,), consumed=ctx.consumed), line=True)
        if not out.ok:
            return out.failed_as(state, m, held.obj if held else state.reach.get(m, ""))
        return out

    def bind(self, state: SimState, op: Op, ctx: OpContext) -> OpOutcome:
        """From now on the object (its ``link``) moves with the hand, or the hand with a fixed link."""
        m = op.manipulators[0]
        obj, link = op.args[0], (op.args[1] if len(op.args) > 1 else "base")
        spec = self._spec(obj)
        if m in state.held:
            return OpOutcome.failed(state, Reason("already_holding", arm=m, obj=state.held[m].obj), m, obj)
        if any(h.obj == obj and h.link == link for h in state.held.values()):
            return OpOutcome.failed(state, Reason("already_held", arm=m, obj=obj, link=link), m, obj)
        if spec.static and not spec.geometry.articulated:
            return OpOutcome.failed(state, Reason("static", arm=m, obj=obj), m, obj)
        tcp, at = self.tcp(state, m), self.link_world(state, obj, link)
        if at.distance(tcp)[0] > 0.5:
            return OpOutcome.failed(state, Reason("too_far", arm=m, obj=obj, link=link, value=at.distance(tcp)[0]),
                                    m, obj)
        held = dict(state.held)
        held[m] = Held(obj, link, tcp.inv() * at, ctx.grasp, fixed=spec.static)
        return OpOutcome(True, state.replace(held=held),
                         segments=(Segment("bind", (m,), obj=obj, link=link, fixed=spec.static),))

    def release(self, state: SimState, op: Op, ctx: OpContext) -> OpOutcome:
        """Let go of the object; set it down on a support area just below it."""
        m, obj = op.manipulators[0], op.args[0]
        h = state.held.get(m)
        if h is None or h.obj != obj:
            return OpOutcome.failed(state, Reason("not_held", arm=m, obj=obj), m, obj)
        held = {a: x for a, x in state.held.items() if a != m}
        after = state.replace(held=held)
        if not h.fixed and not any(x.obj == obj for x in held.values()):
            after = self._set_down(after, obj)
        return OpOutcome(True, after, segments=(Segment("release", (m,), obj=obj, link=h.link, fixed=h.fixed),))

    def _set_down(self, state: SimState, obj: str) -> SimState:
        pose = state.poses[obj]
        for name, area in sorted(self.supports.items()):
            if name == obj or name in state.removed or name not in state.poses:
                continue
            top = state.poses[name] * area.offset
            local = top.inv() * pose
            if abs(local.p[0]) <= area.size[0] / 2 and abs(local.p[1]) <= area.size[1] / 2 and 0 <= local.p[2] <= 0.01:
                poses = dict(state.poses)
                poses[obj] = Pose((pose.p[0], pose.p[1], pose.p[2] - local.p[2]), pose.q)
                return state.replace(poses=poses)
        return state

    def squeeze(self, state: SimState, op: Op, ctx: OpContext) -> OpOutcome:
        """Raise the grip force on what the hand holds (0: back to the holding grip)."""
        m, force = op.manipulators[0], float(op.args[0])
        if m not in state.held:
            return OpOutcome.failed(state, Reason("empty_hand", arm=m), m)
        return OpOutcome(True, state, segments=(Segment("squeeze", (m,), value=force),))

    def follow(self, state: SimState, op: Op, ctx: OpContext) -> OpOutcome:
        """Move the hands holding ``obj`` so that it passes through the waypoints (pose + joints)."""
        arms, (obj, waypoints) = op.manipulators, op.args
        geo = self._spec(obj).geometry
        held = {}
        for a in arms:
            h = state.held.get(a)
            if h is None or h.obj != obj:
                return OpOutcome.failed(state, Reason("not_held", arm=a, obj=obj), a, obj)
            held[a] = h
        values = state.joint_values(obj)
        poses: dict[str, list[Pose]] = {a: [] for a in arms}
        for wp in waypoints:
            values = {**values, **dict(wp.joints)}
            for a, h in held.items():
                poses[a].append(wp.pose * geo.link_pose(h.link, values) * h.relative.inv())
        allow = self.allowed(state, arms, consumed=ctx.consumed)
        if ctx.dry:
            after = state
            for a in arms:
                q = self._track_line(a, poses[a], self.arm_q(state, a), base=self.model.base_of(state.robot),
                                     together=len(arms) > 1)
                if q is None:
                    return OpOutcome.failed(state, Reason("no_ik", arm=a, obj=obj, target=poses[a][-1].p,
                                                          at="follow"), a, obj)
                after = self.with_arm(after, a, q)
            done = self._followed(after, obj, waypoints[-1].pose, values)
            hit = self.check(done, allow)
            return OpOutcome(True, done) if hit.ok else \
                OpOutcome.failed(state, self.collision(hit, "end", arm=arms[0], obj=obj), arms[0], obj)
        self.apply(state)
        with self.stats.timing("motion"):
            res = self.planner.follow(self.scene, poses, allow=allow, attachments=self.attachments(state))
        if not res.ok:
            return OpOutcome.failed(state, replace(self._motion_reason(res, arms[0], poses[arms[0]][-1]), obj=obj),
                                    arms[0], obj)
        moved = self._moved(state, res.paths)
        return OpOutcome(True, self._followed(moved.state, obj, waypoints[-1].pose, values), segments=moved.segments)

    def _followed(self, state: SimState, obj: str, pose: Pose, values: Mapping[str, float]) -> SimState:
        joints = {k: dict(v) for k, v in state.joints.items()}
        if values:
            joints[obj] = dict(values)
        poses = dict(state.poses)
        if not self._spec(obj).static:
            poses[obj] = pose
        return state.replace(joints=joints, poses=poses)

    # -- alternatives --------------------------------------------------------------------
    def blocker(self, why: Reason | None, arm: str, state: SimState | None = None) -> str:
        """The other manipulator whose links, or the object it holds in ``state``, ``why``'s colliding
        pair names (``""`` if none)."""
        if why is None or why.pair is None:
            return ""
        held = {n: h.obj for n, h in state.held.items()} if state is not None else {}
        return next((n for n in self.model.arms if n != arm for part in why.pair
                     if part in self.model.arm(n).links or (n in held and part.split("/")[0] == held[n])), "")

    def park(self, state: SimState, arm: str, ctx: OpContext,
             away: tuple[float, float, float] | None = None) -> OpOutcome:
        """Move ``arm`` (with what it holds) out of another arm's way: to its home configuration
        (``pc:home``), or with ``away`` (the other arm's goal) to the first collision-free of
        :meth:`~grounding.sim.RobotModel.rest_poses`, farthest from it. A collision-checked goal, and in the
        planning pass an RRT-Connect path like any other motion."""
        allow = self.allowed(state, (arm,), consumed=ctx.consumed)
        goals = [np.asarray(self.model.arm(arm).home, dtype=float)] if away is None else \
            self.model.rest_poses(arm, away)
        q, after, hit = None, state, None
        for cand in goals:
            after = self.with_arm(state, arm, cand)
            hit = self.check(after, allow)
            if hit.ok:
                q = cand
                break
        if q is None:
            if hit is None:  # no rest pose farther from ``away`` than home
                return OpOutcome.failed(state, Reason("no_ik", arm=arm, target=away, at="rest"), arm)
            return OpOutcome.failed(state, self.collision(hit, "goal", arm=arm, target=self.tcp(after, arm).p), arm)
        if ctx.dry:
            return OpOutcome(True, after)
        if ctx.lines:
            return self.unplanned(state, arm, q)
        return self.move_joints(state, arm, q, ctx.rng, allow=allow, goal=self.tcp(after, arm))

    def parkable(self, state: SimState, arm: str) -> bool:
        """Whether ``arm`` may be parked: it is not at home already, and its hand is empty or holds an
        object alone that moves with it (not a fixed link, not an object in both hands)."""
        home = np.asarray(self.model.arm(arm).home, dtype=float)
        h = state.held.get(arm)
        if h is not None and (h.fixed or any(a != arm and x.obj == h.obj for a, x in state.held.items())):
            return False
        return float(np.max(np.abs(self.arm_q(state, arm) - home))) > 1e-6

    def simulate(self, state: SimState, ops: Sequence[Op], *, rng: np.random.Generator, grasp: str = "",
                 removes: Sequence[str] = (), goals_only: bool = False,
                 ahead: Callable[[SimState], bool] | None = None) -> Simulation:
        """Simulate an alternative's operations in order.

        With ``Settings.filter_first`` a first pass checks only the goal configuration of every
        operation (IK + collision, no motion planning); the second pass plans the motions to
        exactly those configurations, so it meets the same states. Each operation has one random
        generator for both passes, so the variants make the same choices: they differ only in
        when a goal that cannot be reached is found out.

        **Another IK solution**: in the filter pass, when a straight motion or a hand's operation fails
        from the configuration an earlier ``plan_to`` of the same arm chose by IK (the forearm on the
        table at the end of the approach, no IK along the lift), that ``plan_to`` draws another solution,
        unlike those tried (:data:`~grounding.planning.IK_DISTINCT`), from a generator of its own seed and
        the retry's number, and the operations after it are simulated again: at most
        ``Settings.ik_retries`` times per operation (:meth:`_retry_from`). A count, so the same seed
        gives the same solutions.

        **The other arm in the way**: when an operation of one arm fails on a collision with the
        links of another arm of the robot (:meth:`blocker`) that is not at home and holds nothing or
        an object of its own (:meth:`parkable`) — an idle arm left where it last placed something,
        or waiting with a block in hand — that arm is parked at its home
        (:meth:`park`, a planned motion executed like any other, its segments' ``op`` is ``park``)
        before the failed operation, and the alternative is simulated again from the start with
        the same random draws for its own operations. If it is in the way again at home (the PR2's
        home is in front of its torso), it is parked instead at the rest pose farthest from the
        failed operation's goal (:meth:`~grounding.sim.RobotModel.rest_poses`; not with ``Settings.park_away`` off)
        and the alternative simulated once more. Each
        arm is parked at most once per simulation, and moved to at most two rest poses per alternative. A park is kept only if the alternative then works: otherwise (the park itself
        failed, or the alternative failed again — on the parked arm at home, or on anything else)
        the failure is the one without parking, its reason naming the arm in the way
        (``Reason.blocker``; ``detail``: what happened with it parked), and ``parked`` says it was tried.

        ``goals_only``: every simulation of the loop is the filter pass alone (a success then means that the goal
        configurations pass, with the arms parked as they were); the passes of the last such call are kept
        (:mod:`grounding.goalpass`), and the same alternative simulated next from the same state with the same
        generator takes a failed one over and continues from the one that passed to its motions. ``ahead``:
        called with the state after the
        filter pass before any motion is planned (:mod:`grounding.lookahead`); when it says no, the alternative
        is returned grounded without motion (``phase`` ``unplanned``, no segments).
        """
        seeds = rng.integers(2**62, size=len(ops))
        parks: list[tuple[int, str, tuple[float, float, float] | None]] = []  # (before op k, arm, away or home)
        first: Simulation | None = None  # the failure without any arm parked
        if goals_only:
            self._goals = ()
        while True:
            touched = set(self.touched)
            sim = self._simulate(state, ops, seeds, parks, grasp, removes, goals_only=goals_only, ahead=ahead,
                                 keep=goals_only)
            if goals_only and not sim.ok:  # kept with what its failed checks named (grounding.repeats reads it)
                self._goals += (Goals(state, tuple(ops), tuple(int(x) for x in seeds), tuple(parks), grasp,
                                      tuple(removes), (), (), {}, state, sim, frozenset(self.touched - touched)),)
            if sim.ok:
                return sim
            first = first or sim
            n = "" if sim.phase == "park" else self.blocker(sim.why, sim.manipulator, sim.before)
            if n and all(a != n for _, a, _ in parks) and sim.before is not None and self.parkable(sim.before, n):
                parks.append((sim.op_index, n, None))
                continue
            at_home = next((i for i, (_, a, away) in enumerate(parks) if a == n and away is None), None)
            if n and at_home is not None and self.settings.park_away and sim.why is not None \
                    and sim.why.target is not None:
                # parked at home and still in the way: a rest pose away from the goal it is in the way of
                parks[at_home] = (parks[at_home][0], n, sim.why.target)
                continue
            # nothing (more) to park, or parking did not make the alternative work: the failure as it
            # was without parking, naming the arm in the way and, if one was parked, what happened then
            assert first.why is not None and sim.why is not None
            blocker = parks[0][1] if parks else n
            if not blocker:
                return first
            why = replace(first.why, blocker=blocker, detail=sim.why.text() if parks else first.why.detail)
            return replace(first, why=why, reason=why.text(), parked=sim.parked)

    def check_goals(self, state: SimState, ops: Sequence[Op], *, rng: np.random.Generator, grasp: str = "",
                    removes: Sequence[str] = ()) -> Simulation:
        """The filter pass of :meth:`simulate` alone, no arm parked: every operation's goal configuration
        (IK, straight lines tracked, collision checks), with the same draws and IK retries, and no motion
        planned. A geometric question that needs no motion planning (which grasp an arm can take)."""
        return self._simulate(state, ops, rng.integers(2**62, size=len(ops)), (), grasp, removes, goals_only=True)

    def _retry_from(self, ops: Sequence[Op], memos: Sequence[Mapping[str, np.ndarray]], retries: Sequence[int],
                    k: int, out: OpOutcome) -> int | None:
        """The operation whose IK solution to replace after operation ``k`` failed in the filter pass, or
        ``None``.

        It is the latest earlier operation of the same arm that chose its goal configuration by IK (its
        ``memo`` holds it), when every operation after it up to ``k`` moves that arm in a straight line or
        moves its hand (they follow from that configuration alone), ``k`` failed there (a straight motion
        with no IK along it or ending in a collision, a hand that hit something: :data:`FOLLOWS_FROM_IK`),
        and fewer than ``Settings.ik_retries`` other solutions were tried for it.
        """
        j = self._drawn_from(ops, memos, k, out)
        return j if j is not None and retries[j] < self.settings.ik_retries else None

    def _drawn_from(self, ops: Sequence[Op], memos: Sequence[Mapping[str, np.ndarray]], k: int,
                    out: OpOutcome) -> int | None:
        """The operation whose IK solution operation ``k``'s failure followed from (see :meth:`_retry_from`,
        whatever the retries left), or ``None``."""
        why = out.why
        if why is None or why.at not in FOLLOWS_FROM_IK or not ops[k].manipulators:
            return None
        arm = ops[k].manipulators[0]
        if why.kind == "collision" and why.at == "goal" and self._rigid_hit(arm, why):
            return None  # where the tool frame ends, those links end with any solution (grounding.rigid)
        for j in range(k - 1, -1, -1):
            if tuple(ops[j].manipulators[:1]) != (arm,):
                return None
            if "goal" in memos[j]:
                return j
        return None

    def _rigid_hit(self, arm: str, why: Reason) -> bool:
        """Whether the goal collision ``why`` names (the last failed check) comes back with any IK solution
        (:func:`~grounding.rigid.repeats_at_goal`)."""
        hit = self.last_hit
        if hit is None or why.pair is None or not hit.pairs or sorted(why.pair) != sorted(hit.pairs[0]):
            return False
        if arm not in self._rigid:
            self._rigid[arm] = tcp_rigid_links(self.model, arm)
        held = self._applied.held if self._applied is not None else {}
        return repeats_at_goal(hit.pairs, self._rigid[arm], {h.obj for a, h in held.items() if a == arm and not h.fixed},
                               set(self.specs) - {h.obj for h in held.values()}, self.model.link_names)

    def _simulate(self, state: SimState, ops: Sequence[Op], seeds: np.ndarray,
                  parks: Sequence[tuple[int, str, tuple[float, float, float] | None]],
                  grasp: str, removes: Sequence[str], *, goals_only: bool = False,
                  ahead: Callable[[SimState], bool] | None = None, keep: bool = False) -> Simulation:
        """One simulation of ``ops`` with the arms of ``parks`` parked before their operations (``goals_only``:
        the filter pass alone; ``keep``: keep a pass that passed, :mod:`grounding.goalpass`).

        A failed :class:`Simulation` has ``before``, the state before the failed operation;
        ``phase`` is ``park`` when parking failed (``manipulator``: the arm parked)."""
        pregrasp = {k for k, (op, nxt) in enumerate(zip(ops, ops[1:])) if op.name == nxt.name == "move_hand"
                    and op.manipulators == nxt.manipulators and float(nxt.args[0]) < float(op.args[0])}
        modes = ["goals"] if goals_only else ["goals", "motion"] if self.settings.filter_first else ["motion"]
        memos: list[dict[str, np.ndarray]] = [{} for _ in ops]
        rngs = [np.random.default_rng(int(x)) for x in seeds]  # one per operation, shared by both passes:
        park_rngs = {(k, a): np.random.default_rng([int(seeds[k]), j + 1]) for j, (k, a, _) in enumerate(parks)}
        parked = sorted({a for _, a, _ in parks})
        retries = [0] * len(ops)  # other IK solutions tried per operation (the filter pass only)
        reuse = not goals_only and self.settings.filter_first
        kept = None if not reuse else next((g for g in self._goals if g.fits(state, ops, seeds, parks, grasp, removes)),
                                            None)
        if kept is not None and kept.failed is not None:  # failed just now (a look-ahead): the same failure
            self.touched.update(kept.touched)
            return kept.failed
        after: SimState | None = None  # where the goals pass ended (with ``ahead``)
        saved: tuple[Any, ...] = ()  # the draws after the goals pass, for the motion pass after a lines pass
        m = 0
        while m < len(modes):  # the same draws with and without filter-first
            mode, m = modes[m], m + 1
            dry, lines = mode == "goals", mode == "lines"
            s = state
            segments: list[Segment] = []
            before: list[SimState] = [state] * len(ops)  # the state before each operation (and its parks)
            k = 0
            if dry and kept is not None:
                # its goals passed just now (a look-ahead): the same draws, continued from where that pass ended
                memos, rngs, park_rngs = copied(kept.memos, kept.rngs, kept.park_rngs)
                s, k = kept.end, len(ops)
                self._goals = tuple(g for g in self._goals if g is not kept)
            while k < len(ops):
                op = ops[k]
                before[k] = s
                out = OpOutcome(True, s)
                for kk, a, away in parks:
                    if kk != k:
                        continue
                    out = self.park(s, a, OpContext(park_rngs[(kk, a)], dry, consumed=tuple(removes), lines=lines),
                                    away)
                    if not out.ok:
                        break
                    s = out.state
                    segments.extend(replace(seg, op="park") for seg in out.segments)
                if parks and not out.ok and not lines:
                    return Simulation(False, state, (), out.reason, f"park({out.manipulator})", k, out.manipulator,
                                      "", "park", out.why, parked, s)
                if out.ok:
                    out = self.run(s, op, OpContext(rngs[k], dry, grasp, tuple(removes), memos[k], k in pregrasp,
                                                    lines))
                if not out.ok and lines:
                    break  # found without its RRT queries: the motion pass finds it with them
                if not out.ok and dry:
                    j = self._retry_from(ops, memos, retries, k, out)
                    if j is not None:  # another IK solution for operation j, then on from there
                        memos[j] = {"avoid": np.vstack([*memos[j].get("avoid", ()), memos[j]["goal"]])}
                        retries[j] += 1
                        rngs[j] = np.random.default_rng([int(seeds[j]), retries[j]])
                        for i in range(j + 1, k + 1):
                            memos[i], rngs[i] = {}, np.random.default_rng(int(seeds[i]))
                        park_rngs.update({(kk, a): np.random.default_rng([int(seeds[kk]), n + 1])
                                          for n, (kk, a, _) in enumerate(parks) if j <= kk <= k})
                        s, k = before[j], j
                        continue
                if not out.ok:  # what was planned before the failed operation (nothing in the filter pass)
                    return Simulation(False, state, () if dry else tuple(segments), out.reason, str(op), k,
                                      out.manipulator, out.obj, "filter" if dry else "", out.why, parked, s,
                                      drawn=dry and self._drawn_from(ops, memos, k, out) is not None)
                s = out.state
                segments.extend(replace(seg, op=op.name) for seg in out.segments)
                k += 1
            if keep:  # kept for the same alternative's full simulation (grounding.goalpass)
                kept_memos, kept_rngs, kept_parks = copied(memos, rngs, park_rngs)
                self._goals += (Goals(state, tuple(ops), tuple(int(x) for x in seeds), tuple(parks), grasp,
                                      tuple(removes), tuple(kept_memos), tuple(kept_rngs), kept_parks, s),)
            if lines:
                end = s.replace(removed=s.removed | frozenset(removes)) if removes else s
                if k == len(ops) and end == after:  # it ends where its goals did: the next step's look-ahead holds
                    assert after is not None
                    return Simulation(True, after, (), parked=parked, phase="unplanned")
                memos, rngs, park_rngs = copied(*saved)  # plan every motion (the draws as after the goals)
                continue
            if not dry or goals_only:
                if removes:
                    s = s.replace(removed=s.removed | frozenset(removes))
                    segments += [Segment("remove", obj=r) for r in removes]
                return Simulation(True, s, tuple(segments), parked=parked)
            if ahead is not None:  # the goals pass: is the next step worth planning these motions for?
                after = s.replace(removed=s.removed | frozenset(removes)) if removes else s
                if not ahead(after):  # no: its straight lines and checks alone (cheap), then perhaps the motions
                    saved = copied(memos, rngs, park_rngs)
                    modes.insert(m, "lines")
        raise AssertionError("unreachable")  # pragma: no cover

Operation = Callable[[Robot, SimState, Op, OpContext], OpOutcome]

#: the one table from operation names (as template bodies write them) to the robot's methods
OPERATIONS: dict[str, Operation] = {
    "move_hand": Robot.move_hand,
    "plan_to": Robot.plan_to,
    "bind": Robot.bind,
    "release": Robot.release,
    "squeeze": Robot.squeeze,
    "follow": Robot.follow,
    "retreat": Robot.retreat,
}
