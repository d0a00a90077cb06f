"""Execution monitoring: execute a grounded plan step by step, compare the physics with the expectation.

:class:`MonitoredExecution` owns one physics scene for a whole run (recoveries
continue in it). For each chosen step it injects the seeded faults
(:mod:`grounding.faults`), executes the step's segments, and compares the
physics with the state grounding expected after the step
(:attr:`ChosenStep.after <grounding.engine.ChosenStep.after>`):

* every object the step expected in a hand must still be held there
  (``slipped`` when its grasp is gone);
* every object must be within ``tolerance`` (2 cm) of its expected pose
  (``displaced`` otherwise) — checked before the step (against the state the
  step was grounded from) and after it.

On the first deviation execution stops and :class:`MonitorReport` carries an
:class:`Observation`: every object's pose from the physics, the support each
stands on now (the highest support area under it), what each hand holds, and the
state to ground the rest from (:attr:`Observation.state`: the robot's joints where
they are). Grounding never writes the world: the reasoner turns the observation
into facts (:mod:`reasoner.recovery`).
"""

from __future__ import annotations

import math
import time

import numpy as np
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

from kb import KnowledgeBase, Pose
from kb.values import SupportArea

from .engine import ChosenStep
from .faults import Displacement, FaultModel
from .playback import consume_early, run_segment, segment_problem
from .sim import Executor, ObjectSpec, RobotModel, SimScene
from .sim.execute import Track
from .simstate import Held, Segment, SimState

__all__ = ["Deviation", "MonitorReport", "MonitoredExecution", "Observation"]

#: simulated seconds to let things settle at the start and after a fault
SETTLE = 0.5
#: a held object slips only when it is at most this high above a support (metres)
SLIP_HEIGHT = 0.3
#: how far beyond the fingertips a slipping object lands (metres, besides its radius)
SLIP_CLEARANCE = 0.05


@dataclass(frozen=True)
class Deviation:
    """What differs from the expectation after a step.

    :param kind: ``slipped`` (an object expected in a hand is not held) or ``displaced``.
    :param arm: for ``slipped``, the hand that should hold it.
    """

    kind: str
    obj: str
    distance: float
    expected: Pose | None
    observed: Pose
    arm: str = ""

    def to_json(self) -> dict[str, Any]:
        return {"kind": self.kind, "object": self.obj, "arm": self.arm or None,
                "distance": round(self.distance, 4),
                "expected": list(map(lambda v: round(float(v), 4), self.expected.p)) if self.expected else None,
                "observed": [round(float(v), 4) for v in self.observed.p]}


@dataclass(frozen=True)
class Observation:
    """The physics after a deviation: poses, supports, holds, and the state to ground from."""

    poses: Mapping[str, Pose]
    supports: Mapping[str, str | None]
    held: Mapping[str, str]  # arm -> object
    state: SimState


@dataclass(frozen=True)
class MonitorReport:
    """How monitored execution of one grounded plan went."""

    ok: bool
    #: steps executed to their end (a step cut short by a slip is not)
    steps_done: int
    message: str
    deviations: tuple[Deviation, ...] = ()
    faults: tuple[dict[str, Any], ...] = ()
    observation: Observation | None = None
    failed_step: int | None = None
    seconds: float = 0.0
    problems: tuple[str, ...] = ()
    final_deviations: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    #: the joint states measured along every path this call executed, in order (:class:`~grounding.sim.execute.Track`)
    tracks: tuple[Track, ...] = ()


