"""The one seam between the reasoner and grounding: :class:`Grounding`.

One object per run grounds plans (backtracking over alternatives), tells the
geometric effects of a grounded plan, executes it in a physics scene of its
own, and reports the executed motion as keyframes (for pictures) and as the
trace's full motion record (for replay), and the time and count of every
geometric query. The reasoner hands it plan steps as plain names
(:class:`~grounding.engine.StepSpec`) — grounding never reads PDDL — and
writes what comes back into the world through :class:`kb.World` (failure
facts, experience, poses): grounding itself never changes the world graph.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Callable, Mapping, Sequence

from kb import KnowledgeBase, Pose

from .engine import GroundingResult, Grounder, StepSpec
from .faults import FaultModel
from .keyframes import Keyframe, motion_keyframes, motion_record
from .monitor import MonitoredExecution, MonitorReport
from .physics import PHYSICS
from .playback import ExecutionReport, execute_plan
from .robot import Robot
from .simstate import Settings, SimState, Stats
from .robots.check import require_robot
from .start_check import check_robot_start
from .world_scene import load_robot, object_specs, robot_description, robot_of

__all__ = ["GeometricEffects", "Grounding"]

Progress = Callable[[str], None]


@dataclass(frozen=True)
class GeometricEffects:
    """What a grounded plan changes in the geometry: new poses and joint values, objects removed."""

    poses: Mapping[str, Pose]
    joints: Mapping[str, Mapping[str, float]]
    removed: tuple[str, ...]


class Grounding:
    """Grounding for one run in ``kb``'s world (see the module docstring).

    :param robot: the robot acting (default: the world's).
    :param seed: the run seed; the same world, plan and seed give the same attempts.
    :param settings: :class:`~grounding.simstate.Settings` names; every entry also goes to the bodies.
    :param progress: called with a line of text per attempt and backtrack.
    :raises GroundingError: for an object without geometry or a robot that does not load.
    """

    def __init__(self, kb: KnowledgeBase, robot: str | None = None, *, seed: int = 0,
                 settings: Mapping[str, Any] | None = None, progress: Progress | None = None) -> None:
        raw = dict(settings or {})
        self.kb = kb
        self.robot_name = robot_of(kb, robot)
        self.settings = Settings.from_dict(raw)
        self.stats = Stats()
        model = load_robot(kb, self.robot_name)
        require_robot(kb, robot_description(kb, self.robot_name), model)  # every robot check (cached)
        self.specs = object_specs(kb)
        supports = {s.name: a for s in self.specs
                    if (a := kb.get_prop(s.name, "supportArea", default=None)) is not None}
        info = kb.robot(self.robot_name)
        self.robot = Robot(model, self.specs, supports=supports, settings=self.settings, stats=self.stats,
                           provides=info.operations or None)
        self.start = self.robot.initial_state()
        check_robot_start(kb, self.robot, self.start, robot=self.robot_name,
                          tolerance=self.settings.contact_tolerance)  # the objects were checked on load
        self._grounder = Grounder(kb, self.robot, seed=seed, body_settings=raw, progress=progress)
        self.seed = int(seed)
        self._raw = raw
        self._supports = supports
        self._monitor: MonitoredExecution | None = None

    def without_experience(self) -> None:
        """From now on the bodies order alternatives without experience (the setting ``use_experience``
        off): for a failure that must be confirmed by alternatives that did not come from experience."""
        self._grounder.body_settings["use_experience"] = False

    def ground(self, steps: Sequence[StepSpec], *, replan: int = 0) -> GroundingResult:
        """Ground ``steps`` from the world's state with backtracking (:meth:`~grounding.engine.Grounder.ground`)."""
        return self._grounder.ground(steps, self.start, replan=replan)

    def effects(self, result: GroundingResult) -> GeometricEffects:
        """The poses and joint values of the objects the grounded plan moved, and those it removed."""
        final = result.final
        moved = final.moved(self.start)
        poses = {n: final.poses[n] for n in sorted(final.poses) if n in moved and n not in final.removed}
        joints = {n: MappingProxyType(dict(final.joints[n])) for n in poses if final.joints.get(n)}
        return GeometricEffects(MappingProxyType(poses), MappingProxyType(joints),
                                tuple(sorted(n for n in final.poses if n in final.removed)))

    def execute(self, result: GroundingResult, *,
                progress: Callable[[str], None] | None = None) -> ExecutionReport:
        """Execute the grounded plan in a physics scene of its own and compare the end poses.

        :param progress: called with a line of text as each step starts executing.
        """
        return execute_plan(self.robot.model, self.specs, result.chosen, result.final,
                            tolerance=self.settings.deviation, physics=PHYSICS[self.settings.physics],
                            progress=progress)

    def execute_monitored(self, result: GroundingResult) -> MonitorReport:
        """Execute the grounded plan step by step in the run's physics scene, with the seeded faults of
        ``Settings.faults``, stopping at the first deviation from the expectation (:mod:`grounding.monitor`).

        The scene is made on the first call and kept: after a recovery the next plan continues in it.
        """
        if self._monitor is None:
            raw = self._raw
            slip, displace = raw.get("slip_probability"), raw.get("displace_probability")
            limit = raw.get("max_faults")
            faults = FaultModel(self.settings.faults, self.seed, None if slip is None else float(slip),
                                None if displace is None else float(displace),
                                None if limit is None else int(limit)) if self.settings.faults > 0 else None
            self._monitor = MonitoredExecution(self.kb, self.robot.model, self.specs, self._supports, faults=faults,
                                               tolerance=self.settings.deviation)
        return self._monitor.run(result.chosen, self.start, result.final)

    def restart_from(self, state: SimState) -> None:
        """Ground the next plans from ``state`` (an observed one) instead of the world's initial state."""
        self.start = state

    def keyframes(self, result: GroundingResult, actions: Sequence[str]) -> tuple[tuple[Keyframe, ...], tuple[str, ...]]:
        """The grounded plan's motion as keyframes with a caption each (``actions``: a short name per step)."""
        return motion_keyframes(self.robot, self.start, result.chosen, list(actions))

    def motion_record(self, result: GroundingResult, actions: Sequence[str]) -> dict[str, object]:
        """The grounded plan's executed motion as the trace's ``motion`` (:func:`~grounding.keyframes.motion_record`:
        joint rows per arm, finger openings, grasps, releases, object poses after every segment)."""
        return motion_record(self.robot, self.start, result.chosen, list(actions))

    def final_robot(self, result: GroundingResult) -> dict[str, float]:
        """The robot's joint values at the end of the grounded plan."""
        return dict(result.final.robot)
