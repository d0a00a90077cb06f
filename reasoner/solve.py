"""Symbolic planning of a goal in the current world: build the task, plan, validate, explain.

:func:`plan_goal` is what ``pragmata plan`` does; the plan-ground-replan loop
(:mod:`reasoner.run`) calls it again after grounding wrote failure facts.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from kb import KnowledgeBase
from kb.errors import PlanningError

from .assign import assign_manipulators
from .domain import Task, build_task
from .pddl import PlanResult, get_planner, validate_plan
from .pddl.text import format_formula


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
    the full task before "no plan" is concluded.
    """
    backend = get_planner(planner)
    t0 = time.perf_counter()
    task = build_task(kb, goal, prune=prune)
    t1 = time.perf_counter()
    result = backend.solve(task.domain, task.problem)
    t2 = time.perf_counter()
    times = {"domain": t1 - t0, "search": t2 - t1}
    if not result.solved and prune and result.status.value == "unsolvable":
        full = build_task(kb, goal, prune=False)
        t3 = time.perf_counter()
        result2 = backend.solve(full.domain, full.problem)
        times["domain"] += t3 - t2
        times["search"] += time.perf_counter() - t3
        if result2.solved or result2.status.value != "unsolvable":
            task, result, prune = full, result2, False
    if result.status.value == "error":
        raise PlanningError(f"planner {planner} failed: {result.reason}")
    if not result.solved:
        return PlanOutcome(False, (), task, planner, no_plan_message(task, kb), times, prune)
    steps = assign_manipulators(kb, task, result.steps)
    ok, why = validate_plan(task.domain, task.problem, steps)
    if not ok:
        raise PlanningError(f"planner {planner} returned an invalid plan: {why}")
    return PlanOutcome(True, tuple(PlanStep(a, tuple(args)) for a, args in steps), task, planner, "", times, prune)


def goal_text(task: Task) -> str:
    parts = task.problem.goal.parts
    return str(parts[0]) if len(parts) == 1 else format_formula(task.problem.goal)


def no_plan_message(task: Task, kb: KnowledgeBase | None = None) -> str:
    """Why no plan exists: the goal, the actions that could reach it, and what kept others out."""
    goal = goal_text(task)
    goal_preds = {a.pred for a in task.problem.goal.atoms()}
    reaches: set[str] = set()
    if kb is not None:
        from .templates import load_templates

        reaches = {t.name for t in load_templates(kb) if goal_preds & {e.pred for e in t.action.effect.atoms()}}
    reaching = [a.name for a in task.domain.actions if goal_preds & {e.pred for e in a.effect.atoms()}]
    lines = [f"no plan: no sequence of actions reaches the goal {goal} from the current world"]
    if reaching:
        lines.append(f"  actions that could make it true: {', '.join(reaching)} — but their preconditions "
                     "cannot all be met")
    else:
        lines.append("  no action in the domain reaches it")
    for name, why in sorted(task.excluded, key=lambda e: (e[0] not in reaches, e[0])):
        if kb is None or name in reaches:
            lines.append(f"  {name} could reach it but is not available: {why}")
    failures = [a for a in task.problem.init if a.pred == "unreachable"]
    if failures:
        lines.append("  known failures: " + ", ".join(str(a) for a in sorted(failures, key=str)))
    return "\n".join(lines)


def planner_result_text(result: PlanResult) -> str:
    return "\n".join(" ".join((a, *args)) for a, args in result.steps)
