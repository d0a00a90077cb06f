"""Seeded execution faults in the physics: a grasp that slips during transport, an object bumped aside.

:class:`FaultModel` decides, with its own ``numpy.random.Generator`` seeded from
the run seed, with probability ``p`` each:

* per grasp (a ``bind`` of a movable object): the object *slips* out of the hand
  during transport — as the first arm motion of a later step (the transport)
  starts, the fingers open, the grasp constraint is removed and the object
  lands on the surface under it (:meth:`grounding.monitor.MonitoredExecution._slip`);
* before each step: one object the robot does not hold is *displaced* — moved
  by ``DISPLACE`` metres in a drawn direction on its support (only to a spot that
  stays on the support and clear of the other objects; if no drawn direction
  is clear, nothing is moved).

The draws happen in a fixed order (one per grasp, a few per step), so a seed
gives the same faults for the same plan. ``p = 0`` never draws a fault. The
settings ``slip_probability`` and ``displace_probability`` set one kind apart,
``max_faults`` bounds the faults of a run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np

from kb.pose import Pose

__all__ = ["DISPLACE", "Displacement", "FaultModel"]

#: how far a displaced object is moved (metres); above the monitor's 2 cm tolerance
DISPLACE = 0.04
#: directions drawn before giving up a displacement
DIRECTION_DRAWS = 8


@dataclass(frozen=True)
class Displacement:
    """An object moved before a step: where from, where to."""

    obj: str
    before: Pose
    after: Pose


@dataclass
class FaultModel:
    """Seeded faults (see the module docstring).

    :param p: probability of each fault (per grasp, per step).
    :param seed: the run seed; the faults have a generator of their own.
    """

    p: float
    seed: int = 0
    #: the probability of a slip per grasp and of a displacement per step, if not ``p``
    slip: float | None = None
    displace: float | None = None
    #: at most this many faults per run (``None``: no bound)
    limit: int | None = None
    rng: np.random.Generator = field(init=False)
    count: int = field(init=False, default=0)

    def __post_init__(self) -> None:
        for name, v in (("p", self.p), ("slip", self.slip), ("displace", self.displace)):
            if v is not None and not 0.0 <= v <= 1.0:
                raise ValueError(f"fault probability {name} must be in [0, 1], got {v}")
        self.rng = np.random.default_rng([int(self.seed), 0xFA])

    @property
    def p_slip(self) -> float:
        return self.p if self.slip is None else self.slip

    @property
    def p_displace(self) -> float:
        return self.p if self.displace is None else self.displace

    def _draw(self, p: float) -> bool:
        if p <= 0 or (self.limit is not None and self.count >= self.limit):
            return False
        hit = float(self.rng.random()) < p
        self.count += hit
        return hit

    def slips(self) -> bool:
        """Whether the grasp being made now slips during transport (one draw)."""
        return self._draw(self.p_slip)

    def displacement(self, candidates: Mapping[str, Pose], radius: Mapping[str, float],
                     others: Mapping[str, Pose], inside: Callable[[str, Pose], bool]) -> Displacement | None:
        """Whether an object is displaced before the next step, and which (draws only if ``p > 0``).

        :param candidates: objects that may be moved (not held, movable), with their poses now.
        :param radius: each object's footprint radius (bounding circle).
        :param others: every object's pose now (for clearance).
        :param inside: whether a pose of an object stays on the support it stands on.
        """
        if not candidates or not self._draw(self.p_displace):
            return None
        names = sorted(candidates)
        obj = names[int(self.rng.integers(len(names)))]
        before = candidates[obj]
        for _ in range(DIRECTION_DRAWS):
            a = float(self.rng.uniform(0.0, 2 * math.pi))
            p = before.p
            after = Pose((p[0] + DISPLACE * math.cos(a), p[1] + DISPLACE * math.sin(a), p[2]), before.q)
            clear = all(math.dist(after.p[:2], q.p[:2]) >= radius.get(obj, 0.05) + radius.get(n, 0.05) + 0.01
                        for n, q in others.items() if n != obj and abs(q.p[2] - p[2]) < 0.05)
            if clear and inside(obj, after):
                return Displacement(obj, before, after)
        return None


