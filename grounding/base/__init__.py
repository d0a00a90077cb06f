"""Mobile bases in grounding: where to stand (:mod:`.stance`) and driving there (:mod:`.stand`).

A robot whose description has a ``pc:mobileBase`` has planar base joints
(:mod:`grounding.robots.prepare`); grounding first tries each alternative
where the robot stands, and when that fails, at base poses sampled around the
alternative's first target, driving there with the arms in their travel pose.
"""

from .stance import StanceSettings as StanceSettings, reach as reach, shoulder as shoulder, stances as stances
from .stand import simulate as simulate

__all__ = ["StanceSettings", "reach", "shoulder", "simulate", "stances"]
