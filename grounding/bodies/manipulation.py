"""Bodies of the generic ``_object`` templates: pick and place (the paper's listing)."""

from __future__ import annotations

import json
import math
from collections import Counter
from typing import Iterable

import numpy as np

from kb import ExperienceRecord
from kb.errors import PragmataError
from kb.pose import Pose
from kb.records import ORDERED_BY, ORDERED_OUTCOME
from kb.values import Footprint, SupportArea

from ..ops import Alternative, Target, bind, move_hand, plan_to, release, retreat
from ..reasons import Reason
from .registry import BodyContext, declare_setting, register
from .room import Coming, apart, hand_room, leaves_room, still_to_come

#: how far a picked object is lifted, and how far the hand backs off after placing
LIFT = 0.08
#: clearance between a placed object's bottom and the surface
PLACE_CLEARANCE = 0.002
#: how far the held object's bottom passes above the top of a neighbour of about the approach's height
APPROACH_MARGIN = 0.03
#: a neighbour counts for the approach height when its footprint comes this close to the placed one (m)
APPROACH_NEAR = 0.05
#: default gap (m) between a placed object's footprint and its neighbours' (uniform and learned spots)
PLACE_GAP = 0.01


def usable_grasps(ctx: BodyContext, obj: str, manip: str):  # noqa: ANN201 - list[Grasp]
    """The object's grasp set for this manipulator's hand, restricted to the current action."""
    grasps = ctx.kb.get_prop(obj, "graspSet", key=manip)
    return [g for g in grasps if g.usable_for(ctx.action)]


def learned_choices(ctx: BodyContext, obj: str) -> list[str]:
    """Parameter values that worked before for this template and ``obj``'s class, most recent first.

    Read from the experience graph that successful runs write (``w:experience``);
    empty when there is none or the setting ``use_experience`` is false.
    """
    if not ctx.setting("use_experience", True):
        return []
    cls = ctx.kb.world.class_of(obj)
    out: list[str] = []
    for rec in ctx.kb.world.experience(ctx.template, cls):  # most recent first
        if rec.outcome != "ok":
            continue
        try:
            values = json.loads(rec.params)
        except ValueError:
            continue
        if isinstance(values, dict):
            out.extend(v for v in values.values() if isinstance(v, str) and v not in out)
    return out


#: how experience orders alternatives: worked, not tried before, led nowhere, failed
EXPERIENCE_GROUPS = {"ok": 0, None: 1, "dead_end": 2, "failed": 3}


def experience_order(ctx: BodyContext, obj: str, manip: str, key: str,
                     names: list[str]) -> list[tuple[str, str, str]]:
    """``names`` (values of parameter ``key``, in their own rank order) ordered by experience, each with
    the reason for its place (``""`` if no experience speaks of it) and the outcome of the record that
    put it there (``ok``, ``dead_end``, ``failed``; ``""`` if none).

    The most recent record of each value for this template, ``obj``'s class and manipulator ``manip``
    decides its group: it worked (first, most recent first), never recorded (in rank order), it worked
    but nothing after it did (``dead_end``), its own operations failed (last). The reason names the
    experience node, so the trace says why an alternative came where it did.
    """
    if not ctx.setting("use_experience", True):
        return [(n, "", "") for n in names]
    cls = ctx.kb.world.class_of(obj)
    latest: dict[str, tuple[int, ExperienceRecord]] = {}
    for age, rec in enumerate(ctx.kb.world.experience(ctx.template, cls)):  # most recent first
        if manip not in rec.args:
            continue
        try:
            values = json.loads(rec.params)
        except ValueError:
            continue
        value = values.get(key) if isinstance(values, dict) else None
        if isinstance(value, str) and value not in latest:
            latest[value] = (age, rec)
    ranked = []
    for rank, n in enumerate(names):
        if n in latest:
            age, rec = latest[n]
            outcome = rec.outcome
            node = rec.node.rsplit("/", 1)[-1].rsplit("#", 1)[-1]
            how = {"ok": "worked", "dead_end": "worked, but no later step could follow",
                   "failed": f"failed at {rec.op or 'an operation'}"}.get(outcome, outcome)
            why = f"{node}: {how} (attempt {rec.attempt or '?'}, seed {rec.seed})"
            ranked.append(((EXPERIENCE_GROUPS.get(outcome, 1), age if outcome == "ok" else rank), n, why, outcome))
        else:
            ranked.append(((1, rank), n, "", ""))
    return [(n, why, outcome) for _, n, why, outcome in sorted(ranked, key=lambda t: t[0])]


