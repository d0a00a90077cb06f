"""The geometric layer of grounding: robots, the physics scene, collision, motion, execution.

All of it runs on CPU-only SAPIEN 3 (no render device), mplib 0.2.1 (FCL collision worlds) and
OMPL 2.0.1 (RRT-Connect). Poses
are :class:`kb.pose.Pose` (``w x y z`` quaternions, like SAPIEN's); joints are
addressed by name everywhere; expected failures are result values with a
status enum and a reason, exceptions (:class:`kb.errors.GroundingError`) mean
bad input.
"""

import warnings as _warnings

# SAPIEN warns on import when the system has no libvulkan and it falls back to
# the loader it ships. That fallback is this project's setup (physics on CPU,
# no render device), so the warning says nothing to the user: ignore exactly it.
_warnings.filterwarnings("ignore", message="Failed to find system libvulkan", category=UserWarning,
                         module="sapien._vulkan_tricks")

from .collision import Allow as Allow
from .collision import CollisionResult as CollisionResult
from .collision import CollisionStatus as CollisionStatus
from .collision import CollisionWorld as CollisionWorld
from .collision import check_scene as check_scene
from .execute import ExecutionResult as ExecutionResult
from .execute import ExecutionStatus as ExecutionStatus
from .execute import Executor as Executor
from .motion import MotionPlanner as MotionPlanner
from .motion import MotionResult as MotionResult
from .motion import MotionSafetyTimeout as MotionSafetyTimeout
from .motion import MotionStatus as MotionStatus
from .motion import densify as densify
from .motion import linear_poses as linear_poses
from .robot import Manipulator as Manipulator
from .robot import RobotModel as RobotModel
from .scene import PHYSICS as PHYSICS
from .scene import Attachment as Attachment
from .scene import ObjectSpec as ObjectSpec
from .scene import Physics as Physics
from .scene import SimScene as SimScene
from .scene import Snapshot as Snapshot

__all__ = [
    "PHYSICS", "Allow", "Attachment", "CollisionResult", "CollisionStatus", "CollisionWorld", "ExecutionResult",
    "ExecutionStatus", "Executor", "Manipulator", "MotionPlanner", "MotionResult", "MotionSafetyTimeout",
    "MotionStatus", "ObjectSpec", "Physics", "RobotModel", "SimScene", "Snapshot", "check_scene",
    "densify", "linear_poses",
]
