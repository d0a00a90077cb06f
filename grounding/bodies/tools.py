"""Body of ``_shear.cut``: a two-handed articulated tool.

The shear's articulation is a continuous function of its opening angle about
the pivot, given in the shear's own frame; it is discretized here at run time.
The first hand already holds one handle; the second takes the other handle
(its grasp is tagged ``cut``), both hands carry the open shear so that its
``cut`` frame meets the ribbon's ``cut`` frame, and then follow their
handle's trajectory at the same time as the blades close.
"""

from __future__ import annotations

from kb.pose import Pose

from ..ops import Alternative, Target, Waypoint, bind, follow, move_hand, plan_to, release, retreat
from .manipulation import next_grasp
from .registry import BodyContext, register

#: how far before the cut point (along the blades) the open shear starts
APPROACH = 0.10
#: Cartesian waypoints per metre of carrying motion
DENSITY = 40


def _interpolate(a: Pose, b: Pose, n: int) -> list[Pose]:
    import numpy as np
    from scipy.spatial.transform import Rotation, Slerp

    ra = Rotation.from_quat([a.q[1], a.q[2], a.q[3], a.q[0]])
    rb = Rotation.from_quat([b.q[1], b.q[2], b.q[3], b.q[0]])
    slerp = Slerp([0.0, 1.0], Rotation.concatenate([ra, rb]))
    out = []
    for t in np.linspace(0.0, 1.0, n):
        x, y, z, w = slerp([t]).as_quat()[0]
        p = (1 - t) * np.asarray(a.p) + t * np.asarray(b.p)
        out.append(Pose(tuple(p), (w, x, y, z)))
    return out


@register("shear.cut")
def cut(ctx: BodyContext, s: str, r: str, m1: str, m2: str) -> Alternative | None:
    """Take the second handle with ``m2``, carry the open shear to ``r``'s cut point, close it."""
    held = ctx.holding(m1)
    if held is not None and held[1] not in ctx.history:
        ctx.history.append(held[1])  # the handle the first hand holds is taken
    g2 = next_grasp(ctx, s, m2)
    if g2 is None:
        return None
    art = ctx.kb.get_prop(s, "articulation")
    geo = ctx.kb.get_prop(s, "geometry")
    shear_cut = ctx.kb.get_prop(s, "taskFrame", key=art.task_frame).pose
    ribbon = ctx.kb.get_prop(r, "taskFrame", key="cut")
    ribbon_cut = ctx.pose(r) * ribbon.pose
    at_cut = ribbon_cut * shear_cut.inv()
    before = at_cut * Pose((-APPROACH, 0.0, 0.0))
    start = ctx.pose(s)
    lifted = Pose((start.p[0], start.p[1], start.p[2] + 0.15), start.q)
    j = art.joint
    opened, closed = art.discretize()[0], art.discretize()[-1]
    rest = ctx.joints(s).get(j, 0.0)
    n_lift = 6
    carry = _interpolate(lifted, before, max(8, int(DENSITY * sum(
        (a - b) ** 2 for a, b in zip(lifted.p, before.p)) ** 0.5)))
    opening = [Waypoint(before, ((j, rest + (opened - rest) * k / 5),)) for k in range(6)]
    path = ([Waypoint(p, ((j, rest),)) for p in _interpolate(start, lifted, n_lift)]
            + [Waypoint(p, ((j, rest),)) for p in carry[1:]]
            + opening[1:]
            + [Waypoint(p, ((j, opened),)) for p in _interpolate(before, at_cut, 6)[1:]])
    closing = tuple(Waypoint(at_cut, ((j, v),)) for v in art.discretize())
    ops = (
        move_hand(m2, g2.approach_hand),
        plan_to(m2, Target(g2.approach_frame, ref=s, link=g2.link)),
        plan_to(m2, Target(g2.grasp_frame, ref=s, link=g2.link)),
        move_hand(m2, g2.pre_grasp),
        move_hand(m2, g2.grasp),
        bind(m2, s, g2.link),
        follow((m1, m2), s, tuple(path)),
        follow((m1, m2), s, closing),
        release(m2, s),
        move_hand(m2, g2.approach_hand),
        retreat(m2, (0.0, 0.0, -0.08), "tool"),
    )
    return Alternative(f"second handle {g2.name}", ops,
                       {"handle_grasp": g2.name, "open": opened, "closed": closed, "steps": len(closing)},
                       removes=(r,))
