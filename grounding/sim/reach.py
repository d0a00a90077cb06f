"""Reachability tables: which tool positions each arm reaches, collision-free, in given orientations.

``python -m grounding.sim.reach [robot]`` prints, per arm and orientation, a
grid over ``x`` (rows) and ``y`` (columns) at one height: ``ok`` where a
collision-free IK solution exists with a table (top at 0.75 m, front edge at
x = 0.40 m) in the scene, ``-`` where none was found in the given attempts.
"""

from __future__ import annotations

import sys
from typing import Sequence

import numpy as np

from kb.pose import Pose
from kb.values import Geometry, Shape

from .collision import CollisionWorld
from .robot import RobotModel

def side(yaw_deg: float) -> Pose:
    """Horizontal approach along heading ``yaw_deg`` (0 = +x), fingers opening horizontally."""
    return Pose.from_xyz_rpy((0, 0, 0), (0, 0, yaw_deg)) * Pose.from_xyz_rpy((0, 0, 0), (0, 90, 0))


ORIENTATIONS: dict[str, Pose] = {
    "top": Pose.from_xyz_rpy((0, 0, 0), (180, 0, 0)),  # approach -z, fingers open along -y
    "side+x": side(0),  # approach +x, away from the robot
    "side+y": side(90),  # approach +y (hand on the object's -y side)
    "side-y": side(-90),  # approach -y (hand on the object's +y side)
}
"""Tool orientations (rotation only) of the tables."""

TABLE = Geometry((Shape("box", Pose((0.0, 0.0, 0.725)), size=(0.6, 1.4, 0.05)),))
TABLE_POSE = Pose((0.7, 0.0, 0.0))


def reach_grid(robot: RobotModel, arm: str, rotation: Pose, xs: Sequence[float],
               ys: Sequence[float], z: float, *, seed: int = 0, attempts: int = 40) -> np.ndarray:
    """Boolean grid ``[len(xs), len(ys)]``: collision-free IK exists for the tool at ``(x, y, z)``."""
    world = CollisionWorld(robot)
    world.set_object("table", TABLE, {"base": TABLE_POSE})
    rng = np.random.default_rng(seed)
    grid = np.zeros((len(xs), len(ys)), dtype=bool)
    for i, x in enumerate(xs):
        for j, y in enumerate(ys):
            q = robot.ik(arm, Pose((x, y, z), rotation.q), rng=rng, attempts=attempts,
                         accept=lambda q: world.check_arm(arm, q).ok)
            grid[i, j] = q is not None
    return grid


def main(argv: Sequence[str] = ()) -> None:
    names = list(argv) or ["justin", "single_arm"]
    xs = [0.4, 0.5, 0.6, 0.7, 0.8]
    ys = [-0.6, -0.45, -0.3, -0.15, 0.0, 0.15, 0.3, 0.45, 0.6]
    for name in names:
        robot = RobotModel(name)
        for arm in robot.arms:
            for label, rot in ORIENTATIONS.items():
                z = 0.90 if label == "top" else 0.85
                grid = reach_grid(robot, arm, rot, xs, ys, z)
                print(f"\n{name} {arm} {label} (z = {z})")
                print("x \\ y | " + " | ".join(f"{y:+.2f}" for y in ys))
                for x, row in zip(xs, grid):
                    print(f"{x:.2f}  | " + " | ".join("  ok " if v else "   - " for v in row))


if __name__ == "__main__":
    main(sys.argv[1:])
