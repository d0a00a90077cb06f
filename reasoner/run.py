"""The plan–ground–replan loop (the paper's Fig. 2): plan, ground with backtracking, learn from failure.

:func:`run_task` plans the goal in the current world, grounds the plan in the
simulation through the one seam to grounding (:class:`grounding.Grounding`)
and, when no geometric alternative is left, writes ``(unreachable ?o ?m)``
into the failure graph with its structured reason, what was tried and the
geometry it depended on (:meth:`kb.World.add_failure`), and plans again — the
failure guards of the domain then keep the planner away from that pairing
while the geometry matches (a fact whose objects moved expires). After a
bounded number of replans it gives up with a message naming what failed. A
failure caused by a movable object in the way is written as an obstacle fact
instead (:mod:`reasoner.obstacles`), and one whose every alternative had the
robot's other arm in the way as ``(hinders ?n ?o ?m)`` (:mod:`reasoner.hinders`).

On success the plan's symbolic effects (the domain's action effects) and its
geometric effects (final object poses and joint values from the simulation;
objects a step removed lose their pose) are applied to the world graph; the
plan is executed in a physics scene of its own and every object's end pose is
compared with the simulated one (a deviation beyond ``Settings.deviation``
undoes the effects and fails the run). The executed motion is kept as
keyframes (:attr:`RunResult.motion`, see :meth:`grounding.Grounding.keyframes`) and, in full, as
the trace's ``motion`` (:meth:`grounding.Grounding.motion_record`). The alternatives that worked are
recorded per template and object class in the named graph
:data:`EXPERIENCE_GRAPH` (:meth:`kb.World.record_experience`). If anything
raises, the world graph is put back exactly as it was before the run. Each
replan writes its failure fact in one batch, and the success its effects.
"""

from __future__ import annotations

import json
import numbers
import sys
import time
import uuid
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from grounding import (ExecutionReport, GeometricEffects, Grounding, GroundingResult, Keyframe, MonitorReport,
                       PlanTrace, Stats, StepSpec, Trace)
from grounding.engine import NO_FACT_KINDS
from grounding.keyframes import with_measured
from grounding.reach_check import out_of_reach
from grounding.threads import one_blas_thread
from grounding.trace import attempt_count
from grounding.robots.check import require_robot
from grounding.world_scene import robot_description, robot_of
from kb import ExperienceRecord, KnowledgeBase
from kb.errors import GroundingError, WorldError
from kb.namespaces import EXPERIENCE_GRAPH
from kb.records import ORDER_PARAMS

from .hinders import hinders_failure
from .obstacles import moved_objects, obstacle_failure, obstacle_predicates, placed_in_the_way
from .doubts import Doubts, _fact, covered_regardless, from_experience
from .recovery import observe_into_world
from .pddl import apply_step
from .requirements import require_ok
from .progress import log_progress
from .solve import PlanOutcome, PlanStep, goal_movers, plan_from_file, plan_goal

__all__ = ["ENDINGS", "EXPERIENCE_GRAPH", "Keyframe", "RunResult", "report", "run_script", "run_task"]


Progress = Callable[[str], None]



#: how a run ends: solved (``holds`` if the goal held already), or why not — the planner found no
#: (other) plan, replanning returned a plan already tried, a grounding failure had no object and
#: manipulator to blame, no grasp of an object fits the hand or the knowledge lacks what a body needs
#: (no fact is written for either), the attempt budget ran out (no fact is written then), the replans or
#: recoveries were used up, or execution in physics deviated; or, before any search, an object the goal
#: moves is out of every manipulator's reach (:mod:`grounding.reach_check`)
ENDINGS = ("solved", "holds", "no_plan", "plan_repeated", "no_blame", "no_grasp_fits", "knowledge",
           "budget_used_up", "replans_used_up", "recoveries_used_up", "execution_failed", "out_of_reach")


