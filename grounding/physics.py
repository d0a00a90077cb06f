"""How a physics scene steps: rate, solver and when a scene counts as settled, as named presets.

Kept apart from :mod:`grounding.sim` (which imports SAPIEN) so that the settings check can name the
presets without importing the simulator.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping

from kb.errors import GroundingError

__all__ = ["PHYSICS", "Physics"]


@dataclass(frozen=True)
class Physics:
    """How a scene's physics steps.

    :param rate: physics steps per simulated second.
    :param tgs: PhysX's temporal Gauss-Seidel solver (SAPIEN's default); ``False``: projected Gauss-Seidel.
    :param closed_chain: the physics for a plan in which one object is held by two hands at once (a shear by its
        two handles: a closed kinematic chain); ``None``: this one.
    :param settle_speed: a scene has settled when no dynamic body moves faster than this (m/s, rad/s) for
        :attr:`settle_quiet` steps in a row (:meth:`grounding.sim.SimScene.settle`).
    :param settle_quiet: steps in a row below :attr:`settle_speed`.
    """

    rate: int = 480
    tgs: bool = True
    closed_chain: "Physics | None" = None
    settle_speed: float = 1e-3
    settle_quiet: int = 10

    def __post_init__(self) -> None:
        if not 30 <= self.rate <= 2000 or self.settle_speed <= 0 or self.settle_quiet < 1:
            raise GroundingError(f"physics needs a rate of 30..2000 Hz, a positive settle speed and at least one "
                                 f"quiet step; got {self.rate}, {self.settle_speed}, {self.settle_quiet}")

    @property
    def timestep(self) -> float:
        return 1.0 / self.rate


_FINE = Physics()

#: the physics of a scene by name. ``fine``: SAPIEN's default solver at 480 Hz (every measured fact about
#: grasping in :mod:`grounding.sim.execute`). ``fast``: projected Gauss-Seidel at 120 Hz, and ``fine`` for a
#: plan with a closed chain (at 120 Hz a shear's two arms ended up to 0.03 rad off their targets; with the
#: temporal solver at 120 or 240 Hz so did the PR2's arm). ``quick`` (the default): the same at 60 Hz.
#: Executed plans of the paper scenes and the TAMP problems: every object ended where the simulation said
#: under each, ``fast`` at a third to a fifth of ``fine``'s CPU time and ``quick`` at half to two thirds of
#: ``fast``'s, every deviation below 3.4 mm (docs/benchmarks.md, "Physics")
PHYSICS: Mapping[str, Physics] = MappingProxyType({
    "fine": _FINE,
    "fast": Physics(rate=120, tgs=False, closed_chain=_FINE),
    "quick": Physics(rate=60, tgs=False, closed_chain=_FINE),
})
