"""Mobile bases in grounding: where to stand (:mod:`.stance`) and the stances of an alternative (:mod:`.stand`).

A robot whose description has a ``pc:mobileBase`` has planar base joints
(:mod:`grounding.robots.prepare`); grounding tries each alternative where the
robot stands first, then at base poses sampled around the alternative's first
target, each base pose an alternative of its own in the attempt tree (driving
there with the arms in their travel pose).
"""

from .stance import StanceSettings as StanceSettings, reach as reach, shoulder as shoulder, stances as stances
from .stand import Stance as Stance, Stances as Stances, base_params as base_params

__all__ = ["Stance", "StanceSettings", "Stances", "base_params", "reach", "shoulder", "stances"]
