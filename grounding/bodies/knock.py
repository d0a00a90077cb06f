"""Body of ``_hammer.knock``: strike what is to be knocked in with the held object's face.

The hand holds the tool since ``pick`` (any grasp of its own grasp set). The
striking face is the tool's ``strike`` task frame (z out of the face) when its
class has one, else its flat bottom face: the object frame turned half a turn
about x, so that its z points down out of the bottom (every object's frame
sits at the centre of its bottom face). A stone standing in for a hammer
(:mod:`reasoner.substitution`) therefore strikes with its own bottom, held by
its own grasp.

The process model:

1. carry the tool so that the face lies ``ABOVE`` over the target's ``head``
   task frame, facing it (the face's z against the head's z);
2. lower it straight until the face is ``GAP`` from the head (the strike: the
   simulation is kinematic with collision checks, so it stops just short of
   contact rather than modelling the impact);
3. lift it straight back.

Alternatives: the face turned about the head's axis by each of ``TURNS``
(another turn may keep the arm clear of what stands beside the target).
When the tool is a substitute, its alternative's parameters say so, with the
needs it meets (``substitute_for``, ``substitution``), so the trace carries
the reason.
"""

from __future__ import annotations

import math

import numpy as np

from kb.pose import Pose, quat_from_axis_angle
from kb.substitutes import check_needs, needs_of, parameter_type

from ..ops import Alternative, Target, plan_to, retreat
from .registry import BodyContext, register

#: how high above the head the face is brought before the strike (m)
ABOVE = 0.06
#: how far from the head the strike stops (m)
GAP = 0.002
#: turns of the face about the head's axis tried, in degrees
TURNS = (0.0, 90.0, 180.0, 270.0)

#: the bottom face of an object: z out of the bottom
BOTTOM = Pose((0.0, 0.0, 0.0), quat_from_axis_angle((1.0, 0.0, 0.0), math.pi))


def next_turn(ctx: BodyContext, turns: tuple[float, ...]) -> float | None:
    """The first of ``turns`` (degrees) not yet in the step's history (recorded there), ``None`` when all were."""
    todo = [t for t in turns if f"turn {t:g}" not in ctx.history]
    if not todo:
        return None
    ctx.history.append(f"turn {todo[0]:g}")
    return todo[0]


def turned(axis: tuple[float, float, float], deg: float) -> Pose:
    """A rotation by ``deg`` degrees about ``axis``."""
    return Pose((0.0, 0.0, 0.0), quat_from_axis_angle(axis, math.radians(deg)))


def face_of(ctx: BodyContext, tool: str) -> tuple[str, Pose]:
    """The striking face of ``tool`` in its frame: its ``strike`` task frame, or its bottom face."""
    strike = ctx.kb.get_prop(tool, "taskFrame", key="strike", default=None)
    if strike is not None:
        geo = ctx.kb.get_prop(tool, "geometry")
        return "strike", geo.link_pose(strike.link, {}) * strike.pose
    return "bottom", BOTTOM


def substitution_params(ctx: BodyContext, obj: str, var: str = "?h") -> dict[str, object]:
    """``substitute_for`` and the needs met, when ``obj`` is not of the type the header gives ``var``."""
    stands_for = parameter_type(ctx.kb, ctx.template, var)
    cls = ctx.kb.world.class_of(obj)
    if stands_for is None or stands_for not in ctx.kb.classes or ctx.kb.is_subclass(cls, stands_for):
        return {}
    checks = check_needs(ctx.kb, cls, needs_of(ctx.kb, ctx.template, var))
    return {"substitute_for": stands_for, "substitution": f"{obj} ({cls}) stands in for {stands_for}: " +
            ", ".join(c.text() for c in checks)}


@register("hammer.knock")
def knock(ctx: BodyContext, h: str, n: str, m: str) -> Alternative | None:
    """Bring ``h``'s face above ``n``'s head, lower it onto the head, lift it back."""
    turn = next_turn(ctx, TURNS)
    if turn is None:
        return None
    which, face = face_of(ctx, h)
    head = ctx.pose(n) * ctx.kb.get_prop(n, "taskFrame", key="head").pose
    # the face's frame over the head: its z against the head's, turned about the head's axis
    over = head * Pose((0.0, 0.0, ABOVE)) * turned((0.0, 0.0, 1.0), turn) * turned((1.0, 0.0, 0.0), 180.0)
    above = over * face.inv()  # the tool's own frame
    up = np.asarray(head.apply((0.0, 0.0, 1.0)), float) - np.asarray(head.apply((0.0, 0.0, 0.0)), float)
    drop = ABOVE - GAP
    lower = (float(-drop * up[0]), float(-drop * up[1]), float(-drop * up[2]))
    ops = (
        plan_to(m, Target(above, moving=h)),
        retreat(m, lower),
        retreat(m, (-lower[0], -lower[1], -lower[2])),
    )
    return Alternative(f"{which} face turned {turn:g}", ops,
                       {"face": which, "turn": turn, **substitution_params(ctx, h)})
