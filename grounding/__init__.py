"""pragmata's grounding: robots, SAPIEN simulation, template bodies, backtracking.

The reasoner uses one object, :class:`Grounding` (:mod:`grounding.session`): it
grounds a plan, executes it, and reports keyframes and stats; the other names
are the values it hands out.

The public names below are loaded lazily (PEP 562), so that importing the
template bodies (``grounding.bodies``, which ``pragmata lint`` needs) does not
start SAPIEN.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "Robot": "robot", "OPERATIONS": "robot",
    "Grounding": "session", "GeometricEffects": "session",
    "Grounder": "engine", "StepSpec": "engine", "GroundingResult": "engine", "Failure": "engine",
    "Settings": "simstate", "SimState": "simstate", "Stats": "simstate",
    "Trace": "trace", "PlanTrace": "trace", "Attempt": "trace",
    "object_specs": "world_scene", "load_robot": "world_scene",
    "execute_plan": "playback", "ExecutionReport": "playback",
    "Keyframe": "keyframes", "motion_keyframes": "keyframes",
    "render_scene": "render", "render_frames": "render", "plot_attempt_tree": "plots",
    "MonitorReport": "monitor", "Observation": "monitor", "Deviation": "monitor", "FaultModel": "faults",
    "Op": "ops", "Target": "ops", "Waypoint": "ops", "Alternative": "ops",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