@dataclass(frozen=True, eq=False)
class RunResult:
    """What a run did: success, the plan that was executed, the trace, a message.

    :param failures: the failure facts written during the run (``("unreachable", o, m)``).
    :param execution: how execution in the physics went (``None`` if not executed).
    :param stats: time and count of every geometric query (per-call samples for benchmarks).
    """

    success: bool
    steps: tuple[PlanStep, ...]
    trace: Trace
    message: str
    failures: tuple[tuple[str, ...], ...] = ()
    execution: ExecutionReport | None = None
    stats: Stats | None = None
    #: the robot's joint values at the end of the grounded plan (empty unless it succeeded)
    final_robot: Mapping[str, float] = field(default_factory=dict)
    #: the successful plan's motion as keyframes (see :meth:`grounding.Grounding.keyframes`; empty unless it succeeded)
    motion: tuple[Keyframe, ...] = ()
    #: a caption per keyframe of :attr:`motion` (``start``, ``2 pick: plan_to``, ...)
    motion_labels: tuple[str, ...] = ()
    #: every recovery from a deviation seen in execution (as in the trace's ``execution.recoveries``)
    recoveries: tuple[Mapping[str, Any], ...] = ()
    #: how the run ended, as data (one of :data:`ENDINGS`; :attr:`message` says it in words)
    ending: str = "solved"
    #: the failure facts re-examined because they left the goal without a plan, each ``{"fact": "(...)",
    #: "outcome": "refuted" | "confirmed" | "not refuted"}`` (a refuted one is retracted)
    reexamined: tuple[Mapping[str, str], ...] = ()


def run_task(kb: KnowledgeBase, goal: str, *, robot: str | None = None, seed: int = 0, planner: str = "pyperplan",
             max_replans: int = 3, settings: Mapping[str, Any] | None = None, progress: Progress | None = None,
             scene: str = "", plan_file: str | Path | None = None, scene_file: str | Path | None = None,
             run_id: str | None = None) -> RunResult:
    """Plan, ground and execute ``goal`` in ``kb``'s world (see the module docstring).

    :param robot: the robot acting (default: the world's).
    :param seed: seeds every sampler; the same world, goal and seed give the same trace.
    :param max_replans: how often to plan again after a geometric failure.
    :param settings: grounding settings (:class:`grounding.simstate.Settings` names; others go to the bodies).
    :param progress: called with a line of text as the run proceeds (default: INFO records on the
        ``pragmata.progress`` logger, see :mod:`reasoner.progress`).
    :param scene: the scene's name, for the trace.
    :param scene_file: the scene file the world came from: the trace records it
        (:func:`grounding.trace_scene.scene_record`: path, SHA-256 and text, read before the run) so that
        its report and 3D view draw the run without the file.
    :param plan_file: ground and execute this plan (another planner's, :func:`reasoner.solve.plan_from_file`)
        first; replans after a geometric failure use ``planner``.
    :param run_id: names what this run writes (failure and experience nodes; provenance, it decides
        nothing); default a random one. A sweep gives each run its own fixed id, so that what a chain of
        runs learns, and the traces that name it, repeat exactly.
    :raises PlanFileError: for a plan file that cannot be read or whose plan does not reach the goal
        (at its line; before any simulation).
    :raises GroundingError: for bad input (an object without geometry, a robot that does not load,
        a body that raises — naming template and step); the world graph is then unchanged.
    :raises PlanningError: for an unknown or failing planner.
    :raises RequirementError: when a class of the world lacks what a template requires (before any simulation).
    :raises ValueError: for a negative or non-integer ``seed`` or ``max_replans`` (before any work).
    """
    for name, value in (("seed", seed), ("max_replans", max_replans)):
        if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 0:
            raise ValueError(f"run_task: {name} must be a whole number >= 0, not {value!r}")
    from grounding.trace_scene import scene_record

    recorded = None if scene_file is None else scene_record(scene_file)
    snap = kb.world.snapshot()
    try:
        with one_blas_thread():  # small matrices: BLAS threads only wait for each other (grounding.threads)
            result = _Run(kb, goal, robot, seed, planner, max_replans, dict(settings or {}), progress, scene,
                          None if plan_file is None else Path(plan_file), run_id).run()
        return result if recorded is None else replace(result, trace=replace(result.trace, scene_file=recorded))
    except BaseException:
        kb.world.restore(snap)
        raise


