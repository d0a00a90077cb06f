"""Links that ride rigidly with an arm's tool frame: where the tool frame is, they are, whatever the IK solution.

A straight motion ends at one tool-frame pose; another IK solution for the
configuration it starts from changes the arm's elbow and forearm there, never
the links past the arm's last joint (justin's ``link7`` and palm, the PR2's
and the Panda's hand) nor what the hand holds. A collision of one of those
with the world at that goal comes back with every other solution, so drawing
another solution cannot help (:meth:`grounding.robot.Robot._retry_from`).

Which links those are is derived from the kinematic model, not listed: a link
is rigid with the tool frame when its pose in the tool frame is the same at
several random configurations of the arm (the fingers at the same values).
"""

from __future__ import annotations

from typing import Collection, Iterable

import numpy as np

from .sim import RobotModel

__all__ = ["SAMPLES", "repeats_at_goal", "tcp_rigid_links"]

#: random arm configurations compared (besides the joints' centres)
SAMPLES = 3

#: how far (metres, and the same in rotation-matrix entries) a link's pose in the tool frame may differ
_TOL = 1e-6


def tcp_rigid_links(model: RobotModel, arm: str) -> frozenset[str]:
    """The links of ``arm`` (:attr:`~grounding.sim.Manipulator.links`) whose pose in its tool frame no joint
    of the arm changes."""
    m = model.arm(arm)
    lo, hi = np.asarray(m.lower, dtype=float), np.asarray(m.upper, dtype=float)
    rng = np.random.default_rng(0)
    qs = [(lo + hi) / 2.0] + [rng.uniform(lo, hi) for _ in range(SAMPLES)]

    def relative(q: np.ndarray) -> dict[str, np.ndarray]:
        values = dict(zip(m.joints, (float(v) for v in q)))
        tcp = model.link_pose(m.tcp_link, values)
        out = {}
        for link in m.links:
            rel = tcp.inv() * model.link_pose(link, values)
            out[link] = np.concatenate([np.asarray(rel.p, dtype=float), rel.rotation().ravel()])
        return out

    first, *rest = (relative(q) for q in qs)
    return frozenset(k for k, v in first.items() if all(float(np.max(np.abs(r[k] - v))) <= _TOL for r in rest))


def repeats_at_goal(pairs: Iterable[tuple[str, str]], rigid: Collection[str], loads: Collection[str],
                    world: Collection[str], robot_links: Collection[str]) -> bool:
    """Whether a collision at a straight motion's goal has a pair that every IK solution meets again: a link
    in ``rigid`` (:func:`tcp_rigid_links`) or an object in ``loads`` (what the arm holds) against an object of
    ``world`` (objects not held). A pair member ``walls/back`` is the object ``walls``; a member in
    ``robot_links`` is a link."""
    rides = set(rigid) | set(loads)
    for pair in pairs:
        a, b = (x if x in robot_links else x.split("/")[0] for x in pair)
        if (a in rides and b in world) or (b in rides and a in world):
            return True
    return False
