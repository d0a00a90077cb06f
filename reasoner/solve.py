"""Symbolic planning of a goal in the current world: build the task, plan, validate, explain.

:func:`plan_goal` is what ``pragmata plan`` does; the plan-ground-replan loop
(:mod:`reasoner.run`) calls it again after grounding wrote failure facts.
:func:`plan_from_file` reads another planner's plan instead (``--from-plan``).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

from kb import KnowledgeBase
from kb.errors import PlanningError

from .assign import assign_manipulators, hold_briefly, reassign_holds
from .domain import Task, build_task
from .pddl import (Action, PlanFileError, PlanStatus, check_plan, get_planner, portable_task, read_plan_file,
                   validate_plan)
from .pddl.text import format_formula

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class PlanStep:
    """One step of a plan: the template (PDDL action) and its arguments."""

    template: str
    args: tuple[str, ...]

    def __str__(self) -> str:
        """As the paper writes it: ``_object.pick small_bottle right_arm table``."""
        return " ".join((self.template, *self.args))


@dataclass(frozen=True)
class PlanOutcome:
    """A plan (or why there is none) and what it took."""

    solved: bool
    steps: tuple[PlanStep, ...]
    task: Task
    planner: str
    message: str = ""
    times: dict[str, float] = field(default_factory=dict)
    pruned: bool = True


def plan_goal(kb: KnowledgeBase, goal: str, *, planner: str = "pyperplan", prune: bool = True) -> PlanOutcome:
    """Plan ``goal`` from the current world; "no plan" is an outcome with a message, not an error.

    With pruning, a goal that the pruned task cannot reach is planned again on
    the full task before "no plan" is concluded (pruning is incomplete, see
    :mod:`reasoner.relevance`). A goal literal that no action of the domain can
    change (:attr:`Task.hopeless`) is "no plan" without asking a planner, and
    a goal that holds already is the empty plan.

    :raises PlanningError: for an unknown planner, a planner that fails, or an invalid plan
    :raises DomainTextError: for a goal that does not parse or names what the world lacks
    """
    backend = get_planner(planner)
    t0 = time.perf_counter()
    task = build_task(kb, goal, prune=prune)
    t1 = time.perf_counter()
    times = {"domain": t1 - t0, "search": 0.0}
    if task.hopeless:
        return PlanOutcome(False, (), task, planner, no_plan_message(task, kb), times, prune)
    if validate_plan(task.domain, task.problem, ())[0]:  # the goal holds already (or is empty)
        return PlanOutcome(True, (), task, planner, "the goal holds already", times, prune)
    result = backend.solve(task.domain, task.problem)
    times["search"] = time.perf_counter() - t1
    if not result.solved and prune and result.status is PlanStatus.UNSOLVABLE:
        log.info("pruned task for %s has no plan; planning on the full task", goal)
        t2 = time.perf_counter()
        full = build_task(kb, goal, prune=False)
        t3 = time.perf_counter()
        result2 = backend.solve(full.domain, full.problem)
        times["domain"] += t3 - t2
        times["search"] += time.perf_counter() - t3
        times["fallback"] = time.perf_counter() - t2
        if result2.solved or result2.status is not PlanStatus.UNSOLVABLE:
            task, result, prune = full, result2, False
    if result.status is PlanStatus.ERROR:
        raise PlanningError(f"planner {planner} failed: {result.reason}")
    if not result.solved:
        return PlanOutcome(False, (), task, planner, no_plan_message(task, kb), times, prune)
    steps = reassign_holds(kb, task, hold_briefly(kb, task, assign_manipulators(kb, task, result.steps)))
    ok, why = validate_plan(task.domain, task.problem, steps)
    if not ok:
        raise PlanningError(f"planner {planner} returned an invalid plan: {why}")
    return PlanOutcome(True, _plan_steps(task, steps), task, planner, "", times, prune)


def goal_movers(kb: KnowledgeBase, goal: str) -> list[str]:
    """The objects ``goal`` must move: the first arguments of its atoms of a predicate that obstacle facts
    are declared for (``pc:obstacleFor``: ``on``) that do not hold now, in the goal's order."""
    preds = {q for rec in kb.predicates() for q in rec.obstacle_for}
    task = build_task(kb, goal, prune=False)
    return list(dict.fromkeys(a.args[0] for a in task.problem.goal.positive
                              if a.pred in preds and a.args and a not in task.problem.init))


