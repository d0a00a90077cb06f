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
    """How a scene's physics steps (SAPIEN's default solver, temporal Gauss-Seidel, at every rate).

    :param rate: physics steps per simulated second.
    :param closed_chain_rate: the rate for a plan in which one object is held by two hands at once (a shear by
        its two handles: a closed kinematic chain; at 120 Hz its arms ended up to 0.03 rad off their targets).
    :param settle_speed: a scene has settled when no dynamic body moves faster than this (m/s, rad/s) for
        :attr:`settle_quiet` steps in a row (:meth:`grounding.sim.SimScene.settle`).
    :param settle_quiet: steps in a row below :attr:`settle_speed`.
    """

    rate: int = 480
    closed_chain_rate: int = 480
    settle_speed: float = 1e-3
    settle_quiet: int = 10

    def __post_init__(self) -> None:
        if not (30 <= self.rate <= 2000 and 30 <= self.closed_chain_rate <= 2000) or self.settle_speed <= 0 \
                or self.settle_quiet < 1:
            raise GroundingError(f"physics needs rates of 30..2000 Hz, a positive settle speed and at least one "
                                 f"quiet step; got {self.rate}, {self.closed_chain_rate}, {self.settle_speed}, "
                                 f"{self.settle_quiet}")

    @property
    def timestep(self) -> float:
        return 1.0 / self.rate


#: the physics of a scene by name: ``fine`` steps at 480 Hz (every measured fact about grasping in
#: :mod:`grounding.sim.execute`); ``fast`` at 120 Hz, or 480 Hz for a plan in which two hands hold one object. Executed
#: plans: every object ended where the simulation said, at a quarter to a third of the CPU time
#: (docs/benchmarks.md, "Physics")
PHYSICS: Mapping[str, Physics] = MappingProxyType({"fine": Physics(), "fast": Physics(rate=120)})