class _Run(Doubts):
    """One run's state (kept out of the public API)."""

    def __init__(self, kb: KnowledgeBase, goal: str, robot: str | None, seed: int, planner: str, max_replans: int,
                 settings: dict[str, Any], progress: Progress | None, scene: str, plan_file: Path | None,
                 run_id: str | None = None) -> None:
        self.kb, self.goal, self.seed, self.planner = kb, goal, int(seed), planner
        self.max_replans = int(max_replans)
        self.say = progress or log_progress  # no callback: INFO records on the pragmata.progress logger
        self.scene = scene
        self.plan_file = plan_file  # the first plan comes from this file, not from the planner
        self.raw_settings = settings
        self.robot = robot
        self.t0 = time.perf_counter()
        self.run_id = run_id or uuid.uuid4().hex[:12]  # provenance of what this run writes (decides nothing)
        self.plans: list[PlanTrace] = []
        self.backtracks = 0
        self.written: list[tuple[str, ...]] = []
        self.replans = 0
        self.recoveries: list[dict[str, Any]] = []
        self.chosen_ids: list[str] = []
        self.faults: list[dict[str, Any]] = []
        self.motion: dict[str, Any] | None = None  # the grounded plan's motion, for the trace
        self.reexamined = []  # see Doubts
        self.examining = None
        self.experience_off = False

    def run(self) -> RunResult:
        kb = self.kb
        # the robot as described (form, URDF, home free of self-collision), before anything is planned: a robot
        # that cannot work is refused as itself, never blamed on an object or a class
        require_robot(kb, robot_description(kb, robot_of(kb, self.robot)))
        require_ok(kb)  # what the templates need of the world's classes, before any simulation
        given = None if self.plan_file is None else plan_from_file(kb, self.goal, self.plan_file)[0]
        self.grounding = grounding = Grounding(kb, self.robot, seed=self.seed, settings=self.raw_settings,
                                               progress=self.say)
        self.robot_name, self.settings, self.stats = grounding.robot_name, grounding.settings, grounding.stats
        far = out_of_reach(kb, grounding.robot, grounding.start, goal_movers(kb, self.goal), seed=self.seed)
        if far:  # no arm reaches a grasp of an object the goal moves: a proof before any search
            return self._finish(False, (), "; ".join(f.text() for f in far), ending="out_of_reach")
        tried: set[tuple[str, ...]] = set()
        last = ""
        failed = 0  # replans after a geometric failure (bounded by max_replans)
        while failed <= self.max_replans:
            replan = len(self.plans)  # every plan has its own samplers
            self.replans = replan
            self.say(f"planning {self.goal}" + (f" again ({failed}/{self.max_replans})" if failed else "") +
                     (f" after recovery {len(self.recoveries)}" if self.recoveries and not failed else ""))
            with self.stats.timing("planning"):
                if given is not None and not self.plans:
                    outcome = given
                    self.say(f"plan read from {self.plan_file}: {outcome.message}")
                else:
                    outcome = plan_goal(kb, self.goal, planner=self.planner)
            if not outcome.solved:
                self._confirm()  # a fact set aside that grounding did not refute goes back
                blocker = self._blocker()
                if blocker is not None:  # re-examine it once: plan and ground as if it did not hold
                    self._set_aside(blocker)
                    tried, last = set(), ""
                    continue
                why = f"; after {', '.join(_fact(f) for f in dict.fromkeys(self.written))}" if self.written else ""
                kept = [r["fact"] for r in self.reexamined if r["outcome"] != "refuted"]
                one = len(kept) == 1
                why += (f"; {', '.join(kept)} {'leaves' if one else 'leave'} the goal without a plan and "
                        f"{'was' if one else 'were'} re-examined: planned and grounded without "
                        f"{'it' if one else 'each'}, grounding failed again") if kept else ""
                return self._finish(False, (), f"{outcome.message}{why}" if not last else
                                    f"{last}\nreplanning found no other plan:\n{outcome.message}{why}",
                                    ending="no_plan")
            key = tuple(str(s) for s in outcome.steps)
            if not outcome.steps:
                return self._finish(True, (), "the goal holds already", ending="holds")
            if key in tried:
                return self._finish(False, outcome.steps, f"{last}\nreplanning returned a plan already tried "
                                    f"({'; '.join(key)}); giving up", ending="plan_repeated")
            tried.add(key)
            self.say("plan: " + "; ".join(key))
            stands = bool(obstacle_predicates(kb))  # what a step moves is read only where a predicate says it
            steps = [StepSpec(s.template, outcome.task.templates[s.template].body,
                              outcome.task.templates[s.template].action_name, s.args,
                              moved_objects(kb, outcome.task, [s]) if stands else ()) for s in outcome.steps]
            res = grounding.ground(steps, replan=replan)
            self.backtracks += res.backtracks
            self.plans.append(PlanTrace(replan, key, "success" if res.success else "failed", res.attempts,
                                        res.failure.to_json() if res.failure else None, res.backtracks))
            if res.success:
                self._refuted()
                done = self._succeed(outcome, res)
                if done is not None:
                    return done
                tried, last, failed = set(), "", 0  # recovered: plan again from the observed world
                continue
            f = res.failure
            assert f is not None
            moved = moved_objects(kb, outcome.task, outcome.steps[:f.step])  # what the steps before it move
            misled = [] if covered_regardless(f, moved) else [a for a in res.attempts if from_experience(a)]
            if misled and f.manipulator and f.obj and not self.experience_off:
                self._demote(outcome, misled)  # no fact yet: first the same without experience
                tried.discard(key)
                continue
            if self.examining is None:  # a re-examination is bounded by the facts (each once), not by replans
                failed += 1
            last = f"plan {replan} ({'; '.join(key)}): {res.message}"
            if f.kind in NO_FACT_KINDS:  # no grasp fits the hand, or the knowledge lacks what a body needs:
                return self._finish(False, outcome.steps, last, ending=f.kind)  # nothing about the world to record
            if f.exhausted:  # a budget, not the geometry, ended the search: nothing is known to write
                return self._finish(False, outcome.steps, f"{last}; no failure fact is written: the attempt budget "
                                    "(max_attempts) ran out before the alternatives did, so nothing is known to be "
                                    "impossible (raise max_attempts, or lower place_samples)", ending="budget_used_up")
            if not f.manipulator or not f.obj:
                return self._finish(False, outcome.steps, f"{last}; no object and manipulator to blame",
                                    ending="no_blame")
            record = replace(f.record(seed=self.seed, run=self.run_id), from_experience=bool(misled))
            failed_step = outcome.steps[f.step]
            obstacle = obstacle_failure(kb, outcome.task.action(failed_step.template), failed_step.args,
                                        record, f.obj, f.in_the_way, moved)
            if obstacle is not None and (obstacle.predicate, *obstacle.args) not in set(kb.world.facts(obstacle.predicate)):
                # (an obstacle fact already known did not help: then the step is unreachable)
                record = replace(obstacle, from_experience=bool(misled))
            else:  # the other arm in the way of every alternative: the fact names it (reasoner.hinders)
                record = hinders_failure(kb, record) or record
            placed = () if record.predicate != "unreachable" else placed_in_the_way(record, moved)
            if placed and self.settings.seeding == "per_call" and self.examining is None:
                # it failed on where this plan put them: nothing about the world; the same plan, the next draws
                self.say(f"  no fact written: every alternative of step {f.step + 1} collided with "
                         f"{', '.join(placed)}, which the plan had moved; grounding the plan again with new draws")
                self.plans[-1] = replace(self.plans[-1], failure={**(self.plans[-1].failure or {}), "fact": ""})
                tried.discard(key)
                continue
            try:
                kb.world.add_failure(record)
            except WorldError as e:
                raise GroundingError(f"cannot record the failure ({' '.join((record.predicate, *record.args))}): "
                                     f"{e}") from None
            fact = (record.predicate, *record.args)
            self.written.append(fact)
            self._confirm(fact)
            failure_json = dict(self.plans[-1].failure or {})
            failure_json.update(fact=_fact(fact), predicate=record.predicate, reason=record.reason.text,
                                obstacle=record.reason.obstacle or None, blocker=record.reason.blocker or None)
            self.plans[-1] = replace(self.plans[-1], failure=failure_json)
            self.say(f"  {_fact(fact)} written: {record.reason.text}")
        facts = ", ".join(_fact(f) for f in dict.fromkeys(self.written)) or "none"
        return self._finish(False, (), f"{last}\ngave up after {self.max_replans} replan(s); failures written: {facts}",
                            ending="replans_used_up")

    # -- success ---------------------------------------------------------------------------
    def _succeed(self, outcome: PlanOutcome, res: GroundingResult) -> RunResult | None:
        """Execute and apply a grounded plan; ``None`` when execution deviated and the run recovers."""
        kb = self.kb
        report: ExecutionReport | None = None
        tracks: tuple[Any, ...] = ()  # measured along the paths by monitored execution
        if self.settings.execute and self._monitored():
            self.say("executing the plan step by step, monitored" +
                     (f" (faults p = {self.settings.faults})" if self.settings.faults else ""))
            t = time.perf_counter()
            mon = self.grounding.execute_monitored(res)
            self.stats.add("execution", time.perf_counter() - t)
            self.faults.extend(mon.faults)
            report = ExecutionReport(mon.ok, mon.message, mon.final_deviations, mon.seconds, 0.0, mon.problems)
            tracks = mon.tracks
            if mon.observation is not None:
                return self._recover(outcome, mon, time.perf_counter() - t)
            if not report.ok:
                return self._finish(False, outcome.steps, report.message, report, ending="execution_failed")
        before = kb.world.snapshot()
        self._apply_symbolic(outcome)
        self._apply_geometric(self.grounding.effects(res))
        names = [s.template.split(".")[-1] for s in outcome.steps]
        self.motion = self.grounding.motion_record(res, names)
        if tracks and len(tracks) == sum(s["kind"] == "path" for s in self.motion["segments"]):
            self.motion = with_measured(self.motion, tracks)  # every path ran (a seeded slip skips one)
        if self.settings.execute and report is None:
            self.say("executing the plan in the physics scene")
            t = time.perf_counter()
            report = self.grounding.execute(res, progress=self.say)
            self.stats.add("execution", time.perf_counter() - t)
            self.motion = with_measured(self.motion, report.tracks)
            if not report.ok:
                kb.world.restore(before)
                return self._finish(False, outcome.steps, report.message, report, ending="execution_failed")
        learned = self._learned(outcome, res)
        self._record_experience(learned)
        msg = (f"success: {len(outcome.steps)} step(s) grounded with {attempt_count(self.plans)} attempt(s), "
               f"{self.backtracks} backtrack(s), {len(self.plans) - 1} replan(s)" +
               (f", {len(self.recoveries)} recovery(ies)" if self.recoveries else ""))
        if report is not None:
            msg += f"; {report.message}"
        motion = self.grounding.keyframes(res, names)
        return self._finish(True, outcome.steps, msg, report, learned, self.grounding.final_robot(res), motion)

    def _monitored(self) -> bool:
        """Monitored step-by-step execution: with seeded faults, or when the setting ``monitor`` asks."""
        return self.settings.faults > 0 or bool(self.raw_settings.get("monitor", False))

    def _recover(self, outcome: PlanOutcome, mon: MonitorReport, seconds: float) -> RunResult | None:
        """Write what execution observed into the world and ground the rest from there (bounded)."""
        assert mon.observation is not None
        n = len(self.recoveries) + 1
        if n > self.settings.max_recoveries:
            return self._finish(False, outcome.steps, f"{mon.message}; gave up after "
                                f"{self.settings.max_recoveries} recovery(ies)", ending="recoveries_used_up")
        t = time.perf_counter()
        changes = observe_into_world(self.kb, outcome, mon.steps_done, mon.observation,
                                     tuple(self.grounding.robot.model.arms))
        self.grounding.restart_from(mon.observation.state)
        self.recoveries.append({
            "recovery": n, "plan": len(self.plans) - 1, "step": (mon.failed_step or 0) + 1,
            "steps_done": mon.steps_done, "message": mon.message,
            "deviations": [d.to_json() for d in mon.deviations], "faults": list(mon.faults),
            "observed": changes, "seconds": round(seconds + time.perf_counter() - t, 4),
            "at": round(time.perf_counter() - self.t0, 4)})
        self.say(f"  recovery {n}: {mon.message}; observed: " +
                 (", ".join(f"{c['change']} {c['fact']}" for c in changes) or "poses only"))
        return None

    def _apply_symbolic(self, outcome: PlanOutcome) -> None:
        """The plan's effects by the domain's action semantics, written to the world facts."""
        task = outcome.task
        init = task.problem.init
        state = init
        for s in outcome.steps:
            state = apply_step(task.domain, state, (s.template, s.args))
        world = self.kb.world
        sigs = world.signatures()
        for atom in sorted(init - state, key=str):
            if atom.pred in sigs:
                world.retract_fact(atom.pred, *atom.args)
        for atom in sorted(state - init, key=str):
            if atom.pred in sigs:
                world.assert_fact(atom.pred, *atom.args)

    def _apply_geometric(self, effects: GeometricEffects) -> None:
        """Final object poses and joint values from the simulation; removed objects lose their pose.

        Failure facts whose objects moved expire; their status is written at once.
        """
        world = self.kb.world
        for name in effects.removed:
            world.clear_pose(name)
        for name, pose in effects.poses.items():
            world.set_pose(name, pose)
            if effects.joints.get(name):
                world.set_joint_values(name, dict(effects.joints[name]))
        world.refresh_failures()

    def _learned(self, outcome: PlanOutcome, res: GroundingResult) -> list[dict[str, Any]]:
        out = []
        for c in res.chosen:
            step = outcome.steps[c.step]
            out.append({"template": step.template, "class": self.kb.class_of(step.args[0]), "object": step.args[0],
                        "args": list(step.args), "attempt": c.attempt, "alternative": c.alternative.label,
                        "params": _recorded(c.alternative.params)})
        return out

    def _tried(self) -> list[ExperienceRecord]:
        """Every other alternative of this run's plans: ``failed`` ones and ``dead_end`` ones (they worked,
        but nothing after them did), for :data:`EXPERIENCE_GRAPH`."""
        chosen = set(self.chosen_ids)
        out = []
        for plan in self.plans:
            steps = [s.split() for s in plan.steps]
            followed = {a.parent for a in plan.attempts if a.ok and a.parent}
            for a in plan.attempts:
                if a.id in chosen or a.step >= len(steps):
                    continue
                args = tuple(steps[a.step][1:])
                if not args or not self.kb.world.has(args[0]):
                    continue
                last = a.step == len(steps) - 1
                if a.ok and (last or a.id in followed):
                    continue  # it worked and something followed: no lesson
                out.append(ExperienceRecord(a.template, self.kb.class_of(args[0]), a.alternative,
                                            json.dumps(_plain(_recorded(a.params)), sort_keys=True), args, self.seed,
                                            self.run_id, outcome="dead_end" if a.ok else "failed",
                                            op=a.op.split("(")[0], attempt=a.id))
        return out

    def _record_experience(self, learned: list[dict[str, Any]]) -> None:
        """What worked and what did not, per template and object class, in :data:`EXPERIENCE_GRAPH` (one batch)."""
        self.chosen_ids = [item["attempt"] for item in learned]
        records = [ExperienceRecord(item["template"], item["class"], item["alternative"],
                                    json.dumps(_plain(item["params"]), sort_keys=True), tuple(item["args"]), self.seed,
                                    self.run_id, attempt=item["attempt"]) for item in learned]
        self.kb.world.record_experience([*self._tried(), *records])

    # -- the trace ---------------------------------------------------------------------------
    def _finish(self, success: bool, steps: tuple[PlanStep, ...], message: str,
                report: ExecutionReport | None = None, learned: list[dict[str, Any]] | None = None,
                final_robot: Mapping[str, float] | None = None,
                motion: tuple[tuple[Keyframe, ...], tuple[str, ...]] = ((), ()), *, ending: str = "solved"
                ) -> RunResult:
        assert ending in ENDINGS and (ending in ("solved", "holds")) == success, (ending, success)
        self._confirm()  # a fact still set aside was not refuted: it goes back
        st = self.stats
        times = {k: st.seconds.get(k, 0.0) for k in ("planning", "ik", "collision", "motion", "execution")}
        times["total"] = time.perf_counter() - self.t0
        counts = {k: st.counts.get(k, 0) for k in Trace.COUNT_KEYS}
        trace = Trace(self.scene, self.goal, self.seed, self.robot_name, self.planner, success, self.backtracks,
                      self.replans, message, times, counts, tuple(self.plans),
                      tuple(_fact(f) for f in self.kb.world.facts()), tuple(learned or ()),
                      {**(report.to_json() if report is not None else {}),
                       **({"recoveries": self.recoveries, "faults": self.faults}
                          if self.recoveries or self.faults else {})},
                      {k: v for k, v in vars(self.settings).items()}, self.motion)
        return RunResult(success, tuple(steps), trace, message, tuple(self.written), report, st, dict(final_robot or {}),
                         *motion, recoveries=tuple(self.recoveries), ending=ending,
                         reexamined=tuple(self.reexamined))


