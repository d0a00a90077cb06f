"""Before search: an object the goal must move that no arm of the robot can take, said with why.

An object named first in a goal atom of a predicate that obstacle facts are
declared for (``pc:obstacleFor``: ``on``), where that atom does not hold yet,
has to be taken by some manipulator. :func:`out_of_reach` asks the robot's
kinematics alone — IK with the joint limits, no collision check — whether any
manipulator reaches the grasp frame of any grasp of the object's grasp set at
the object's start pose, with the same IK restarts grounding uses, and as
exactly as the straight approach to a grasp frame must reach it: within the
tolerances of the tracking solver of straight motions
(:meth:`~grounding.sim.RobotModel.track`; the IK's own are looser). justin's
``packed_peer`` seed 3 has a block whose grasp frames the left arm reaches
within 3.7 mm and no closer: every approach to it failed along the line. Where none
does, no plan can work, whatever the search: the run is refused before the
planner runs (ending ``out_of_reach``) with the object, the manipulators, the
grasps tried and the nearest each tool frame came (its distance from the
nearest grasp frame, as data), instead of a search that ends in ``unreachable``
facts. Collisions are not considered: an object reachable only through a wall
still goes to the search, which finds that out. A robot whose base moves
(``pc:mobileBase``) is not checked: where it stands is chosen in grounding, so
the start pose proves nothing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kb import KnowledgeBase
from kb.pose import Pose

from .planning import PlanningScene
from .sim.robot import TRACK_ANG_TOL, TRACK_POS_TOL
from .simstate import SimState

__all__ = ["OutOfReach", "out_of_reach"]


@dataclass(frozen=True)
class OutOfReach:
    """An object no manipulator reaches, as data.

    :param obj: the object.
    :param arms: the manipulators asked.
    :param grasps: how many grasp frames were tried per manipulator.
    :param nearest: per manipulator, the smallest distance (m) between a grasp frame and the tool frame
        of the IK's best attempt (``inf`` when the object has no grasp for it).
    """

    obj: str
    arms: tuple[str, ...]
    grasps: int
    nearest: tuple[tuple[str, float], ...]

    def text(self) -> str:
        near = ", ".join(f"{a} {d:.3f} m short" for a, d in self.nearest)
        return (f"{self.obj} is out of reach: no grasp frame of it ({self.grasps} tried) has an IK solution within "
                f"the joint limits, as exact as a straight approach needs, for any of {', '.join(self.arms)} "
                f"(nearest: {near}); refused before planning")


def out_of_reach(kb: KnowledgeBase, scene: PlanningScene, state: SimState, objects: list[str], *,
                 seed: int = 0) -> list[OutOfReach]:
    """The objects of ``objects`` that no manipulator of ``scene``'s robot reaches (see the module docstring).

    Deterministic: the IK restarts come from a generator seeded with ``seed`` per object and manipulator.
    """
    model, settings = scene.model, scene.settings
    if model.mobile:  # it may drive to the object: reach from where it starts proves nothing
        return []
    out = []
    for k, obj in enumerate(objects):
        if obj not in scene.specs:
            continue
        nearest = []
        count = 0
        for j, arm in enumerate(model.arms):
            grasps = kb.get_prop(obj, "graspSet", key=arm, default=None) or []
            count = max(count, len(grasps))
            best = float("inf")
            rng = np.random.default_rng([seed, k, j])
            for g in grasps:
                goal = scene.link_world(state, obj, g.link) * g.grasp_frame
                q = model.ik(arm, goal, seed_q=scene.arm_q(state, arm), rng=rng, attempts=settings.ik_attempts,
                             pos_tol=TRACK_POS_TOL, ang_tol=TRACK_ANG_TOL)
                if q is not None:
                    best = 0.0
                    break
                best = min(best, _shortfall(scene, arm, goal, rng, settings.ik_attempts))
            if best == 0.0:
                break
            nearest.append((arm, best))
        else:
            if count:  # an object with no grasp at all is not this check's to refuse
                out.append(OutOfReach(obj, tuple(model.arms), count, tuple(nearest)))
    return out


def _shortfall(scene: PlanningScene, arm: str, goal: Pose, rng: np.random.Generator, attempts: int) -> float:
    """How far the arm's tool frame stays from ``goal``'s position at best (metres): the nearest of the IK's
    restarts run without the tolerances (each solution within the joint limits, measured by FK)."""
    m = scene.model.arm(arm)
    found: list[float] = []

    def near(q: np.ndarray) -> bool:
        found.append(float(np.linalg.norm(np.subtract(scene.model.fk(arm, q).p, goal.p))))
        return False  # keep going: the nearest of all restarts

    scene.model.ik(arm, goal, rng=rng, attempts=attempts, pos_tol=10.0, ang_tol=10.0, accept=near)
    if not found:
        return float(np.linalg.norm(np.subtract(scene.model.fk(arm, np.asarray(m.home, dtype=float)).p, goal.p)))
    return min(found)
