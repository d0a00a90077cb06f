"""Executing a grounded plan in a physics scene of its own, and checking where the objects end.

The chosen alternatives' :class:`~grounding.simstate.Segment` pieces are
replayed in a fresh :class:`~grounding.sim.SimScene` (never the planning
scene) with :class:`~grounding.sim.Executor`: arms driven along the planned
joint paths by their PD drives, fingers closed on the object with the grip
force, held objects carried by a grasp constraint, released objects left to
settle (the arm joints measured along every path: :attr:`ExecutionReport.tracks`); an object a step consumes (a cut ribbon) leaves the physics before
the step's last ``follow`` motion. Afterwards every object's pose is compared
with the pose the simulation predicted.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Callable, Iterable, Mapping, Sequence

from .engine import ChosenStep
from .sim import PHYSICS, ExecutionResult, ExecutionStatus, Executor, ObjectSpec, Physics, RobotModel, SimScene
from .sim.execute import Track
from .simstate import Segment, SimState

__all__ = ["ExecutionReport", "closed_chain", "execute_plan"]

log = logging.getLogger(__name__)

#: the arm joints are measured along every path this many times per simulated second, at any physics rate
TRACK_RATE = 20


@dataclass(frozen=True)
class ExecutionReport:
    """How execution went: the first problem (if any) and each object's deviation from the simulation.

    :param deviations: per object, (distance in metres, angle in degrees) between the
        executed and the simulated final pose.
    """

    ok: bool
    message: str
    deviations: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    seconds: float = 0.0
    simulated_seconds: float = 0.0
    problems: tuple[str, ...] = ()
    #: the joint states measured along every executed path, in execution order (:class:`~grounding.sim.execute.Track`)
    tracks: tuple[Track, ...] = ()

    def to_json(self) -> dict[str, object]:
        return {"ok": self.ok, "message": self.message, "seconds": round(self.seconds, 4),
                "simulated_seconds": round(self.simulated_seconds, 3), "problems": list(self.problems),
                "deviations": {k: {"distance": round(d, 5), "angle_deg": round(a, 3)}
                               for k, (d, a) in sorted(self.deviations.items())}}


def execute_plan(model: RobotModel, specs: Sequence[ObjectSpec], chosen: Sequence[ChosenStep], expected: SimState,
                 *, tolerance: float = 0.02, settle: float = 0.5, physics: Physics = PHYSICS["quick"],
                 progress: Callable[[str], None] | None = None) -> ExecutionReport:
    """Run the chosen alternatives in a new physics scene and compare object poses with ``expected``.

    :param tolerance: largest accepted distance (m) between an executed and a simulated pose.
    :param settle: at most this many simulated seconds to let things come to rest before and after
        (:meth:`~grounding.sim.SimScene.settle`: less once nothing moves).
    :param physics: the physics of the scene (:data:`~grounding.physics.PHYSICS`); its ``closed_chain``
        physics if two hands hold one object at once somewhere in the plan.
    :param progress: called with a line of text as each step starts executing.
    """
    t0 = time.perf_counter()
    if physics.closed_chain is not None and closed_chain(s for c in chosen for s in c.segments):
        physics = physics.closed_chain
    sim = SimScene(model, specs, physics=physics)
    ex = Executor(sim, sample_every=max(1, round(physics.rate / TRACK_RATE)))
    steps = int(settle / sim.timestep)
    clock = sim.settle(steps) * sim.timestep
    problems: list[str] = []
    tracks: list[Track] = []
    for n, c in enumerate(chosen, start=1):
        segments = _consume_early(c.segments)
        if progress is not None:
            progress(f"  executing step {c.step + 1} ({n}/{len(chosen)}): {c.attempt}, {len(segments)} segment(s), "
                     f"{clock:.1f} s simulated so far")
        for k, seg in enumerate(segments):
            res = run_segment(ex, seg)
            if res is not None:
                clock += res.seconds
                if res.track is not None:
                    tracks.append(res.track)
                problem = segment_problem(res, segments, k)
                if problem:
                    problems.append(f"step {c.step + 1} ({c.attempt}) {seg.kind} {seg.arms[0] if seg.arms else ''}: "
                                    f"{problem}")
    clock += sim.settle(steps) * sim.timestep
    deviations: dict[str, tuple[float, float]] = {}
    for name in sim.objects:
        if name in expected.removed or name not in expected.poses:
            continue
        d, ang = sim.get_pose(name).distance(expected.poses[name])
        deviations[name] = (d, math.degrees(ang))
    far = sorted((n for n, (d, _) in deviations.items() if d > tolerance), key=lambda n: -deviations[n][0])
    if far:
        worst = far[0]
        message = (f"execution: {worst} ended {deviations[worst][0] * 1000:.0f} mm from where the simulation put it"
                   + (f" ({len(far) - 1} more object(s) off)" if len(far) > 1 else ""))
        if problems:
            message += f"; first problem: {problems[0]}"
    elif problems:
        message = f"execution: objects ended where expected, but: {problems[0]}"
    else:
        message = "execution: every object ended where the simulation put it"
    return ExecutionReport(not far, message, deviations, time.perf_counter() - t0, clock, tuple(problems),
                           tuple(tracks))


def closed_chain(segments: Iterable[Segment]) -> bool:
    """Whether two hands hold one object at once somewhere in a plan's segments (binds and releases in
    order; a hand on a fixed object holds nothing that moves)."""
    held: dict[str, str] = {}
    for seg in segments:
        arm = seg.arms[0] if seg.arms else ""
        if seg.kind == "bind" and not seg.fixed:
            if seg.obj in held.values():
                return True
            held[arm] = seg.obj
        elif seg.kind == "release":
            held.pop(arm, None)
    return False


def run_segment(ex: Executor, seg: Segment) -> ExecutionResult | None:
    """Execute one segment with ``ex``; the result of a motion or hand command (``None`` for the others)."""
    sim = ex.scene
    arm = seg.arms[0] if seg.arms else ""
    if seg.kind == "path":
        return ex.follow(seg.paths)
    if seg.kind == "hand":
        return ex.gripper(arm, seg.value, force=ex.grip_force)
    if seg.kind == "squeeze":
        return ex.squeeze(arm) if seg.value > 0 else ex.gripper(arm, 0.0, force=ex.grip_force)
    if seg.kind == "bind" and not seg.fixed:
        ex.bind(arm, seg.obj, link=seg.link)
    elif seg.kind == "release" and not seg.fixed:
        ex.release(arm)
    elif seg.kind == "remove" and seg.obj in sim.objects:
        sim.remove_object(seg.obj)
    return None


def segment_problem(res: ExecutionResult, segments: Sequence[Segment], k: int) -> str:
    """What went wrong in segment ``k`` (``""`` if nothing).

    A hand that misses (its fingers do not both touch what it holds) is no problem when it does not go on
    holding: a hand closing on in two commands may miss with the first, and a hand opening to let go (the
    next segment releases the object) may measure a wider gap than the one commanded (the PR2 holding a
    7 cm block measures 82 mm: its fingers' inner links touch it, not the tips) and so count as closing.
    """
    seg = segments[k]
    after = segments[k + 1] if k + 1 < len(segments) else None
    closing_on = seg.kind == "hand" and after is not None and after.kind == "hand"
    letting_go = seg.kind == "hand" and after is not None and after.kind == "release" and after.arms == seg.arms
    if res.ok or (res.status is ExecutionStatus.MISSED and (closing_on or letting_go)):
        return ""
    return res.reason


def consume_early(segments: Sequence[Segment]) -> list[Segment]:
    """A step's segments in execution order (see :func:`_consume_early`)."""
    return _consume_early(segments)


def _consume_early(segments: Sequence[Segment]) -> list[Segment]:
    """Move a step's ``remove`` pieces before its last ``follow`` motion (the task motion that consumes them).

    The physics cannot cut a ribbon: left in place it would stop the closing blades.
    """
    removes = [s for s in segments if s.kind == "remove"]
    rest = [s for s in segments if s.kind != "remove"]
    task = [k for k, s in enumerate(rest) if s.op == "follow"]
    at = task[-1] if task else len(rest)
    return rest[:at] + removes + rest[at:]