def run_script(scene_file: str | Path, argv: Sequence[str] = (), *,
               settings: Mapping[str, Any] | None = None) -> int:
    """The body of a task script (``scenes/*.py``): solve the scene file's goal and print the report.

    Progress goes to stderr (``PRAGMATA_QUIET=1`` turns it off); the report to stdout.

    :param argv: the script's arguments: an optional seed, a whole number from 0 (default 0).
    :param settings: grounding and body settings (e.g. ``{"placement": "packing"}``).
    :returns: the exit code: 0 if the task was solved, 1 if not, 2 for a bad argument.
    """
    from kb import load_kb, load_scene

    from .progress import to_stderr

    if len(argv) > 1 or (argv and not argv[0].isdigit()):
        print(f"usage: {Path(scene_file).with_suffix('.py').name} [SEED]  (SEED: a whole number from 0; "
              f"got {' '.join(argv)!r})", file=sys.stderr)
        return 2
    kb = load_kb()
    seed = int(argv[0]) if argv else 0
    scene = load_scene(kb, Path(scene_file), seed=seed)
    result = run_task(kb, scene.goal or "", seed=seed, scene=scene.name,
                      settings=dict(settings or {}), progress=to_stderr(), scene_file=scene_file)
    print(report(result, kb))
    return 0 if result.success else 1


def report(result: RunResult, kb: KnowledgeBase) -> str:
    """A run as text, for task scripts: the plan, the attempt tree, backtracks and replans, the final facts."""
    lines = ["plan:", *(f"  {step}" for step in result.steps), "attempts:", result.trace.tree(),
             f"backtracks {result.trace.backtracks}, replans {result.trace.replans}: {result.message}",
             "final facts: " + " ".join(_fact(f) for f in kb.world.facts())]
    return "\n".join(lines)




def _recorded(params: Mapping[str, Any]) -> dict[str, Any]:
    """An alternative's parameters as experience keeps them (without why it was ordered where it was)."""
    return {k: v for k, v in params.items() if k not in ORDER_PARAMS}


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value
