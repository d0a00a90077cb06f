"""Plan semantics: ground a step, apply it, and validate a whole plan.

STRIPS semantics as both planners implement them: a step is applicable when
its positive preconditions hold and its negated ones do not; the successor is
``(state - delete) | add`` (an atom both deleted and added stays true).
"""

from __future__ import annotations

from collections.abc import Iterable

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


def validate_plan(domain: Domain, problem: Problem, steps: Iterable[Step]) -> tuple[bool, str]:
    """Apply a plan from the initial state, checking each precondition and then the goal.

    :returns: ``(True, "...")`` if the plan is executable and reaches the goal,
        otherwise ``(False, reason)`` naming the step and the failing atom
    """
    state = problem.init
    types = problem.object_types
    steps = tuple(steps)
    for i, step in enumerate(steps, start=1):
        try:
            action, binding = bind_step(domain, step, types)
        except ValueError as exc:
            return False, f"step {i} {_step_str(step)}: {exc}"
        failed = holds(action.precondition, state, binding)
        if failed is not None:
            what = "is true (the precondition negates it)" if failed in state else "is false"
            return False, f"step {i} {_step_str(step)}: precondition {failed} {what}"
        state = apply_step(domain, state, step)
    failed = holds(problem.goal, state)
    if failed is not None:
        what = "is true (the goal negates it)" if failed in state else "is false"
        return False, f"after {len(steps)} step(s) the goal atom {failed} {what}"
    return True, f"plan of {len(steps)} step(s) reaches the goal"
