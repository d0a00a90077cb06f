"""Where a mobile robot may stand to reach a target: base poses on rings around it, nearest first.

The rings' radii are fractions of the arm's reach, derived from the URDF (the
length of the chain from its first movable joint to the tool frame, an upper
bound of how far the tool gets from the shoulder). A candidate puts the
arm's shoulder at that horizontal distance from the target, the base facing
it; the ring's angles start at a seeded offset, so another seed tries other
poses. Candidates outside the base's ``pc:baseBounds`` are dropped, the rest
are ordered by how far the base would drive (nearest first) and bounded in
number (:class:`StanceSettings`): work is counted, never timed.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from kb.pose import Pose
from kb.robots import MOBILE_BASE

from ..bodies.registry import declare_setting
from ..sim.robot import RobotModel

__all__ = ["StanceSettings", "reach", "shoulder", "stances"]


@dataclass(frozen=True)
class StanceSettings:
    """How base poses are sampled and how many are tried.

    :param rings: ring radii as fractions of the arm's reach (3-D distance from the shoulder to the target).
    :param per_ring: base poses per ring.
    :param tries: candidates tried per alternative: the collision-free ones nearest first, then the others.
    :param turn_weight: metres of driving one radian of turning counts as, when ordering candidates.
    :param outer: farther rings whose collision-free poses are tried after those of ``rings`` and before any
        pose in collision: a base that is large beside the arm's reach (the PR2's 0.67 m base, its 1.0 m arm)
        stands in the table on the nearer rings when the target lies deep on it.
    :param backtrack: going back to a step whose alternative worked at a stance also tries its remaining base
        poses before the body's next alternative. Off by default: the later step searches base poses of its
        own from wherever the robot stands, so the earlier step's other base poses change little but where
        that search starts, and on the mobile PR2's ``packed`` they multiplied the search past its budget.
    """

    rings: tuple[float, ...] = (0.55, 0.7)
    per_ring: int = 8
    tries: int = 8
    turn_weight: float = 0.3
    outer: tuple[float, ...] = (0.85,)
    backtrack: bool = False

    @classmethod
    def from_settings(cls, given: "Mapping[str, Any]") -> "StanceSettings":
        """The defaults, with the run's ``stance_per_ring``, ``stance_tries`` and ``stance_backtrack`` where given
        (``--set``)."""
        base = cls()
        return cls(base.rings, int(given.get("stance_per_ring", base.per_ring)),
                   int(given.get("stance_tries", base.tries)), base.turn_weight, base.outer,
                   bool(given.get("stance_backtrack", base.backtrack)))


declare_setting("stance_per_ring", int, StanceSettings.per_ring, "base poses sampled per ring around the target "
                "(a mobile robot)", low=1, high=64, what="a whole number of poses from 1 to 64")
declare_setting("stance_backtrack", bool, StanceSettings.backtrack, "going back to a step also tries the base "
                "poses left of an alternative that worked, before the next alternative (a mobile robot)")
declare_setting("stance_tries", int, StanceSettings.tries, "base poses tried per alternative, nearest first "
                "(a mobile robot)", low=1, high=64, what="a whole number of poses from 1 to 64")


def _chain_points(model: RobotModel, arm: str) -> list[np.ndarray]:
    """World positions (base at its origin) of the chain joints' frames and the tool frame, root to tip."""
    m = model.arm(arm)
    child = {j.name: j.get_child_link().name for j in model.articulation.get_joints()}
    values = {**{j: 0.0 for j in model.base_joints}, **dict(zip(m.joints, m.home))}
    return [np.asarray(model.link_pose(child[j], values).p) for j in m.joints] + \
        [np.asarray(model.link_pose(m.tcp_link, values).p)]


@functools.lru_cache(maxsize=32)
def _measures(model: RobotModel, arm: str) -> tuple[tuple[float, float, float], float]:
    pts = _chain_points(model, arm)
    length = float(sum(np.linalg.norm(b - a) for a, b in zip(pts, pts[1:])))
    return (float(pts[0][0]), float(pts[0][1]), float(pts[0][2])), length


def shoulder(model: RobotModel, arm: str) -> tuple[float, float, float]:
    """Where ``arm`` is mounted in the base frame (the frame of its first chain joint), from the URDF."""
    return _measures(model, arm)[0]


def reach(model: RobotModel, arm: str) -> float:
    """The length of ``arm``'s chain from its first joint to its tool frame (metres), from the URDF."""
    return _measures(model, arm)[1]


def _near_angle(a: float, to: float) -> float:
    """``a`` shifted by whole turns to lie within half a turn of ``to``."""
    return to + (a - to + math.pi) % (2 * math.pi) - math.pi


def stances(model: RobotModel, arm: str, goal: Pose, current: tuple[float, float, float],
            rng: np.random.Generator, settings: StanceSettings = StanceSettings(), *,
            every: bool = False) -> list[tuple[float, float, float]]:
    """Base poses ``(x, y, yaw)`` from which ``arm`` may reach ``goal``'s position, nearest to ``current`` first.

    :param goal: the tool frame's world goal (only its position is used).
    :param current: the base joints' values now (x, y, yaw).
    :param rng: draws the rings' angular offset.
    :param every: all candidates within the bounds, not only the first ``settings.tries``.
    """
    sx, sy, sz = shoulder(model, arm)
    length = reach(model, arm)
    lo, hi = model.arm(MOBILE_BASE).lower, model.arm(MOBILE_BASE).upper
    gx, gy, gz = goal.p
    dz = gz - sz
    offset = float(rng.uniform(0.0, 2 * math.pi / settings.per_ring))
    out: list[tuple[float, float, float]] = []
    for f in settings.rings:
        d = f * length
        if d <= abs(dz):
            continue
        r = math.sqrt(d * d - dz * dz)
        for k in range(settings.per_ring):
            phi = offset + 2 * math.pi * k / settings.per_ring
            yaw = _near_angle(phi + math.pi, current[2])
            c, s = math.cos(yaw), math.sin(yaw)
            x = gx + r * math.cos(phi) - (c * sx - s * sy)
            y = gy + r * math.sin(phi) - (s * sx + c * sy)
            if lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1] and lo[2] <= yaw <= hi[2]:
                out.append((x, y, yaw))

    def cost(p: tuple[float, float, float]) -> float:
        return math.hypot(p[0] - current[0], p[1] - current[1]) + settings.turn_weight * abs(p[2] - current[2])

    ordered = sorted(out, key=cost)
    return ordered if every else ordered[:settings.tries]
