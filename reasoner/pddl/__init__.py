"""The symbolic layer: a PDDL model, its one formatter, a real parser, negation
compilation, planner backends and plan validation. Independent of the kb.

Typical use::

    from reasoner.pddl import Domain, Problem, format_domain, get_planner
    result = get_planner("fd").solve(domain, problem)
    if result.solved: ...
"""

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
from .parse import DomainTextError as DomainTextError
from .parse import HeaderError as HeaderError
from .parse import parse_action_header as parse_action_header
from .parse import parse_domain as parse_domain
from .parse import parse_goal as parse_goal
from .parse import parse_problem as parse_problem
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
