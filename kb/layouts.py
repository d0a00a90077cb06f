"""Layouts drawn from a seed: the peer's (PDDLStream's) ``packed`` and ``blocked`` on a table (or two, metres apart).

A scene file names a layout instead of (or besides) listing its objects::

    layout:
      draw: peer_packed                          # a name of LAYOUTS
      table: {justin: "0.70 0 0", panda: "0.55 -0.15 0"}   # where the table stands, per robot
      robot: {pr2_mobile: "2.5 0 0"}             # optional: where the robot starts, per robot

The layout puts the table where the scene says for the robot that runs it
(a fixed base stands where it reaches the table; a mobile one starts where
``robot`` says, as the peer's PR2 does, and drives to the table) and draws
everything on it with the peer's geometry and rules (``docs/tamp.md``,
"Drawn layouts"). Drawing is deterministic: one ``numpy.random.Generator``
seeded from the run's seed, at most :data:`MAX_DRAWS` draws per object, never
a clock; when an object finds no spot within them the layout is refused with
a :class:`LayoutError`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from .errors import SceneError
from .pose import Pose

__all__ = ["LAYOUTS", "MAX_DRAWS", "Drawn", "LayoutError", "draw", "peer_blocked", "peer_blocked_apart", "peer_packed",
           "rect_distance"]

#: draws of a pose per object before the layout is refused
MAX_DRAWS = 1000

#: PDDLStream's table top (x toward the far side, y along it) and height, in metres (``p:tamp_table``)
TABLE = (0.6, 1.2, 0.73)
#: ``packed``: the plate's side, the blocks' side, how many, and their least distance to each other and the plate
PLATE, BLOCK, BLOCKS, MIN_DISTANCE = 0.27, 0.07, 5, 0.05
#: ``blocked``: the plate's and the target's centres across the table (y), and the blocker's distance in front
BLOCKED_PLATE_Y, BLOCKED_TARGET_Y, BLOCKER_AHEAD = -0.3, 0.3, 0.15
#: ``blocked`` for a mobile robot: the second table's centre from the first's (x; PDDLStream's tables at x = +-4.5 m),
#: and the least distance of a spare target to the other spares (PDDLStream's ``sample_placements`` default)
TABLES_APART, SPARE_DISTANCE = -9.0, 0.01
#: the stream of the layout's generator beside the run's seed (the run's samplers use others)
STREAM = 0x1A


class LayoutError(SceneError):
    """No layout within the draws: ``layout`` and ``obj`` say which object found no spot after ``draws``."""

    def __init__(self, message: str, *, layout: str, obj: str, draws: int, seed: int,
                 path: str | Path | None = None, line: int | None = None) -> None:
        super().__init__(message, path=path, line=line)
        self.kind = "no_layout"
        self.layout = layout
        self.obj = obj
        self.draws = draws
        self.seed = seed


@dataclass(frozen=True)
class Drawn:
    """One object of a drawn layout: its class, what it stands on, its world pose."""

    name: str
    cls: str
    on: str | None
    pose: Pose


def _corners(x: float, y: float, yaw: float, hx: float, hy: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    local = np.array([(hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy)])
    return local @ np.array([[c, s], [-s, c]]) + (x, y)


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    t = float(np.clip(np.dot(p - a, ab) / np.dot(ab, ab), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * ab)))


def _overlap(pa: np.ndarray, pb: np.ndarray) -> bool:
    """Separating-axis test of two convex polygons (corners in order)."""
    for poly in (pa, pb):
        for i in range(len(poly)):
            edge = poly[(i + 1) % len(poly)] - poly[i]
            axis = np.array((-edge[1], edge[0]))
            a, b = pa @ axis, pb @ axis
            if a.max() < b.min() or b.max() < a.min():
                return False
    return True


def rect_distance(a: tuple[float, float, float, float, float], b: tuple[float, float, float, float, float]) -> float:
    """Distance in the plane between two rectangles ``(x, y, yaw_rad, half_x, half_y)``; 0 if they overlap.

    Written here (16 lines of numpy) rather than with FCL (:mod:`kb.collide`, which imports mplib): the
    bodies stand upright on one surface, so their distance is that of their footprints.
    """
    centres = math.hypot(a[0] - b[0], a[1] - b[1])
    if centres <= min(a[3:]) + min(b[3:]):  # the inscribed circles overlap
        return 0.0
    pa, pb = _corners(*a), _corners(*b)
    if _overlap(pa, pb):
        return 0.0
    return min(min(_segment_distance(p, q[i], q[(i + 1) % 4]) for p in ps for i in range(4))
               for ps, q in ((pa, pb), (pb, pa)))


def _apart(a: tuple[float, float, float, float, float], b: tuple[float, float, float, float, float],
           least: float = MIN_DISTANCE) -> bool:
    """At least ``least`` between two rectangles (their enclosing circles decide most pairs)."""
    if math.hypot(a[0] - b[0], a[1] - b[1]) >= math.hypot(*a[3:]) + math.hypot(*b[3:]) + least:
        return True
    return rect_distance(a, b) >= least


def _on_table(table: Pose, x: float, y: float, yaw_deg: float = 0.0) -> Pose:
    """A pose on the table's top at ``(x, y)`` in the table's frame, turned by ``yaw_deg``."""
    return table * Pose.from_xyz_rpy((x, y, TABLE[2]), (0.0, 0.0, yaw_deg))


def _spot(rng: np.random.Generator, half: float) -> tuple[float, float, float, float, float]:
    """A square footprint of half side ``half`` on the table top: a yaw uniform over the full turn, then a
    position uniform over the spots where the turned footprint stays on the top (``(x, y, yaw, half, half)``)."""
    yaw = float(rng.uniform(0.0, 2 * np.pi))
    reach = half * (abs(np.cos(yaw)) + abs(np.sin(yaw)))  # half the turned footprint's box
    x = float(rng.uniform(-TABLE[0] / 2 + reach, TABLE[0] / 2 - reach))
    y = float(rng.uniform(-TABLE[1] / 2 + reach, TABLE[1] / 2 - reach))
    return (x, y, yaw, half, half)


def _scatter(rng: np.random.Generator, names: list[str], cls: str, on: str, top: Pose,
             taken: list[tuple[float, float, float, float, float]], least: float, after: Callable[[int], str], *,
             layout: str, seed: int) -> list[Drawn]:
    """Each of ``names`` in turn (blocks of :data:`BLOCK`) at a spot of the table at ``top`` (:func:`_spot`) at
    least ``least`` from every footprint in ``taken``, which it extends; at most :data:`MAX_DRAWS` draws each.

    :param after: what the ``k`` footprints drawn before are, for the error (``the 2 spare(s) before it``).
    """
    out = []
    for k, name in enumerate(names):
        for _ in range(MAX_DRAWS):
            me = _spot(rng, BLOCK / 2)
            if all(_apart(me, other, least) for other in taken):
                taken.append(me)
                out.append(Drawn(name, cls, on, _on_table(top, me[0], me[1], float(np.degrees(me[2])))))
                break
        else:
            raise LayoutError(f"layout {layout}, seed {seed}: no spot for {name} at least {least:g} m from "
                              f"{after(k)} after {MAX_DRAWS} draws", layout=layout, obj=name, draws=MAX_DRAWS,
                              seed=seed)
    return out


def peer_packed(rng: np.random.Generator, table: Pose, *, seed: int = 0, blocks: int = BLOCKS) -> list[Drawn]:
    """PDDLStream's ``packed``: the plate at the table's centre, ``blocks`` (five) blocks at random poses and yaw.

    Each block in turn: a yaw uniform over the full turn, then a position uniform over the spots where
    its turned footprint stays on the table, until it stands at least :data:`MIN_DISTANCE` from the
    plate and from every block drawn before (PDDLStream's ``sample_placements``), at most
    :data:`MAX_DRAWS` draws.
    """
    out = [Drawn("counter", "tamp_table", None, table), Drawn("plate", "plate", "counter", _on_table(table, 0.0, 0.0))]
    taken = [(0.0, 0.0, 0.0, PLATE / 2, PLATE / 2)]
    out += _scatter(rng, [f"b{i}" for i in range(1, blocks + 1)], "tamp_block", "counter", table, taken, MIN_DISTANCE,
                    lambda k: f"the plate and the {k} block(s) before it", layout="peer_packed", seed=seed)
    return out


def peer_blocked(rng: np.random.Generator, table: Pose, *, seed: int = 0) -> list[Drawn]:
    """PDDLStream's ``blocked`` without spare targets: fixed geometry, nothing drawn.

    The 0.6 m plate on the table's near half across (``y`` - 0.3 m), the target at ``y`` + 0.3 m in a U
    of walls open towards the robot (``p:peer_u_walls``), a blocker of the target's size 0.15 m in
    front of it. ``rng`` is not used: the peer draws only its spare targets, which this layout has not.
    """
    return [
        Drawn("counter", "tamp_table", None, table),
        Drawn("wide_plate", "wide_plate", "counter", _on_table(table, 0.0, BLOCKED_PLATE_Y)),
        Drawn("walls", "peer_u_walls", "counter", _on_table(table, 0.0, BLOCKED_TARGET_Y)),
        Drawn("target", "tall_block", "counter", _on_table(table, 0.0, BLOCKED_TARGET_Y)),
        Drawn("blocker", "tall_block", "counter", _on_table(table, -BLOCKER_AHEAD, BLOCKED_TARGET_Y)),
    ]


def peer_blocked_apart(rng: np.random.Generator, table: Pose, *, seed: int = 0, spares: int = 0) -> list[Drawn]:
    """PDDLStream's ``blocked`` as its mobile PR2 meets it: :func:`peer_blocked` on the first table, a second
    table :data:`TABLES_APART` metres behind it (9 m apart), and ``spares`` spare targets drawn on the second.

    Each spare (``s1``, ``s2``, ...) in turn: a yaw uniform over the full turn, then a position uniform over the
    second table's top where its turned footprint stays on it, until it stands at least
    :data:`SPARE_DISTANCE` from the spares drawn before, at most :data:`MAX_DRAWS` draws.
    """
    far = table * Pose.from_xyz_rpy((TABLES_APART, 0.0, 0.0), (0.0, 0.0, 0.0))
    out = peer_blocked(rng, table, seed=seed) + [Drawn("counter2", "tamp_table", None, far)]
    out += _scatter(rng, [f"s{i}" for i in range(1, spares + 1)], "tall_block", "counter2", far, [], SPARE_DISTANCE,
                    lambda k: f"the {k} spare(s) before it", layout="peer_blocked_apart", seed=seed)
    return out


def _with_spares(n: int) -> Callable[..., list[Drawn]]:
    def layout(rng: np.random.Generator, table: Pose, *, seed: int = 0) -> list[Drawn]:
        return peer_blocked_apart(rng, table, seed=seed, spares=n)
    return layout


#: the layouts a scene file may name (``layout: {draw: NAME}``); ``peer_blocked_spare`` is PDDLStream's default
#: ``blocked`` (``num=1``: one spare target on the second table)
LAYOUTS: dict[str, Callable[..., list[Drawn]]] = {"peer_packed": peer_packed, "peer_blocked": peer_blocked,
                                                  "peer_blocked_apart": peer_blocked_apart,
                                                  "peer_blocked_spare": _with_spares(1)}


def draw(name: str, table: Pose, seed: int, *, path: str | Path | None = None, line: int | None = None) -> list[Drawn]:
    """The objects of layout ``name`` for ``seed`` on a table at ``table`` (``KeyError`` for an unknown name).

    :raises LayoutError: no layout within the draws, located at ``path`` and ``line`` (the scene's ``layout``).
    """
    rng = np.random.default_rng([int(seed), STREAM])
    try:
        return LAYOUTS[name](rng, table, seed=seed)
    except LayoutError as e:
        raise LayoutError(e.message, layout=e.layout, obj=e.obj, draws=e.draws, seed=e.seed, path=path,
                          line=line) from None