def _plan_steps(task: Task, steps: Sequence[tuple[str, Sequence[str]]]) -> tuple[PlanStep, ...]:
    """The template steps of a valid plan: a clearing variant is its action with one more argument
    (:mod:`reasoner.obstacles`)."""
    plan = []
    for a, args in steps:
        name, n = task.variants.get(a, (a, len(args)))
        plan.append(PlanStep(name, tuple(args[:n])))
    return tuple(plan)


def plan_from_file(kb: KnowledgeBase, goal: str, path: Path) -> tuple[PlanOutcome, tuple[int, ...]]:
    """Another planner's plan for ``goal``, read from ``path``, mapped back and checked on the full task.

    The plan is checked against the *full* task (no pruning): a plan found for the
    pruned portable task uses a subset of the objects, and a plan valid on the full
    task is valid in the world. Names are mapped with the full task's portable name
    table (:func:`reasoner.pddl.portable_task`); pragmata's own names are accepted too.

    :returns: the plan as an outcome (``planner`` ``"file"``), and each step's line in the file.
    :raises PlanFileError: for a file that cannot be read, a bad line (``kind`` ``syntax``,
        ``unknown_name``) or a plan that does not reach the goal (``kind`` ``invalid``, at the
        first bad step's line).
    """
    task = build_task(kb, goal, prune=False)
    portable = portable_task(task.domain, task.problem)
    known = {a.name for a in task.domain.actions} | {o for o, _ in task.problem.objects}
    lines = read_plan_file(path, names=portable.names, known=known)
    steps = [pl.step for pl in lines]
    verdict = check_plan(task.domain, task.problem, steps)
    if not verdict.ok:
        line = lines[verdict.failed_step - 1].line if verdict.failed_step is not None else None
        raise PlanFileError(verdict.reason, kind="invalid", path=path, line=line)
    outcome = PlanOutcome(True, _plan_steps(task, steps), task, "file", verdict.reason, {}, False)
    return outcome, tuple(pl.line for pl in lines)


def goal_text(task: Task) -> str:
    """The goal as the user wrote it: one atom bare, a conjunction as ``(and ...)``."""
    parts = task.problem.goal.parts
    return str(parts[0]) if len(parts) == 1 else format_formula(task.problem.goal)


def no_plan_message(task: Task, kb: KnowledgeBase | None = None) -> str:
    """Why no plan exists: the goal, the actions that could reach it, and what kept others out."""
    text = goal_text(task)
    goal = task.problem.goal
    makes = {a.pred for a in goal.positive}
    unmakes = {a.pred for a in goal.negative}

    def can_reach(action: Action) -> bool:
        return bool(makes & {e.pred for e in action.add_effects} or unmakes & {e.pred for e in action.del_effects})

    reaches: set[str] = set()
    failure_preds = {"unreachable"}
    if kb is not None:
        from .templates import load_templates

        reaches = {t.name for t in load_templates(kb) if can_reach(t.action)}
        failure_preds = {rec.name for rec in kb.predicates() if rec.is_failure}
    reaching = [a.name for a in task.domain.actions if can_reach(a)]
    lines = [f"no plan: no sequence of actions reaches the goal {text} from the current world"]
    if task.hopeless and len(goal.parts) > 1:
        lines.append("  no action in the domain can change " + ", ".join(str(a) for a in task.hopeless))
    elif task.hopeless or not reaching:
        lines.append("  no action in the domain reaches it")
    else:
        lines.append(f"  actions that could make it true: {', '.join(reaching)} — but their preconditions "
                     "cannot all be met")
    for name, why in sorted(task.excluded, key=lambda e: (e[0] not in reaches, e[0])):
        if kb is None or name in reaches:
            lines.append(f"  {name} could reach it but is not available: {why}")
    failures = [a for a in task.problem.init if a.pred in failure_preds]
    if failures:
        lines.append("  known failures: " + ", ".join(str(a) for a in sorted(failures, key=str)))
    expired = kb.world.failures(expired=True) if kb is not None else []
    if expired:
        lines.append("  expired failure facts (their geometry changed; not used): " + ", ".join(
            f"({' '.join(f.fact)}) [{', '.join(f.changed)} changed]" for f in expired))
    return "\n".join(lines)
