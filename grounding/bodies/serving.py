"""Bodies of the two ``serve`` templates: polymorphism in the process model.

``_squeeze_bottle.serve`` holds the bottle upside down above the goal
container and squeezes; ``_dispenser.serve`` brings the goal container held by
the first hand under the nozzle and presses the pump with the second hand's
``serve``-tagged grasp. Same effect, different procedures.
"""

from __future__ import annotations

import math

import numpy as np

from kb.errors import GroundingError
from kb.pose import Pose

from ..ops import Alternative, Target, Waypoint, bind, follow, move_hand, plan_to, release, squeeze
from .knock import substitution_params
from .manipulation import next_grasp
from .registry import BodyContext, register

#: squeeze force on top of the holding force (N)
SQUEEZE_FORCE = 40.0
#: gap between the dispenser's outlet and the goal container's fill point
DISPENSE_CLEARANCE = 0.03
#: how far out from under the outlet the goal container starts its horizontal slide in
SLIDE_IN = 0.07
#: waypoints of each half (down, up) of the pump stroke
PRESS_STEPS = 5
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
    """``m1`` holds ``g`` under ``s``'s outlet; ``m2`` presses the pump with the serve-tagged grasp.

    The goal container keeps its heading and stays upright; its ``fill`` frame
    goes ``DISPENSE_CLEARANCE`` under the dispenser's ``outlet`` frame. It
    comes in horizontally from ``SLIDE_IN`` farther out, away from the
    dispenser's body (the direction from the dispenser's frame to its outlet).
    The pump's joint is the one moving the grasp's link; the hand presses it
    by the stroke the physical class stores (``pc:pumpStroke``) and lets it
    come back up, following the link as the joint moves.
    """
    pump = next_grasp(ctx, s, m2)
    if pump is None:
        return None
    outlet = _world_frame(ctx, s, "outlet")
    fill_local = ctx.kb.get_prop(g, "taskFrame", key="fill").pose
    held = ctx.pose(g)
    fill_world = Pose((outlet.p[0], outlet.p[1], outlet.p[2] - DISPENSE_CLEARANCE), held.q)
    under = fill_world * fill_local.inv()
    base = ctx.pose(s)
    out = np.array([outlet.p[0] - base.p[0], outlet.p[1] - base.p[1]])
    norm = float(np.linalg.norm(out))
    if norm < 1e-6:
        raise GroundingError(f"{s}: its outlet is straight above its frame; there is no side to bring "
                             f"{g} in from")
    dx, dy = out / norm * SLIDE_IN
    before = Pose((under.p[0] + dx, under.p[1] + dy, under.p[2]), under.q)
    stroke = float(ctx.kb.get_prop(s, "pumpStroke"))
    geo = ctx.kb.get_prop(s, "geometry")
    joint = next((j for j in geo.joints if j.child == pump.link), None)
    if joint is None:
        raise GroundingError(f"{s}: no joint moves the link {pump.link!r} of its grasp {pump.name!r}")
    rest = ctx.joints(s).get(joint.name, joint.rest)
    down = tuple(Waypoint(base, ((joint.name, rest + stroke * k / PRESS_STEPS),)) for k in range(1, PRESS_STEPS + 1))
    up = tuple(Waypoint(base, ((joint.name, rest + stroke * k / PRESS_STEPS),)) for k in range(PRESS_STEPS - 1, -1, -1))
    ops = (
        plan_to(m1, Target(before, moving=g)),
        plan_to(m1, Target(under, moving=g)),
        move_hand(m2, pump.approach_hand),
        plan_to(m2, Target(pump.approach_frame, ref=s, link=pump.link)),
        plan_to(m2, Target(pump.grasp_frame, ref=s, link=pump.link)),
        move_hand(m2, pump.pre_grasp),
        move_hand(m2, pump.grasp),
        bind(m2, s, pump.link),
        follow((m2,), s, down),
        follow((m2,), s, up),
        release(m2, s),
        move_hand(m2, pump.approach_hand),
        plan_to(m2, Target(pump.approach_frame, ref=s, link=pump.link)),
    )
    yaw = round(math.degrees(2 * math.atan2(held.q[3], held.q[0])), 1)
    return Alternative(f"pump grasp {pump.name}", ops, {"pump_grasp": pump.name, "stroke": stroke, "bowl_yaw": yaw,
                                                        **substitution_params(ctx, g, "?g")})