def ordered(why: str, outcome: str) -> dict[str, str]:
    """An alternative's parameters that say why it came where it did: the sentence (:data:`kb.records.ORDERED_BY`)
    and, as data, the outcome of the experience record that put it there (:data:`~kb.records.ORDERED_OUTCOME`: ``ok``
    when it worked before); none when nothing ordered it."""
    return {**({ORDERED_BY: why} if why else {}), **({ORDERED_OUTCOME: outcome} if outcome else {})}


def next_grasp(ctx: BodyContext, obj: str, manip: str):  # noqa: ANN201 - Grasp | None
    """The first grasp not yet in the step's history (and record it there); see :func:`next_grasp_why`."""
    found = next_grasp_why(ctx, obj, manip)
    return None if found is None else found[0]


def next_grasp_why(ctx: BodyContext, obj: str, manip: str):  # noqa: ANN201 - tuple[Grasp, str, str] | None
    """The first grasp not yet in the step's history (and record it there), with why it comes now and the
    outcome of the experience that put it there (:func:`experience_order`).

    The grasp set's rank order, reordered by experience (:func:`experience_order`): grasps that
    worked before for this template, object class and manipulator first, those that failed last.
    """
    grasps = {g.name: g for g in usable_grasps(ctx, obj, manip)}
    if not grasps:
        ctx.why_none = no_fit_reason(ctx, obj, manip)
    for name, why, outcome in experience_order(ctx, obj, manip, "grasp", list(grasps)):
        if name in ctx.history:
            continue
        ctx.history.append(name)
        return grasps[name], why, outcome
    return None


def no_fit_reason(ctx: BodyContext, obj: str, manip: str) -> Reason | None:
    """A ``no_grasp_fits`` reason when ``obj`` offers grasps usable for this action to ``manip``'s hand
    type but none fits the hand's geometry (:func:`kb.graspsets.explain`); ``None`` otherwise (it offers
    none: not meant to be held this way)."""
    from kb.graspsets import explain

    hand = ctx.kb.hand_of(manip)
    found = explain(ctx.kb, ctx.kb.world.class_of(obj), hand)
    bad = [m for m, _ in found.misfits(ctx.action)] if found is not None else []
    if not bad:
        return None
    kind = Counter(m.kind for m in bad).most_common(1)[0][0]
    first = next(m for m in bad if m.kind == kind)
    return Reason("no_grasp_fits", arm=manip, obj=obj, value=first.value, status=kind,
                  detail=f"{first.text()} (hand type {hand!r}; {len(bad)} grasp(s) or pattern(s), none fits)")


#: how much farther back along its approach axis a pre-grasp is tried when all its IK solutions collide (m)
BACKOFFS = (0.02, 0.04)


def backoffs(grasp: Pose, approach: Pose) -> tuple[Pose, ...]:
    """The approach frame moved :data:`BACKOFFS` farther from the grasp frame along the line between them
    (same orientation): pre-grasps the robot tries when the approach frame's IK solutions all collide."""
    axis = np.subtract(approach.p, grasp.p)
    length = float(np.linalg.norm(axis))
    if length < 1e-9:
        return ()
    return tuple(Pose(tuple(np.add(approach.p, axis / length * d)), approach.q) for d in BACKOFFS)


@register("object.pick")
def pick(ctx: BodyContext, o: str, m: str, t: str) -> Alternative | None:
    """Grasp ``o`` standing on ``t`` with ``m``: next grasp of the grasp set, approach, close, lift."""
    found = next_grasp_why(ctx, o, m)
    if found is None:
        return None  # no more alternatives
    g, why, outcome = found
    ops = (
        move_hand(m, g.approach_hand),
        plan_to(m, Target(g.approach_frame, ref=o, link=g.link, backoff=backoffs(g.grasp_frame, g.approach_frame))),
        plan_to(m, Target(g.grasp_frame, ref=o, link=g.link)),
        bind(m, o, g.link),
        move_hand(m, g.pre_grasp),
        move_hand(m, g.grasp),
        retreat(m, (0.0, 0.0, LIFT)),
    )
    return Alternative(f"grasp {g.name}", ops, {"grasp": g.name, **ordered(why, outcome)})


