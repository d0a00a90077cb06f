"""Bodies of the two ``serve`` templates: polymorphism in the process model.

``_squeeze_bottle.serve`` holds the bottle upside down above the goal
container and squeezes; ``_dispenser.serve`` brings the goal container held by
the first hand under the nozzle and presses the pump with the second hand's
``serve``-tagged grasp. Same effect, different procedures.
"""

from __future__ import annotations

import math

from kb.pose import Pose

from ..ops import Alternative, Target, Waypoint, bind, follow, move_hand, plan_to, release, retreat, squeeze
from .manipulation import next_grasp
from .registry import BodyContext, register

#: squeeze force on top of the holding force (N)
SQUEEZE_FORCE = 40.0
#: gap between the dispenser's outlet and the goal container's fill point
DISPENSE_CLEARANCE = 0.03
#: tilt angles (degrees about the vertical) tried for holding a squeeze bottle over a bowl
SERVE_YAWS = (0.0, 90.0, -90.0, 180.0)


def _world_frame(ctx: BodyContext, obj: str, name: str) -> Pose:
    frame = ctx.kb.get_prop(obj, "taskFrame", key=name)
    geo = ctx.kb.get_prop(obj, "geometry")
    return ctx.pose(obj) * geo.link_pose(frame.link, ctx.joints(obj)) * frame.pose


@register("squeeze_bottle.serve")
def serve_squeeze(ctx: BodyContext, s: str, g: str, l: str, m: str) -> Alternative | None:  # noqa: E741
    """Hold ``s`` upside down with its outlet above ``g``'s fill point, then squeeze."""
    tried = len(ctx.history)
    if tried >= len(SERVE_YAWS):
        return None
    yaw = SERVE_YAWS[tried]
    ctx.history.append(f"yaw {yaw:g}")
    fill = _world_frame(ctx, g, "fill")
    height = float(ctx.kb.get_prop(s, "servingHeight", default=0.06))
    g_height = ctx.kb.get_prop(g, "geometry").height()
    fill_local = ctx.kb.get_prop(g, "taskFrame", key="fill").pose
    # the outlet hangs above the container's rim by the serving height
    z = fill.p[2] + max(0.0, g_height - fill_local.p[2]) + height
    outlet_target = Pose.from_xyz_rpy((fill.p[0], fill.p[1], z), (180.0, 0.0, yaw))
    outlet_local = ctx.kb.get_prop(s, "taskFrame", key="outlet").pose
    bottle_target = outlet_target * outlet_local.inv()
    upright = ctx.pose(s)
    lifted = Pose((upright.p[0], upright.p[1], max(bottle_target.p[2], upright.p[2] + 0.10)), upright.q)
    ops = (
        plan_to(m, Target(lifted, moving=s)),
        plan_to(m, Target(bottle_target, moving=s)),
        squeeze(m, SQUEEZE_FORCE),
        squeeze(m, 0.0),
        plan_to(m, Target(lifted, moving=s)),
    )
    return Alternative(f"serving pose yaw {yaw:g}", ops, {"yaw": yaw})


@register("dispenser.serve")
def serve_dispenser(ctx: BodyContext, s: str, g: str, l: str, m1: str, m2: str) -> Alternative | None:  # noqa: E741
    """``m1`` holds ``g`` under ``s``'s outlet; ``m2`` presses the pump with the serve-tagged grasp."""
    pump = next_grasp(ctx, s, m2)
    if pump is None:
        return None
    outlet = _world_frame(ctx, s, "outlet")
    fill_local = ctx.kb.get_prop(g, "taskFrame", key="fill").pose
    held = ctx.pose(g)
    # keep the container upright with its current heading; its fill point just under the outlet
    fill_world = Pose((outlet.p[0], outlet.p[1], outlet.p[2] - DISPENSE_CLEARANCE), held.q)
    under = fill_world * fill_local.inv()
    below = Pose((under.p[0] - 0.12, under.p[1], under.p[2]), under.q)
    stroke = float(ctx.kb.get_prop(s, "pumpStroke"))
    geo = ctx.kb.get_prop(s, "geometry")
    joint = next(j for j in geo.joints if j.child == pump.link)
    base = ctx.pose(s)
    rest = ctx.joints(s).get(joint.name, joint.rest)
    press = tuple(Waypoint(base, ((joint.name, rest + stroke * f),)) for f in (0.0, 0.5, 1.0, 0.5, 0.0))
    ops = (
        plan_to(m1, Target(below, moving=g)),
        plan_to(m1, Target(under, moving=g)),
        move_hand(m2, pump.approach_hand),
        plan_to(m2, Target(pump.approach_frame, ref=s, link=pump.link)),
        plan_to(m2, Target(pump.grasp_frame, ref=s, link=pump.link)),
        move_hand(m2, pump.pre_grasp),
        move_hand(m2, pump.grasp),
        bind(m2, s, pump.link),
        follow((m2,), s, press),
        release(m2, s),
        move_hand(m2, pump.approach_hand),
        retreat(m2, (0.0, 0.0, 0.10)),
    )
    return Alternative(f"pump grasp {pump.name}", ops, {"pump_grasp": pump.name, "stroke": stroke,
                                                        "bowl_yaw": round(math.degrees(2 * math.atan2(held.q[3], held.q[0])), 1)})