class MonitoredExecution:
    """One physics scene for a run, executing grounded plans step by step (see the module docstring).

    :param supports: support areas by object name (``supportArea``).
    :param faults: the seeded fault model, or ``None`` for none.
    :param tolerance: largest accepted distance (m) between expected and observed poses.
    """

    def __init__(self, kb: KnowledgeBase, model: RobotModel, specs: Sequence[ObjectSpec],
                 supports: Mapping[str, SupportArea], *, faults: FaultModel | None = None,
                 tolerance: float = 0.02) -> None:
        self.kb = kb
        self.sim = SimScene(model, specs)
        self.ex = Executor(self.sim)
        self.supports = dict(supports)
        self.faults = faults
        self.tolerance = tolerance
        self.grasps: dict[str, str] = {}  # arm -> grasp name of what it holds
        self.radius = {s.name: self._radius(s.name) for s in specs}
        self.sim.step(int(SETTLE / self.sim.timestep))
        self.seconds = 0.0

    def _radius(self, name: str) -> float:
        fp = self.kb.get_prop(name, "footprint", default=None) if self.kb.world.has(name) else None
        return math.hypot(*fp.half_extents()) if fp is not None else 0.05

    # -- supports ------------------------------------------------------------------------------
    def support_of(self, obj: str, pose: Pose, poses: Mapping[str, Pose]) -> str | None:
        """The highest support area under ``pose`` (its frame within the area, at most 6 cm above it)."""
        best: tuple[float, str] | None = None
        for name, area in self.supports.items():
            if name == obj or name not in poses:
                continue
            top = poses[name] * area.offset
            local = top.inv() * pose
            if abs(local.p[0]) <= area.size[0] / 2 and abs(local.p[1]) <= area.size[1] / 2 and \
                    -0.02 <= local.p[2] <= 0.06:
                if best is None or top.p[2] > best[0]:
                    best = (top.p[2], name)
        return best[1] if best else None

    # -- execution -----------------------------------------------------------------------------
    def run(self, chosen: Sequence[ChosenStep], start: SimState, final: SimState) -> MonitorReport:
        """Execute ``chosen`` from ``start`` step by step; stop at the first deviation (module docstring).

        The physics is compared with the expectation before each step (a displaced object is seen before
        the robot reaches for it) and after it.
        """
        t0 = time.perf_counter()
        sim = self.sim
        faults: list[dict[str, Any]] = []
        problems: list[str] = []
        slip_pending: dict[str, int] = {}  # arm -> step of the grasp that will slip
        tracks: list[Track] = []
        before = start
        for c in chosen:
            moved = self._displace(c)
            if moved is not None:
                faults.append({"kind": "displaced", "step": c.step + 1, "object": moved.obj,
                               "from": [round(float(v), 4) for v in moved.before.p],
                               "to": [round(float(v), 4) for v in moved.after.p]})
            early = self._compare(before)  # the world as the step expects it to start?
            if early:
                self.seconds += time.perf_counter() - t0
                what = "; ".join(f"{d.obj} {d.kind} ({d.distance * 1000:.0f} mm off)" for d in early)
                return MonitorReport(False, c.step, f"execution: before step {c.step + 1} ({c.attempt}): {what}",
                                     tuple(early), tuple(faults), self.observe(before), c.step,
                                     time.perf_counter() - t0, tuple(problems))
            segments = consume_early(c.segments)
            broken = False
            for k, seg in enumerate(segments):
                arm = seg.arms[0] if seg.arms else ""
                slipping = [a for a, s in slip_pending.items() if s < c.step and a in seg.arms]
                if seg.kind == "path" and slipping:
                    for a in slipping:
                        slip_pending.pop(a)
                    if self._slip(seg, slipping, c, faults):
                        broken = True
                        break
                    continue
                res = run_segment(self.ex, seg)
                if seg.kind == "bind" and not seg.fixed:
                    self.grasps[arm] = str(c.alternative.params.get("grasp", ""))
                    if self.faults is not None and self.kb.is_movable(seg.obj) and self.faults.slips():
                        slip_pending[arm] = c.step
                elif seg.kind == "release":
                    self.grasps.pop(arm, None)
                    slip_pending.pop(arm, None)
                if res is not None and res.track is not None:
                    tracks.append(res.track)
                if res is not None:
                    problem = segment_problem(res, segments, k)
                    if problem:
                        problems.append(f"step {c.step + 1} ({c.attempt}) {seg.kind} {arm}: {problem}")
            expected = c.after if c.after is not None else final
            before = expected
            slipped = {f["object"]: f["arm"] for f in faults if f["kind"] == "slipped" and f["step"] == c.step + 1}
            deviations = [Deviation("slipped", d.obj, d.distance, d.expected, d.observed, slipped[d.obj])
                          if d.obj in slipped else d for d in self._compare(expected)]
            if deviations:
                self.seconds += time.perf_counter() - t0
                what = "; ".join(f"{d.obj} {d.kind}" + (f" from {d.arm}" if d.arm else "") +
                                 f" ({d.distance * 1000:.0f} mm off)" for d in deviations)
                done = c.step if broken else c.step + 1
                return MonitorReport(False, done, f"execution: after step {c.step + 1} ({c.attempt}): {what}",
                                     tuple(deviations), tuple(faults), self.observe(expected), c.step,
                                     time.perf_counter() - t0, tuple(problems))
        sim.step(int(SETTLE / sim.timestep))
        devs = {}
        for name in sim.objects:
            if name in final.removed or name not in final.poses:
                continue
            d, ang = sim.get_pose(name).distance(final.poses[name])
            devs[name] = (d, math.degrees(ang))
        far = sorted((n for n, (d, _) in devs.items() if d > self.tolerance), key=lambda n: -devs[n][0])
        self.seconds += time.perf_counter() - t0
        if far:
            msg = f"execution: {far[0]} ended {devs[far[0]][0] * 1000:.0f} mm from where the simulation put it"
        elif problems:
            msg = f"execution: objects ended where expected, but: {problems[0]}"
        else:
            msg = "execution: every object ended where the simulation put it"
        return MonitorReport(not far, len(chosen), msg, (), tuple(faults), None, None, time.perf_counter() - t0,
                             tuple(problems), devs, tuple(tracks))

    def _displace(self, c: ChosenStep) -> Displacement | None:
        if self.faults is None or self.faults.p_displace <= 0:
            return None
        sim = self.sim
        held = {a.obj for a in sim.attachments.values()}
        poses = {n: sim.get_pose(n) for n in sim.objects}
        candidates = {n: p for n, p in poses.items() if n not in held and self.kb.is_movable(n)}

        def inside(obj: str, pose: Pose) -> bool:
            return self.support_of(obj, pose, poses) == self.support_of(obj, poses[obj], poses) is not None

        moved = self.faults.displacement(candidates, self.radius, poses, inside)
        if moved is not None:
            sim.set_pose(moved.obj, moved.after)
            sim.step(int(SETTLE / sim.timestep))
        return moved

    def _slip(self, seg: Segment, arms: Sequence[str], c: ChosenStep, faults: list[dict[str, Any]]) -> bool:
        """What ``arms`` hold slips out of the hand as the transport motion ``seg`` starts (returns whether).

        The hand opens, the grasp is released and the object lands upright (its yaw kept) on the support
        area under the hand — the surface it was just lifted from — just beyond the fingertips (:meth:`_landing`). The fall itself is not simulated: a cylinder
        dropped in the physics tips and rolls, or stays on the open fingers. An object with no free
        support under it does not slip.
        """
        sim = self.sim
        poses = {n: sim.get_pose(n) for n in sim.objects}
        landing = {sim.attachments[a].obj: self._landing(sim.attachments[a].obj, poses, sim.tcp_pose(a))
                   for a in arms if a in sim.attachments}
        if not landing or any(v is None for v in landing.values()):
            return False
        for a in arms:
            att = sim.attachments.get(a)
            spot = landing.get(att.obj) if att is not None else None
            if att is None or spot is None:
                continue
            self.ex.open(a)
            self.ex.release(a)
            sim.set_pose(att.obj, spot)
            faults.append({"kind": "slipped", "step": c.step + 1, "object": att.obj, "arm": a,
                           "at": [round(float(v), 4) for v in spot.p]})
            self.grasps.pop(a, None)
        sim.step(int(SETTLE / sim.timestep))
        return True

    def _landing(self, obj: str, poses: Mapping[str, Pose], tcp: Pose) -> Pose | None:
        """Where ``obj`` lands upright if it slips now (see :meth:`_slip`), or ``None``.

        It slides out of the open hand's fingertips first: along the approach direction (the tool
        frame's ``+z``, horizontally; its ``+y`` for a hand pointing down) by its radius and
        ``SLIP_CLEARANCE``, so that it does not land between the fingers.
        """
        rot = tcp.rotation()
        out = np.array(rot[:, 2][:2], dtype=float)
        if float(np.linalg.norm(out)) < 0.3:
            out = np.array(rot[:, 1][:2], dtype=float)
        out = out / max(float(np.linalg.norm(out)), 1e-9) * (self.radius.get(obj, 0.05) + SLIP_CLEARANCE)
        held = poses[obj]
        here = Pose((held.p[0] + out[0], held.p[1] + out[1], held.p[2]), held.q)
        best: tuple[float, Pose] | None = None
        for name, area in self.supports.items():
            if name == obj or name not in poses:
                continue
            top = poses[name] * area.offset
            local = top.inv() * here
            if abs(local.p[0]) > area.size[0] / 2 - 0.02 or abs(local.p[1]) > area.size[1] / 2 - 0.02:
                continue
            if not 0.0 <= local.p[2] <= SLIP_HEIGHT:
                continue
            if best is None or top.p[2] > best[0]:
                yaw = here.rpy_deg()[2]
                best = (top.p[2], Pose.from_xyz_rpy((here.p[0], here.p[1], top.p[2] + 0.002), (0.0, 0.0, yaw)))
        if best is None:
            return None
        spot = best[1]
        for n, q in poses.items():
            if n != obj and abs(q.p[2] - spot.p[2]) < 0.1 and \
                    math.dist(q.p[:2], spot.p[:2]) < self.radius.get(obj, 0.05) + self.radius.get(n, 0.05) + 0.01:
                return None
        return spot

    def _compare(self, expected: SimState) -> list[Deviation]:
        sim = self.sim
        out: list[Deviation] = []
        for arm, h in sorted(expected.held.items()):
            if h.fixed:
                continue
            att = sim.attachments.get(arm)
            if att is None or att.obj != h.obj:
                now = sim.get_pose(h.obj)
                exp = expected.poses.get(h.obj)
                out.append(Deviation("slipped", h.obj, now.distance(exp)[0] if exp else 0.0, exp, now, arm))
        seen = {d.obj for d in out}
        for name in sim.objects:
            if name in seen or name in expected.removed or name not in expected.poses:
                continue
            now = sim.get_pose(name)
            d, _ = now.distance(expected.poses[name])
            if d > self.tolerance:
                out.append(Deviation("displaced", name, d, expected.poses[name], now))
        return out

    def observe(self, expected: SimState) -> Observation:
        """The physics now, as an observation and a state to ground from."""
        sim = self.sim
        poses = {n: sim.get_pose(n) for n in sim.objects}
        supports = {n: self.support_of(n, p, poses) for n, p in poses.items()}
        held: dict[str, Held] = {a: h for a, h in expected.held.items() if h.fixed}
        for arm, att in sim.attachments.items():
            held[arm] = Held(att.obj, att.link, att.relative, self.grasps.get(arm, ""), False)
        joints = {n: sim.joint_values(n) for n in sim.objects if sim.is_articulated(n)}
        state = SimState(poses, joints, sim.robot_values(), held, dict(expected.reach), expected.removed)
        return Observation(poses, supports, {a: h.obj for a, h in held.items() if not h.fixed}, state)