@register("object.place")
def place(ctx: BodyContext, o: str, t: str, m: str) -> Alternative | None:
    """Put ``o`` held by ``m`` on ``t`` at a sample drawn uniformly over ``t``'s *free* surface.

    Experience first (:func:`learned_spots`): a spot of ``t`` (relative to its support frame) where
    ``o``'s class was put by ``m`` before is tried first if it is free now; draws near spots that
    failed there are drawn again (for the first half of the draws).

    A rectangular footprint turned against the support is put down square to it (its nearest quarter
    turn), so that it packs as a rectangle, not as its enclosing circle.

    The approach pose is :func:`approach_height` above the goal (the fixed lift, unless a neighbour
    near the spot is about as tall), and a spot keeps ``place_gap`` (default 1 cm) to the footprints
    of the short neighbours standing on the surface (those no taller than the lift plus
    :data:`APPROACH_MARGIN`, which the held object passes over on its way in and could push).

    The free surface is the support area, shrunk by ``o``'s footprint so that it
    stays inside, without the footprints of what already stands there (each
    grown by ``o``'s footprint): the paper's "surface of the tray and footprint
    of the small bottle". A sample is drawn by rejection (at most ``FREE_DRAWS``
    draws) from a generator of its own, the n-th uniform sample of the step's
    (:meth:`BodyContext.rng_for`), so a learned spot tried before it moves none
    of the samples; at most ``place_samples`` samples (the paper uses
    three) are drawn per call. Whether the *hand* fits is for the robot to find out.

    A draw that would leave no room for the objects the plan's later steps put on ``t``
    (:mod:`grounding.bodies.room`) is drawn again, at most :data:`ROOM_DRAWS` times; where the plan
    puts nothing more on ``t`` (each paper scene), or no spot of ``o`` leaves room, the first free
    draw is taken as without them. For the first half of its draws every other sample (the first, the third, ...)
    also keeps the hand's room
    (:func:`.room.hand_room`, the grasps' approach distance) to a neighbour that a later step of the plan
    moves (:attr:`BodyContext.later`), so that the hand can still come in to take it.

    Where the free area is one point (a spot the size of the footprint) a round footprint still gets
    ``place_samples`` samples: the same spot, the object turned about the vertical by :func:`_turn`
    (0, +45, -45 degrees), which brings the hand in from another side; any other footprint gets one.

    With the body setting ``placement: packing`` the samples are instead the free
    spots of a lattice over the free area (:func:`_lattice`, ``packing_gap``
    between footprints, default 3 cm), in packing order: for filling a surface
    with several objects (PDDLStream's ``packed``), where a uniform sample in the
    middle can leave no room for the objects still to come. When no lattice spot is
    left, uniform draws follow: "no free spot" (and the ``covers`` fact it leads to)
    is said only when no draw fits either, whatever the lattice's gap.
    """
    budget = int(ctx.setting("place_samples", 3))
    if len(ctx.history) >= budget:
        return None
    area = ctx.kb.get_prop(t, "supportArea")
    mine = ctx.kb.get_prop(o, "footprint")
    hx, hy = mine.half_extents()
    free_x, free_y = area.size[0] / 2 - hx, area.size[1] / 2 - hy
    if free_x < 0 or free_y < 0:
        ctx.history.append("too small")
        return None  # the object does not fit on this surface at all
    point = free_x < POINT and free_y < POINT
    turns = point and mine.kind == "circle"  # one spot, a round footprint: the yaw is what is left to vary
    if point and ctx.history and (not turns or len(ctx.history) >= round(360.0 / TURN_STEP)):
        return None  # the free area is one spot (a block on a block of its size): one sample is all there is,
        # or one per turn of a round object (more would repeat a turn)
    top = ctx.pose(t) * area.offset
    current = ctx.pose(o)
    yaw = current.rpy_deg()[2]
    rel = _yaw_in(top, current)
    if mine.kind != "circle" and abs(((rel + 45.0) % 90.0) - 45.0) > 1.0:
        turn = ((rel + 45.0) % 90.0) - 45.0  # put a turned box square to the support: it packs as a rectangle
        yaw, rel = yaw - turn, rel - turn
    spin = _turn(len(ctx.history)) if turns else 0.0
    yaw += spin
    me = _extent(mine, rel)
    standing = _standing_on(ctx, t, o, top, area)
    blocked = [e for _, e in standing]

    # a gap to the short neighbours (those the held object passes over on its way in, and could push)
    gapped = _grown(me, float(ctx.setting("place_gap", PLACE_GAP)))
    short = {n for n, _ in standing if _rise(ctx, n, top.p[2]) < LIFT + APPROACH_MARGIN}
    keep = [(gapped if n in short else me, e) for n, e in standing]

    # room for the hand around a neighbour that a later step of the plan moves (room.hand_room)
    again = {x for step in ctx.later for x in step.moves}
    roomy = [(_grown(me, room), e) for n, e in standing if n in again and (room := hand_room(ctx.kb, n, m)) > 0]

    def fits(x: float, y: float, room: bool = False) -> bool:
        return abs(x) <= free_x and abs(y) <= free_y and all(_apart((x, y), mine_, other) for mine_, other in keep) \
            and (not room or all(_apart((x, y), mine_, other) for mine_, other in roomy))

    uniform = ctx.setting("placement", "uniform") == "uniform"  # the lattice packs by its own order
    coming = _coming(ctx, o, t, top, [n for n, _ in standing]) if uniform else []
    placed = [(e, n in short) for n, e in standing]
    mine_short = _height(ctx, o) < LIFT + APPROACH_MARGIN
    if coming and not leaves_room(placed, [Coming(o, (me[0], 0.0, 0.0, me[3], me[4]), free_x, free_y, mine_short,
                                                  gapped[3] - me[3])] + coming):
        coming = []  # no spot of o leaves room for them (that the search finds): o draws as if none were to come

    good, bad = learned_spots(ctx, o, t, m)
    spot_xy, why, learned = None, "", False
    for (x, y), reason in good:  # a spot that worked before, relative to the support, if it is free now
        label = f"learned {x:.3f} {y:.3f}"
        if label not in ctx.history and fits(x, y):
            ctx.history.append(label)
            spot_xy, why, learned = (x, y), reason, True
            break
    tried = sum(1 for h in ctx.history if h.startswith("sample"))  # samples this step drew before (not learned)
    if spot_xy is None and not uniform:
        spots = [xy for xy in _lattice(free_x, free_y, me, float(ctx.setting("packing_gap", PACKING_GAP)))
                 if all(_apart(xy, me, other) for other in blocked)]
        spot_xy = spots[tried] if tried < len(spots) else None
    if spot_xy is None:  # uniform draws; after the lattice too: a surface is full only if no draw fits either
        rng = ctx.rng_for("sample", tried)  # the n-th sample's own draws: a learned spot before it moves none
        # every other sample keeps the hand's room (the first, third, ...): a spot that keeps it may be beyond the
        # arm's reach (the PR2's left arm at the plate on its right, seed 10), and the others are drawn as without it
        roomy_sample = tried % 2 == 0
        first, crowded = None, 0  # the first free draw; free draws that left no room for what is to come
        for draw in range(FREE_DRAWS):
            x = float(rng.uniform(-free_x, free_x))
            y = float(rng.uniform(-free_y, free_y))
            first_half = draw < FREE_DRAWS // 2
            near_bad = first_half and any(math.hypot(x - bx, y - by) < AVOID for bx, by in bad)
            if fits(x, y, room=first_half and roomy_sample) and not near_bad:
                first = first or (x, y)
                if not leaves_room(placed + [((me[0], x, y, me[3], me[4]), mine_short)], coming):
                    crowded += 1
                    if crowded < ROOM_DRAWS:
                        continue
                    why = f"no draw of {ROOM_DRAWS} left room for {', '.join(c.name for c in coming)}"
                    break  # the first free one, as without them
                spot_xy = (x, y)
                if bad:
                    why = f"drawn away from {len(bad)} spot(s) that failed before"
                if crowded:
                    why = (f"{why}; " if why else "") + \
                        f"drawn again {crowded} time(s): no room left for {', '.join(c.name for c in coming)}"
                break
        spot_xy = spot_xy or first
    if spot_xy is None:
        ctx.history.append("no free spot")
        ctx.in_the_way.extend(n for n, _ in standing if n not in ctx.in_the_way)
        return None  # what stands there covers the whole surface
    if not learned:
        ctx.history.append(f"sample {len(ctx.history) + 1}")
    k = len(ctx.history)
    spot = top * Pose((spot_xy[0], spot_xy[1], 0.0))
    goal = Pose.from_xyz_rpy((spot.p[0], spot.p[1], spot.p[2] + PLACE_CLEARANCE), (0, 0, yaw))
    lift = approach_height(_neighbour_tops(ctx, o, t, top, spot_xy, me, goal.p[2]))
    above = Pose((goal.p[0], goal.p[1], goal.p[2] + lift), goal.q)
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
    label = (f"sample {k}{' (learned)' if learned else ''} at ({goal.p[0]:.3f}, {goal.p[1]:.3f})" +
             (f" turned {spin:.0f} deg" if spin else ""))
    offset = (round(spot_xy[0], 4), round(spot_xy[1], 4))
    params = {"placement": (round(goal.p[0], 4), round(goal.p[1], 4)), "sample": k, **({"turn": spin} if spin else {}),
              **({"approach": round(lift, 4)} if lift != LIFT else {}),
              "offset": offset, **ordered(why, "ok" if learned else "")}
    # its identity is the spot on the support (not the sample's number): a learned spot is the same alternative
    # as the sample that found it, and gets the same draws of the robot
    return Alternative(label, ops, params,
                       key=f"spot {offset[0]:.4f} {offset[1]:.4f}" + (f" turn {spin:.0f}" if spin else ""))


