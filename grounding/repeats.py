"""Failures that repeat: an alternative that failed on geometry that has not changed since is not simulated again.

Backtracking re-enters steps: when ``place`` has no sample left, the engine
goes back to the ``pick`` before it and asks its body for the grasps again,
and after a replan the same ``pick`` of the same object may come back with
the same grasps. An alternative whose goal configurations failed there (the
filter pass: IK and collision checks, no motion planned) failed on what its
checks met: the poses of the step's objects and of every object a failed
check named. If none of those changed, nor what the hands hold, nor any joint
of the robot except those of the arms the alternative moves (whose start is
only the IK's seed), the same checks meet the same geometry: the failure is
taken over instead of simulated again — the same rule by which a failure fact
holds while the geometry it depends on is unchanged.

What is assumed: the IK's random restarts. Simulated again, the alternative
would draw other restarts (with ``seeding: per_call`` its generator depends on
how often the step's body was called), and a goal whose restarts all failed
may, rarely, have a solution other restarts find. Taking the failure over
treats "no (collision-free) IK from this many restarts" as a property of the
geometry, as a failure fact does; checked on the TAMP problems by simulating
every taken-over attempt beside it (17 of 17 failed the same way). The outcome
stays a function of the inputs and the seed.

That assumption holds for a goal with no IK solution, or none free of
collisions, among all the restarts; it does not hold for a failure that
follows from *which* solution was drawn for an earlier operation (a straight
line from it with no IK along it or ending in a collision of a link that
another solution moves, its hand hitting something: ``Simulation.drawn``, the
failures the robot draws another solution for), where the robot tried only
``Settings.ik_retries`` other solutions. (A collision at a straight line's end
of a link that rides rigidly with the tool frame, :mod:`grounding.rigid`,
comes back with every solution: it is still taken over.) Taken over, one
unlucky draw made such a failure permanent: the PR2's straight approach to the non-monotonic
target through the opening of its walls ended with the forearm on the spot
in front of it at seed 3, and every later placement of the blocker met the
same taken-over failure (the run used up its budget), while 8 of 10 other
generators find a free approach there. Such failures are simulated again.

The repeated attempt still counts (in the attempt budget and the trace); its
``params`` say ``repeats``: the attempt whose failure it takes over. Only
failures of the kinds ``collision`` and ``no_ik`` found in the filter pass are
taken over, not those that follow from the IK solution drawn before them;
none whose simulation parked another arm or named one in the
way, none of a mobile base's stance (where it stands is chosen per attempt),
and none that planned a motion (an RRT's answer depends on its start).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

from .goalpass import same_ops
from .ops import Alternative
from .robot import Simulation
from .simstate import SimState

__all__ = ["REPEATABLE_KINDS", "RepeatedFailures"]

#: the reason families whose filter-pass failures follow from the geometry the checks met
REPEATABLE_KINDS = ("collision", "no_ik")


@dataclass(frozen=True, eq=False)
class _Seen:
    attempt: str
    ops: tuple[Any, ...]
    state: SimState
    depends: frozenset[str]
    moving: frozenset[str]  # robot joints the alternative moves (not compared)
    sim: Simulation


class RepeatedFailures:
    """The filter-pass failures of one run, by step (template and arguments) and alternative label.

    :param arm_joints: the robot's joints per manipulator.
    """

    def __init__(self, arm_joints: Mapping[str, Sequence[str]]) -> None:
        self.arm_joints = {a: tuple(j) for a, j in arm_joints.items()}
        self._seen: dict[tuple[str, tuple[str, ...], str], list[_Seen]] = {}

    def _moving(self, alt: Alternative) -> frozenset[str]:
        arms = {m for op in alt.ops for m in op.manipulators}
        return frozenset(j for a in arms for j in self.arm_joints.get(a, ()))

    def note(self, template: str, args: Sequence[str], alt: Alternative, state: SimState, sim: Simulation,
             touched: set[str], standing: Mapping[str, Any], attempt: str) -> None:
        """Keep ``sim``'s failure if it may be taken over later (see the module docstring).

        :param touched: the world objects every failed collision check of the simulation named.
        :param standing: where a mobile base stood (non-empty: not kept).
        """
        why = sim.why
        if sim.ok or why is None or sim.phase != "filter" or why.family not in REPEATABLE_KINDS or why.blocker \
                or sim.drawn or sim.parked or standing:
            return
        depends = frozenset(touched) | {a for a in args if a in state.poses}
        seen = _Seen(attempt, tuple(alt.ops), state, depends, self._moving(alt), sim)
        self._seen.setdefault((template, tuple(args), alt.label), []).append(seen)

    def find(self, template: str, args: Sequence[str], alt: Alternative, state: SimState) -> tuple[str, Simulation] | None:
        """The earlier attempt whose failure ``alt`` from ``state`` repeats, and that failure; ``None`` if none."""
        for seen in self._seen.get((template, tuple(args), alt.label), ()):
            if same_ops(seen.ops, tuple(alt.ops)) and _same(seen, state):
                return seen.attempt, seen.sim
        return None


def _same(seen: _Seen, state: SimState) -> bool:
    """Whether ``state`` has the geometry ``seen``'s checks met: its objects, the hands' loads, the still joints."""
    old = seen.state
    if dict(old.held) != dict(state.held) or set(old.robot) != set(state.robot):
        return False
    if any(old.robot[j] != state.robot[j] for j in old.robot if j not in seen.moving):
        return False
    for o in seen.depends:
        if (o in old.removed) != (o in state.removed) or old.poses.get(o) != state.poses.get(o) \
                or dict(old.joints.get(o, {})) != dict(state.joints.get(o, {})):
            return False
    return True
