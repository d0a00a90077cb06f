"""Body of ``_jug.pour``: tilt the held container about its pouring point above what it fills.

The pouring point is the container's ``spout`` task frame when its class has
one, else the point of its rim towards its +x (an open vessel's frame is the
centre of its bottom; the rim is at its outer radius and its height): a cup
standing in for a missing jug (:mod:`reasoner.substitution`) pours over its
own rim, sized by its own geometry.

The process model:

1. carry the container upright so that its pouring point lies above the
   goal's ``fill`` task frame, its bottom ``ABOVE`` that frame;
2. tilt it by ``TILT`` about the horizontal axis through the pouring point
   (the point stays where it is; the container's +x goes down);
3. turn it back upright.

Alternatives: the pouring direction turned about the vertical by each of
``TURNS`` (the container's own yaw and the hand's reach decide which works).
"""

from __future__ import annotations

from kb.pose import Pose

from ..ops import Alternative, Target, plan_to
from .knock import next_turn, substitution_params, turned
from .registry import BodyContext, register

#: clearance between the upright container's bottom and the goal's fill frame (m): the pouring point
#: is this much higher than the container is tall, so the container clears the goal before it tilts
ABOVE = 0.06
#: how far the container is tilted (degrees)
TILT = 100.0
#: pouring directions tried about the vertical, degrees
TURNS = (0.0, 90.0, -90.0, 180.0)


def pour_point(ctx: BodyContext, j: str) -> tuple[str, tuple[float, float, float]]:
    """The pouring point of ``j`` in its frame: its ``spout`` task frame, or its rim towards +x."""
    spout = ctx.kb.get_prop(j, "taskFrame", key="spout", default=None)
    geo = ctx.kb.get_prop(j, "geometry")
    if spout is not None:
        p = (geo.link_pose(spout.link, {}) * spout.pose).p
        return "spout", (float(p[0]), float(p[1]), float(p[2]))
    fp = ctx.kb.get_prop(j, "footprint")
    return "rim", (float(fp.half_extents()[0]), 0.0, float(geo.height()))


@register("jug.pour")
def pour(ctx: BodyContext, j: str, g: str, l: str, m: str) -> Alternative | None:  # noqa: E741 - the header's ?l
    """Bring ``j``'s pouring point above ``g``'s fill frame, tilt it there, turn it back."""
    turn = next_turn(ctx, TURNS)
    if turn is None:
        return None
    which, point = pour_point(ctx, j)
    fill = ctx.pose(g) * ctx.kb.get_prop(g, "taskFrame", key="fill").pose
    at = Pose((fill.p[0], fill.p[1], fill.p[2] + ABOVE + point[2])) * turned((0.0, 0.0, 1.0), turn)
    to_point = Pose((-point[0], -point[1], -point[2]))
    upright = at * to_point
    tilted = at * turned((0.0, 1.0, 0.0), TILT) * to_point
    ops = (
        plan_to(m, Target(upright, moving=j)),
        plan_to(m, Target(tilted, moving=j)),
        plan_to(m, Target(upright, moving=j)),
    )
    return Alternative(f"pour over the {which}, turned {turn:g}", ops,
                       {"pour_point": which, "turn": turn, **substitution_params(ctx, j, "?j")})
