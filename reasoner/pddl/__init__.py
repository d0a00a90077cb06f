"""The symbolic layer: a PDDL model, its one formatter, a real parser, negation
compilation, planner backends and plan validation. Independent of the kb.

Typical use::

    from reasoner.pddl import Domain, Problem, format_domain, get_planner
    result = get_planner("fd").solve(domain, problem)
    if result.solved: ...

The parser (:mod:`.parse`, built on lark and the ``pddl`` package) is loaded
lazily (PEP 562) so that commands which never parse PDDL do not pay for it.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from .model import ROOT as ROOT
from .model import Action as Action
from .model import And as And
from .model import Atom as Atom
from .model import Domain as Domain
from .model import Formula as Formula
from .model import Literal as Literal
from .model import Not as Not
from .model import Predicate as Predicate
from .model import Problem as Problem
from .model import Type as Type
from .model import TypeHierarchy as TypeHierarchy
from .model import check_action as check_action
from .checks import check_problem as check_problem
from .model import conjunction as conjunction
from .names import decode_name as decode_name
from .names import encode_name as encode_name
from .negation import Compiled as Compiled
from .negation import compile_negations as compile_negations
from .planners import PLANNERS as PLANNERS
from .planners import FastDownwardPlanner as FastDownwardPlanner
from .planners import Planner as Planner
from .planners import PlanResult as PlanResult
from .planners import PlanStatus as PlanStatus
from .planners import PyperplanPlanner as PyperplanPlanner
from .planners import get_planner as get_planner
from .planners import solve as solve
from .text import format_action_header as format_action_header
from .text import format_domain as format_domain
from .text import format_problem as format_problem
from .validate import Step as Step
from .validate import apply_step as apply_step
from .validate import validate_plan as validate_plan
from .validate import PlanCheck as PlanCheck
from .validate import check_plan as check_plan
from .portable import PlanFileError as PlanFileError
from .portable import PlanLine as PlanLine
from .portable import Portable as Portable
from .portable import PortableNames as PortableNames
from .portable import format_portable_domain as format_portable_domain
from .portable import format_portable_problem as format_portable_problem
from .portable import portable_task as portable_task
from .portable import read_plan as read_plan
from .portable import read_plan_file as read_plan_file

if TYPE_CHECKING:
    from .parse import DomainTextError as DomainTextError
    from .parse import HeaderError as HeaderError
    from .parse import parse_action_header as parse_action_header
    from .parse import parse_domain as parse_domain
    from .parse import parse_goal as parse_goal
    from .parse import parse_problem as parse_problem

_LAZY = {name: "parse" for name in ("DomainTextError", "HeaderError", "parse_action_header", "parse_domain",
                                     "parse_goal", "parse_problem")}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
