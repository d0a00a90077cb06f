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
    :param holding_iterations: the solver's position iterations for the robot (its articulation) while a hand
        holds something; SAPIEN's default (10) otherwise. Too few leave a hand that grips something off its
        joint targets: the contacts between the fingers and the held object and the arm's chain are solved
        together, and what the iterations leave unsolved stays as a steady joint error (see :data:`PHYSICS`).
    """

    rate: int = 480
    tgs: bool = True
    closed_chain: "Physics | None" = None
    settle_speed: float = 1e-3
    settle_quiet: int = 10
    holding_iterations: int = 10

    def __post_init__(self) -> None:
        if (not 30 <= self.rate <= 2000 or self.settle_speed <= 0 or self.settle_quiet < 1
                or not 1 <= self.holding_iterations <= 255):
            raise GroundingError(f"physics needs a rate of 30..2000 Hz, a positive settle speed, at least one "
                                 f"quiet step and 1..255 holding iterations; got {self.rate}, {self.settle_speed}, "
                                 f"{self.settle_quiet}, {self.holding_iterations}")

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
#: ``fast``'s, every deviation below 3.4 mm (docs/benchmarks.md, "Physics").
#: ``fast`` and ``quick`` solve the robot with 20 and 40 position iterations while a hand holds something (2,400
#: per simulated second each): with SAPIEN's 10, a hand holding something left its arm off target, measured on justin's right shoulder
#: holding the non-monotonic problem's can after the lift (seed 5): ``quick`` 0.0163 rad with 10 iterations,
#: 0.0076 with 20, 0.0050 with 30, 0.0036 with 40; ``fast`` 0.0077 with 10, 0.0037 with 20; ``fine`` 0.0017.
#: With 10 the can went down 13 mm off, and the hand that came back for it pushed it over.
PHYSICS: Mapping[str, Physics] = MappingProxyType({
    "fine": _FINE,
    "fast": Physics(rate=120, tgs=False, closed_chain=_FINE, holding_iterations=20),
    "quick": Physics(rate=60, tgs=False, closed_chain=_FINE, holding_iterations=40),
})
