"""Body of ``_shear.cut``: a two-handed articulated tool.

The shear's articulation is a continuous function of its opening angle about
the pivot, given in the shear's own ``cut`` task frame (``pc:articulation``);
it is discretized here at run time. The blades close *symmetrically*: while
the joint goes from ``open`` to ``closed`` the whole shear turns about the
pivot axis by minus half the change, so the bisector of the blades — on which
the ``cut`` frame lies — stays put in the world and both handles move, each
hand along its own handle's arc.

The process model:

1. the first hand (it holds one handle since ``pick``) carries the closed
   shear to a pose ``APPROACH`` behind the cut: the shear's ``cut`` frame on
   the ribbon's ``cut`` frame, moved back along its x (the direction the
   shear advances);
2. the second hand takes the other handle with a grasp tagged ``cut`` (a
   tagged grasp serves only the action its tag names);
3. both hands open the blades (``follow`` with two manipulators), advance
   onto the ribbon, and close the blades;
4. the second hand lets go; the first keeps the shear (the header leaves
   ``(bound ?s ?m1)`` true).

Alternatives: every ``cut``-usable grasp of another handle, each with the cut
frame as the ribbon gives it and turned half a turn about the advancing
direction (a cut is the same cut either way up; which way suits the hands
depends on which hand holds which handle).
"""

from __future__ import annotations

import math

from kb.pose import Pose, quat_from_axis_angle

from ..ops import Alternative, Target, Waypoint, bind, follow, move_hand, plan_to, release
from .manipulation import usable_grasps
from .registry import BodyContext, register

#: how far behind the cut (along the cut frame's x) the shear is opened
APPROACH = 0.10
#: Cartesian step of the advance onto the ribbon (metres)
STEP = 0.01
#: turns of the cut frame about its x tried, in degrees
FLIPS = (0.0, 180.0)


def _turn(axis: tuple[float, float, float], angle: float) -> Pose:
    return Pose((0.0, 0.0, 0.0), quat_from_axis_angle(axis, angle))


@register("shear.cut")
def cut(ctx: BodyContext, s: str, r: str, m1: str, m2: str) -> Alternative | None:
    """Take another handle of ``s`` with ``m2``, open the blades, advance onto ``r``'s cut frame, close."""
    held = ctx.holding(m1)
    first = held[1] if held is not None and held[0] == s else ""
    options = [(g, flip) for g in usable_grasps(ctx, s, m2) if g.name != first for flip in FLIPS]
    todo = [(g, flip) for g, flip in options if f"{g.name} turned {flip:g}" not in ctx.history]
    if not todo:
        return None
    g2, flip = todo[0]
    ctx.history.append(f"{g2.name} turned {flip:g}")

    art = ctx.kb.get_prop(s, "articulation")
    geo = ctx.kb.get_prop(s, "geometry")
    joint = next(j for j in geo.joints if j.name == art.joint)
    cut_frame = ctx.kb.get_prop(s, "taskFrame", key=art.task_frame)
    shear_cut = geo.link_pose(cut_frame.link, {}) * cut_frame.pose  # in the shear's frame
    ribbon_cut = ctx.pose(r) * ctx.kb.get_prop(r, "taskFrame", key="cut").pose
    target = ribbon_cut * _turn((1.0, 0.0, 0.0), math.radians(flip))
    pivot = geo.link_pose(joint.parent, {}) * joint.origin  # the joint frame in the shear's frame

    def shear_at(frame: Pose, value: float) -> Pose:
        """The shear's pose with its cut frame at ``frame`` when open, turned for joint ``value``."""
        opened = frame * shear_cut.inv()
        return opened * pivot * _turn(joint.axis, -(value - art.open) / 2.0) * pivot.inv()

    back = target * Pose((-APPROACH, 0.0, 0.0))
    rest = ctx.joints(s).get(joint.name, joint.rest)
    n_open = max(2, art.steps // 2)
    opening = tuple(Waypoint(shear_at(back, v), ((joint.name, v),))
                    for v in (rest + (art.open - rest) * k / n_open for k in range(1, n_open + 1)))
    n_adv = max(2, int(math.ceil(APPROACH / STEP)))
    advance = tuple(Waypoint(shear_at(back * Pose((APPROACH * k / n_adv, 0.0, 0.0)), art.open),
                             ((joint.name, art.open),)) for k in range(1, n_adv + 1))
    closing = tuple(Waypoint(shear_at(target, v), ((joint.name, v),)) for v in art.discretize()[1:])
    ops = (
        plan_to(m1, Target(shear_at(back, rest), moving=s)),
        move_hand(m2, g2.approach_hand),
        plan_to(m2, Target(g2.approach_frame, ref=s, link=g2.link)),
        plan_to(m2, Target(g2.grasp_frame, ref=s, link=g2.link)),
        move_hand(m2, g2.pre_grasp),
        move_hand(m2, g2.grasp),
        bind(m2, s, g2.link),
        follow((m1, m2), s, opening),
        follow((m1, m2), s, advance),
        follow((m1, m2), s, closing),
        move_hand(m2, g2.approach_hand),
        release(m2, s),
        plan_to(m2, Target(g2.approach_frame, ref=s, link=g2.link)),
    )
    return Alternative(f"second handle {g2.name}, cut frame turned {flip:g}", ops,
                       {"handle_grasp": g2.name, "turn": flip, "open": art.open, "closed": art.closed,
                        "steps": len(closing) + 1},
                       removes=(r,))
