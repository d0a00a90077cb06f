"""pragmata's reasoner: action templates, PDDL from the world graph, planners, the plan-ground-replan loop."""

from .domain import Task as Task, build_task as build_task
from .solve import PlanOutcome as PlanOutcome, PlanStep as PlanStep, plan_goal as plan_goal
from .templates import LintIssue as LintIssue, Template as Template, lint as lint, load_templates as load_templates

__all__ = ["LintIssue", "PlanOutcome", "PlanStep", "Task", "Template", "build_task", "lint", "load_templates",
           "plan_goal"]