#: the step (degrees) between the turns a round object is put down with on a spot that is one point
TURN_STEP = 45.0


def _turn(k: int) -> float:
    """The ``k``-th turn (degrees) about the vertical of a round object put on a one-point spot: the smallest
    first, alternating in sign (0, +45, -45, +90, ...): the hand tries directions near the one it carried the
    object in before those farther round (at the non-monotonic problem's spot in the opening of the walls,
    the Panda's turns of 120 degrees put its wrist into the walls)."""
    return math.copysign(TURN_STEP * ((k + 1) // 2), 1.0 if k % 2 else -1.0) if k else 0.0


#: a drawn placement closer than this (metres, in the support frame) to one that failed before is drawn again
AVOID = 0.03


def learned_spots(ctx: BodyContext, o: str, t: str, m: str
                  ) -> tuple[list[tuple[tuple[float, float], str]], list[tuple[float, float]]]:
    """Placements of ``o``'s class on ``t`` by ``m`` from experience, as offsets in ``t``'s support frame:
    those that worked (most recent first, with the reason) and those that failed or led nowhere."""
    if not ctx.setting("use_experience", True):
        return [], []
    good: list[tuple[tuple[float, float], str]] = []
    bad: list[tuple[float, float]] = []
    for rec in ctx.kb.world.experience(ctx.template, ctx.kb.world.class_of(o)):
        if t not in rec.args or m not in rec.args:
            continue
        try:
            values = json.loads(rec.params)
        except ValueError:
            continue
        off = values.get("offset") if isinstance(values, dict) else None
        if not (isinstance(off, list) and len(off) == 2):
            continue
        xy = (float(off[0]), float(off[1]))
        if rec.outcome == "ok":
            node = rec.node.rsplit("#", 1)[-1]
            good.append((xy, f"{node}: worked here (attempt {rec.attempt or '?'}, seed {rec.seed})"))
        else:
            bad.append(xy)
    return good, bad


#: free draws of one sample that leave no room for the objects still to come before the first free one is taken
ROOM_DRAWS = 50


def _height(ctx: BodyContext, name: str) -> float:
    """How tall ``name`` is (0 without a shape)."""
    geo = ctx.kb.get_prop(name, "geometry", default=None)
    return 0.0 if geo is None else float(geo.height())


def _coming(ctx: BodyContext, o: str, t: str, top: Pose, standing: list[str]) -> list[Coming]:
    """What the plan's later steps put on ``t`` with this template (:func:`.room.still_to_come`), each as it
    will be put down: square to the support (a box), with room for a hand's fingers beside it (``packing_gap``,
    the lattice's, or ``place_gap`` if wider) to short neighbours: with ``place_gap`` alone the PR2's open
    fingers hit the neighbours of the last block's spot (``packed``, seed 19)."""
    gap = max(float(ctx.setting("place_gap", PLACE_GAP)), float(ctx.setting("packing_gap", PACKING_GAP)))
    size = ctx.kb.get_prop(t, "supportArea").size
    out = []
    for name in still_to_come(ctx.later, ctx.template, o, t, standing):
        fp = ctx.kb.get_prop(name, "footprint", default=None)
        if fp is None:
            continue
        rel = _yaw_in(top, ctx.pose(name))
        rel -= 0.0 if fp.kind == "circle" else ((rel + 45.0) % 90.0) - 45.0
        hx, hy = fp.half_extents()
        if size[0] / 2 >= hx and size[1] / 2 >= hy:  # one that does not fit at all fails at its own step
            out.append(Coming(name, _extent(fp, rel), size[0] / 2 - hx, size[1] / 2 - hy,
                              _height(ctx, name) < LIFT + APPROACH_MARGIN, gap))
    return out


#: a free area narrower than this (m) both ways is a single spot: it gets one sample, not ``place_samples``
POINT = 1e-4

#: rejection draws per placement sample before the free surface counts as empty
FREE_DRAWS = 2000

#: a footprint in the support frame: ("circle", x, y, r) or ("rect", x, y, hx, hy)
Extent = tuple[str, float, float, float, float]


#: default gap (m) between neighbouring spots of the packing lattice: room for the fingers
PACKING_GAP = 0.03
#: the widest gap the lattice takes (m): a negative gap overlaps the spots (and a gap near minus a
#: footprint makes the lattice endless); a gap wider than a hand's room leaves a lattice of fewer spots
#: than the surface holds, whose "no free spot" would be a false (covers ...) fact
MAX_PACKING_GAP = 0.1

declare_setting("placement", str, "uniform", "how place draws spots: uniformly over the free area, or the free "
                "spots of a lattice in packing order (for filling a surface)", choices=("uniform", "packing"))
declare_setting("packing_gap", float, PACKING_GAP, "gap (m) between neighbouring spots of the packing lattice",
                low=0.0, high=MAX_PACKING_GAP, what=f"a number of metres from 0 to {MAX_PACKING_GAP:g}")
declare_setting("place_gap", float, PLACE_GAP, "gap (m) a placement keeps to the footprints of its neighbours",
                low=0.0, high=MAX_PACKING_GAP, what=f"a number of metres from 0 to {MAX_PACKING_GAP:g}")
declare_setting("use_experience", bool, True, "try grasps and spots that worked before first, avoid those that failed")


def _lattice(free_x: float, free_y: float, me: Extent, gap: float) -> list[tuple[float, float]]:
    """Spots for ``me`` on a lattice over the free area, in packing order.

    The spots are as many as fit with ``gap`` between neighbouring footprints,
    spread over the whole free area, and come row by row from the far corner
    (largest x, then largest y of the support frame): each placement then
    takes one spot of a lattice whose spots do not overlap, so whatever is
    placed first leaves the others free for the objects still to come.
    """
    ax, ay = (me[3], me[4]) if me[0] == "rect" else (me[3], me[3])

    def axis(free: float, half: float) -> list[float]:
        n = int(2 * free / (2 * half + gap) + 1e-9) + 1
        return [0.0] if n == 1 else [free - i * 2 * free / (n - 1) for i in range(n)]

    return [(x, y) for x in axis(free_x, ax) for y in axis(free_y, ay)]


def approach_height(tops: Iterable[float], *, lift: float = LIFT, margin: float = APPROACH_MARGIN) -> float:
    """How high above its goal (m) the held object's bottom is at the place approach.

    ``lift`` unless a neighbour's top (``tops``: heights above the goal's bottom) is within ``margin``
    of that height: the path to the approach would then carry the object over the neighbour's top
    with almost no clearance (planning holds it rigidly on its path; the physics lags and sags),
    so the approach rises to that top plus ``margin``, and again for the next neighbour it then
    comes near. A neighbour taller than the approach by ``margin`` or more stands beside the
    descent, not under the path to it, and leaves the height as it is.
    """
    h = lift
    for t in sorted(tops):
        if h - margin < t < h + margin:
            h = t + margin
    return h


def _neighbour_tops(ctx: BodyContext, o: str, t: str, top: Pose, spot: tuple[float, float], me: Extent,
                    bottom: float) -> list[float]:
    """Heights above ``bottom`` (world z) of the tops of the objects whose footprints come within
    :data:`APPROACH_NEAR` of ``me`` put at ``spot`` (in ``t``'s support frame), ``t`` and ``o`` aside."""
    near = _grown(me, APPROACH_NEAR)
    out = []
    for name in ctx.kb.world.instances():
        if name in (t, o):
            continue
        fp = ctx.kb.get_prop(name, "footprint", default=None)
        try:
            pose = ctx.pose(name)
        except PragmataError:
            continue  # not in the simulation
        rise = _rise(ctx, name, bottom)
        if fp is None or rise <= 0:
            continue
        local = top.inv() * pose
        if not _apart(spot, near, _extent(fp, _yaw_in(top, pose), local.p[0], local.p[1])):
            out.append(rise)
    return out


def _rise(ctx: BodyContext, name: str, z: float) -> float:
    """How far the top of ``name`` (upright, as it stands in the simulation) is above height ``z``;
    0 for an object without a shape."""
    geo = ctx.kb.get_prop(name, "geometry", default=None)
    return 0.0 if geo is None else ctx.pose(name).p[2] + geo.height() - z


def _grown(e: Extent, by: float) -> Extent:
    """``e`` grown by ``by`` on every side (a rectangle stays one: the grown corners are square)."""
    return (e[0], e[1], e[2], e[3] + by, e[4] + by)


def _yaw_in(top: Pose, pose: Pose) -> float:
    """Yaw (degrees) of ``pose`` in the frame of ``top``."""
    return (top.inv() * pose).rpy_deg()[2]


def _extent(fp: Footprint, yaw: float, x: float = 0.0, y: float = 0.0) -> Extent:
    """A footprint at ``(x, y)``: a circle, an axis-aligned rectangle, or (turned) its enclosing circle."""
    if fp.kind == "circle":
        return ("circle", x, y, fp.radius, fp.radius)
    hx, hy = fp.half_extents()
    quarter = abs(((yaw + 45.0) % 90.0) - 45.0)
    if quarter > 1.0:
        r = math.hypot(hx, hy)
        return ("circle", x, y, r, r)
    if abs(((yaw % 180.0) - 90.0)) < 1.0:  # turned by 90 degrees
        hx, hy = hy, hx
    return ("rect", x, y, hx, hy)


def _apart(xy: tuple[float, float], me: Extent, other: Extent) -> bool:
    """Whether ``me`` put at ``xy`` and ``other`` do not overlap (:func:`.room.apart` for one spot)."""
    return bool(apart(np.array([xy[0]]), np.array([xy[1]]), me, other)[0])


def _standing_on(ctx: BodyContext, t: str, o: str, top: Pose, area: SupportArea) -> list[tuple[str, Extent]]:
    """The objects standing on ``t``'s support area now, with their footprints in its support frame."""
    out = []
    for name in ctx.kb.world.instances():
        if name in (t, o):
            continue
        try:
            pose = ctx.pose(name)
        except PragmataError:
            continue  # not in the simulation (a manipulator, a content)
        local = top.inv() * pose
        if abs(local.p[0]) > area.size[0] / 2 or abs(local.p[1]) > area.size[1] / 2 or not -0.01 <= local.p[2] <= 0.02:
            continue
        fp = ctx.kb.get_prop(name, "footprint", default=None)
        if fp is not None:
            out.append((name, _extent(fp, _yaw_in(top, pose), local.p[0], local.p[1])))
    return out
