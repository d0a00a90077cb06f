"""What a name of an object, class, predicate or action may be: lowercase PDDL-safe words.

Instances of the world graph become PDDL objects, and PDDL names are
case-insensitive and exclude a few keywords: an object named ``and``, ``not``
or ``Small_Bottle`` would break (or silently merge in) the planner's problem.
The rule is checked where a name enters the world (:func:`kb.validate.check_instance_name`:
a scene's object at its line, a saved world's instance) and where PDDL is built
(:mod:`reasoner.pddl.names` re-exports it).
"""

from __future__ import annotations

import re

__all__ = ["KEYWORDS", "NAME_RE", "VAR_RE", "name_problem"]

#: A pragmata name: lowercase ASCII, starting with a letter or ``_``, then
#: letters, digits, ``_``, ``-`` and ``.``; ``--`` is reserved for the encoding.
NAME_RE = re.compile(r"(?!.*--)[a-z_][a-z0-9_.\-]*\Z")

#: A variable: ``?`` followed by a name.
VAR_RE = re.compile(r"\?(?!.*--)[a-z_][a-z0-9_.\-]*\Z")

#: Words that cannot name a type, predicate, action or object.
KEYWORDS = frozenset(
    {
        "and", "or", "not", "imply", "exists", "forall", "when", "either", "oneof",
        "define", "domain", "problem", "object", "number",
        "increase", "decrease", "assign", "scale-up", "scale-down",
        "minimize", "maximize", "total-cost",
    }
)


def name_problem(value: object, *, variable: bool = False) -> str | None:
    """Say what is wrong with a name, or ``None`` if it is a valid pragmata name.

    :param value: the candidate name
    :param variable: whether a variable (``?x``) is expected
    """
    if not isinstance(value, str):
        return f"expected a string, got {value!r}"
    if variable:
        if not value.startswith("?"):
            return f"variable {value!r} must start with '?'"
        body = value[1:]
    else:
        body = value
    if not body:
        return f"empty name {value!r}"
    if body != body.lower():
        return f"name {value!r} has uppercase letters (PDDL names are case-insensitive; pragmata uses lowercase)"
    if "--" in body:
        return f"name {value!r} contains '--' (reserved)"
    if not (VAR_RE if variable else NAME_RE).match(value):
        return (
            f"invalid name {value!r}: use a lowercase letter or '_' first, "
            "then letters, digits, '_', '-', '.'"
        )
    if not variable and body in KEYWORDS:
        return f"name {value!r} is a PDDL keyword"
    return None
