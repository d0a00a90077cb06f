"""Bodies of the generic ``_object`` templates: pick and place (the paper's listing)."""

from __future__ import annotations

from kb.pose import Pose

from ..ops import Alternative, Target, bind, move_hand, plan_to, release, retreat
from .registry import BodyContext, register

#: how far a picked object is lifted, and how far the hand backs off after placing
LIFT = 0.08
#: clearance between a placed object's bottom and the surface
PLACE_CLEARANCE = 0.002


def usable_grasps(ctx: BodyContext, obj: str, manip: str):  # noqa: ANN201 - list[Grasp]
    """The object's grasp set for this manipulator's hand, restricted to the current action."""
    grasps = ctx.kb.get_prop(obj, "graspSet", key=manip)
    return [g for g in grasps if g.usable_for(ctx.action)]


def next_grasp(ctx: BodyContext, obj: str, manip: str):  # noqa: ANN201 - Grasp | None
    """The first grasp not yet in the step's history (and record it there)."""
    for g in usable_grasps(ctx, obj, manip):
        if g.name in ctx.history:
            continue
        ctx.history.append(g.name)
        return g
    return None


@register("object.pick")
def pick(ctx: BodyContext, o: str, m: str, t: str) -> Alternative | None:
    """Grasp ``o`` standing on ``t`` with ``m``: next grasp of the grasp set, approach, close, lift."""
    g = next_grasp(ctx, o, m)
    if g is None:
        return None  # no more alternatives
    ops = (
        move_hand(m, g.approach_hand),
        plan_to(m, Target(g.approach_frame, ref=o, link=g.link)),
        plan_to(m, Target(g.grasp_frame, ref=o, link=g.link)),
        bind(m, o, g.link),
        move_hand(m, g.pre_grasp),
        move_hand(m, g.grasp),
        retreat(m, (0.0, 0.0, LIFT)),
    )
    return Alternative(f"grasp {g.name}", ops, {"grasp": g.name})


@register("object.place")
def place(ctx: BodyContext, o: str, t: str, m: str) -> Alternative | None:
    """Put ``o`` held by ``m`` on ``t`` at a sample drawn uniformly over ``t``'s support area.

    The object's footprint keeps the sample inside the area; at most
    ``place_samples`` samples (the paper uses three) are drawn per call.
    """
    budget = int(ctx.setting("place_samples", 3))
    if len(ctx.history) >= budget:
        return None
    area = ctx.kb.get_prop(t, "supportArea")
    hx, hy = ctx.kb.get_prop(o, "footprint").half_extents()
    free_x, free_y = area.size[0] / 2 - hx, area.size[1] / 2 - hy
    if free_x < 0 or free_y < 0:
        ctx.history.append("too small")
        return None  # the object does not fit on this surface at all
    x = float(ctx.rng.uniform(-free_x, free_x))
    y = float(ctx.rng.uniform(-free_y, free_y))
    k = len(ctx.history) + 1
    ctx.history.append(f"sample {k}")
    top = ctx.pose(t) * area.offset
    current = ctx.pose(o)
    yaw = current.rpy_deg()[2]
    spot = top * Pose((x, y, 0.0))
    goal = Pose.from_xyz_rpy((spot.p[0], spot.p[1], spot.p[2] + PLACE_CLEARANCE), (0, 0, yaw))
    above = Pose((goal.p[0], goal.p[1], goal.p[2] + LIFT), goal.q)
    held = ctx.holding(m)
    opening = ctx.kb.get_prop(o, "graspSet", key=m)
    pre = next((g.pre_grasp for g in opening if held and g.name == held[1]), 0.08)
    ops = (
        plan_to(m, Target(above, moving=o)),
        plan_to(m, Target(goal, moving=o)),
        move_hand(m, pre),
        release(m, o),
        retreat(m, (0.0, 0.0, -LIFT), "tool"),
    )
    label = f"sample {k} at ({goal.p[0]:.3f}, {goal.p[1]:.3f})"
    return Alternative(label, ops, {"placement": (round(goal.p[0], 4), round(goal.p[1], 4)), "sample": k})
