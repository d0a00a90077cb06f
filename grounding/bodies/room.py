"""Whether a placement leaves room on its surface for the objects the plan puts there after it.

The place body draws spots uniformly over a surface's free area. With several
objects for one surface (PDDLStream's ``packed``: five blocks onto a plate that
barely holds them) a spot drawn in the middle can leave no room for the last
ones; grounding then finds "no free spot" only at the last placement and
backtracks through every pick and place in between. :func:`leaves_room` looks
ahead instead: it packs the objects still to come into what the drawn spot
leaves free, on a grid of candidate spots (:data:`GRID`), greedily from each
corner of the free area in turn. A packing it finds is a proof that there is
room for the footprints (not that an arm reaches them); one it does not find
may still exist, so the caller prefers a spot that leaves room and falls back
to the first free one.

Extents are the place body's footprints in a support frame:
``("circle", x, y, r, r)`` or ``("rect", x, y, hx, hy)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Sequence

import numpy as np

from kb import KnowledgeBase

from .registry import LaterStep

#: spacing (m) of the grid of candidate spots the packing tries for each object still to come
GRID = 0.005

#: ("circle", x, y, r, r) or ("rect", x, y, hx, hy), as the place body writes them
Extent = tuple[str, float, float, float, float]


@dataclass(frozen=True)
class Coming:
    """An object the plan puts on the surface later (``name``): its footprint at the origin (``x = y = 0``), how far its
    centre may go from the surface's centre (``free_x``, ``free_y``), whether it is short (a neighbour keeps
    ``gap`` to it), and the gap it keeps itself to short neighbours."""

    name: str
    extent: Extent
    free_x: float
    free_y: float
    short: bool
    gap: float


def apart(xs: np.ndarray, ys: np.ndarray, me: Extent, other: Extent) -> np.ndarray:
    """Per spot ``(xs[k], ys[k])``: whether ``me`` put there and ``other`` do not overlap (one rule for the
    place body's single draws and the room search's grid)."""
    kind, _, _, ax, ay = me
    okind, ox, oy, bx, by = other
    dx, dy = np.abs(xs - ox), np.abs(ys - oy)
    if kind == "rect" and okind == "rect":
        return (dx >= ax + bx) | (dy >= ay + by)
    if kind == "circle" and okind == "circle":
        return np.hypot(dx, dy) >= ax + bx
    r, (hx, hy) = (ax, (bx, by)) if kind == "circle" else (bx, (ax, ay))
    return np.hypot(np.maximum(dx - hx, 0.0), np.maximum(dy - hy, 0.0)) >= r


@lru_cache(maxsize=16)
def _grid(free_x: float, free_y: float) -> tuple[np.ndarray, np.ndarray]:
    """Candidate centres over ``[-free_x, free_x] x [-free_y, free_y]``, the edges included (shared: read only)."""
    gx = np.linspace(-free_x, free_x, int(np.ceil(2 * free_x / GRID)) + 1) if free_x > 0 else np.zeros(1)
    gy = np.linspace(-free_y, free_y, int(np.ceil(2 * free_y / GRID)) + 1) if free_y > 0 else np.zeros(1)
    xs, ys = (a.ravel() for a in np.meshgrid(gx, gy, indexing="ij"))
    xs.flags.writeable = ys.flags.writeable = False
    return xs, ys


def _grown(e: Extent, by: float) -> Extent:
    return (e[0], e[1], e[2], e[3] + by, e[4] + by)


#: the most packings :func:`leaves_room` tries (spots tried for one object each) before it gives up
NODES = 200

#: the directions a packing pushes each object to: a corner of the free area, along one side first
CORNERS = tuple((sx, sy, major) for sx in (1, -1) for sy in (1, -1) for major in (0, 1))


def _spots(placed: Sequence[tuple[Extent, bool]], c: Coming) -> list[tuple[float, float]]:
    """Where ``c`` may go beside ``placed``: of its free grid spots, the one farthest into each corner
    along each side (:data:`CORNERS`), without repeats."""
    xs, ys = _grid(c.free_x, c.free_y)
    ok = np.ones(xs.shape, dtype=bool)
    for e, short in placed:
        ok &= apart(xs, ys, _grown(c.extent, c.gap) if short else c.extent, e)
    fx, fy = xs[ok], ys[ok]
    out: list[tuple[float, float]] = []
    if fx.size:
        for sx, sy, major in CORNERS:
            key = sx * fx * 1e3 + sy * fy if major == 0 else sx * fx + sy * fy * 1e3  # one side, then along it
            k = int(np.argmax(key))
            xy = (float(fx[k]), float(fy[k]))
            if xy not in out:
                out.append(xy)
    return out


def leaves_room(placed: Sequence[tuple[Extent, bool]], coming: Sequence[Coming]) -> bool:
    """Whether the objects ``coming`` (in the plan's order) fit beside ``placed`` (the footprints on the
    surface, the drawn spot's among them, each with whether it is short): a search that pushes each object
    in turn into a corner of what is left (:func:`_spots`), depth first, trying at most :data:`NODES`
    spots. ``True`` when nothing is to come."""
    budget = [NODES]

    def pack(placed: list[tuple[Extent, bool]], j: int) -> bool:
        if j == len(coming):
            return True
        c = coming[j]
        for x, y in _spots(placed, c):
            if budget[0] <= 0:
                return False
            budget[0] -= 1
            if pack(placed + [((c.extent[0], x, y, c.extent[3], c.extent[4]), c.short)], j + 1):
                return True
        return False

    return pack(list(placed), 0)


def still_to_come(later: Sequence[LaterStep], template: str, obj: str, support: str,
                  standing: Sequence[str]) -> list[str]:
    """The objects that the plan's later steps (``later``) put on ``support`` with
    ``template`` (whose arguments are object, support, ...), in plan order, ``obj`` and those ``standing``
    there already aside."""
    out: list[str] = []
    for name, args, _ in later:
        if name == template and len(args) > 1 and args[1] == support and args[0] != obj \
                and args[0] not in standing and args[0] not in out:
            out.append(args[0])
    return out


def hand_room(kb: KnowledgeBase, name: str, manipulator: str) -> float:
    """How much room (m) beyond its footprint ``name`` needs for ``manipulator``'s hand to come in: the farthest
    its grasps' approach frames stand from their grasp frames across the surface (0 if it has no grasps for it).

    A placement keeps this room to a neighbour that a later step of the plan moves (on every other sample, for
    the first half of its draws): put right beside it, it would stand where the hand comes in from its pre-grasp, and the neighbour
    could be left with no grasp the robot reaches (at the non-monotonic problem's plate, the target put in front
    of the blocker on the robot's side, where the walls and the arm's reach leave it its only grasps).
    """
    grasps = kb.get_prop(name, "graspSet", key=manipulator, default=None) or ()
    return max((math.hypot(g.approach_frame.p[0] - g.grasp_frame.p[0], g.approach_frame.p[1] - g.grasp_frame.p[1])
                for g in grasps), default=0.0)
