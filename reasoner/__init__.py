"""pragmata's reasoner: action templates, PDDL from the world graph, planners, the plan-ground-replan loop.

The public names are loaded lazily (PEP 562): ``import reasoner.cli`` for a
command that only queries the kb does not import the PDDL parser.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .domain import Task as Task, build_task as build_task
    from .solve import PlanOutcome as PlanOutcome, PlanStep as PlanStep, plan_goal as plan_goal
    from .templates import (LintIssue as LintIssue, Template as Template, lint as lint,
                            load_templates as load_templates)

_EXPORTS = {"Task": "domain", "build_task": "domain", "PlanOutcome": "solve", "PlanStep": "solve",
            "plan_goal": "solve", "LintIssue": "templates", "Template": "templates", "lint": "templates",
            "load_templates": "templates"}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
