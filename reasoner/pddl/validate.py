"""Plan semantics: ground a step, apply it, and validate a whole plan.

STRIPS semantics as both planners implement them: a step is applicable when
its positive preconditions hold and its negated ones do not; the successor is
``(state - delete) | add`` (an atom both deleted and added stays true).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from .model import Action, And, Atom, Domain, Problem

#: A plan step: the action's name and its arguments (object names).
Step = tuple[str, tuple[str, ...]]


def _bind(atom: Atom, binding: dict[str, str]) -> Atom:
    return Atom(atom.pred, tuple(binding.get(a, a) for a in atom.args))


def _step_str(step: Step) -> str:
    return "(" + " ".join((step[0], *step[1])) + ")"


def bind_step(domain: Domain, step: Step, object_types: dict[str, str] | None = None) -> tuple[Action, dict[str, str]]:
    """The action and parameter binding for a step.

    :param object_types: when given, arguments must be declared and fit the parameter types
    :raises ValueError: on an unknown action, wrong arity, or (with ``object_types``) a bad argument
    """
    name, args = step
    action = domain.action_map.get(name)
    if action is None:
        raise ValueError(f"unknown action {name!r}")
    if len(args) != len(action.params):
        raise ValueError(f"{name} takes {len(action.params)} argument(s), got {len(args)}")
    if object_types is not None:
        for arg, (var, want) in zip(args, action.params):
            have = object_types.get(arg)
            if have is None:
                raise ValueError(f"undeclared object {arg!r}")
            if not domain.hierarchy.fits(have, want):
                raise ValueError(f"{arg!r} is a {have!r}, but {var} of {name} must be a {want!r}")
    return action, dict(zip(action.variables, args))


def holds(condition: And, state: frozenset[Atom], binding: dict[str, str] | None = None) -> Atom | None:
    """``None`` if the condition holds in ``state``, else the first atom that fails."""
    b = binding or {}
    for atom in condition.positive:
        ground = _bind(atom, b)
        if ground not in state:
            return ground
    for atom in condition.negative:
        ground = _bind(atom, b)
        if ground in state:
            return ground
    return None


def apply_step(domain: Domain, state: Iterable[Atom], step: Step) -> frozenset[Atom]:
    """The state after a step (preconditions are not checked; see :func:`validate_plan`)."""
    action, binding = bind_step(domain, step)
    current = frozenset(state)
    delete = {_bind(a, binding) for a in action.del_effects}
    add = {_bind(a, binding) for a in action.add_effects}
    return (current - delete) | add


@dataclass(frozen=True)
class PlanCheck:
    """The verdict of :func:`check_plan`.

    :param ok: whether every step is applicable and the goal holds at the end
    :param steps: how many steps the plan has
    :param failed_step: 1-based index of the first bad step (``None``: all applicable, or the plan is fine)
    :param kind: ``ok``, ``bad_step`` (unknown action, wrong arity, bad argument), ``precondition`` or ``goal``
    :param atom: the precondition or goal atom that fails
    :param negated: whether that atom fails because it is true where the formula negates it
    :param reason: a sentence for people, rendered from the fields above
    """

    ok: bool
    steps: int
    failed_step: int | None = None
    kind: str = "ok"
    atom: Atom | None = None
    negated: bool = False
    reason: str = ""


def check_plan(domain: Domain, problem: Problem, steps: Iterable[Step]) -> PlanCheck:
    """Apply a plan from the initial state, checking each precondition and then the goal."""
    state = problem.init
    types = problem.object_types
    steps = tuple(steps)
    for i, step in enumerate(steps, start=1):
        try:
            action, binding = bind_step(domain, step, types)
        except ValueError as exc:
            return PlanCheck(False, len(steps), i, "bad_step", reason=f"step {i} {_step_str(step)}: {exc}")
        failed = holds(action.precondition, state, binding)
        if failed is not None:
            neg = failed in state
            what = "is true (the precondition negates it)" if neg else "is false"
            return PlanCheck(False, len(steps), i, "precondition", failed, neg,
                             f"step {i} {_step_str(step)}: precondition {failed} {what}")
        state = apply_step(domain, state, step)
    failed = holds(problem.goal, state)
    if failed is not None:
        neg = failed in state
        what = "is true (the goal negates it)" if neg else "is false"
        return PlanCheck(False, len(steps), None, "goal", failed, neg,
                         f"after {len(steps)} step(s) the goal atom {failed} {what}")
    return PlanCheck(True, len(steps), reason=f"plan of {len(steps)} step(s) reaches the goal")


def validate_plan(domain: Domain, problem: Problem, steps: Iterable[Step]) -> tuple[bool, str]:
    """Apply a plan from the initial state, checking each precondition and then the goal.

    :returns: ``(True, "...")`` if the plan is executable and reaches the goal,
        otherwise ``(False, reason)`` naming the step and the failing atom
        (:func:`check_plan` gives the same verdict as fields)
    """
    verdict = check_plan(domain, problem, steps)
    return verdict.ok, verdict.reason
