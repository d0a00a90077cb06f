"""One step ahead before planning motions: the next step's goals, checked from where an alternative ends.

An alternative whose goal configurations pass (the filter pass of
:meth:`grounding.robot.Robot.simulate`) ends in a state known before any of
its motions is planned: the motions go to exactly those configurations. Before
they are planned, the engine asks the *next* step's body for its alternatives
from that state, exactly as it would on entering the step (a fresh history,
the generators of ``seeding: per_call`` that its calls would get), and checks
their goal configurations (the filter pass alone, another arm parked as
``simulate`` parks it). When every one of them fails there, the next step would
fail at every alternative whatever path led to it, and the engine would come
back to this step. Then its straight lines and checks are planned (cheap: a
descent that collides still fails as it did), without its RRT-Connect
queries, which end where their goals are; if those pass and it ends where its
goals did, its motions are not planned (``phase`` ``unplanned``). The engine
still enters the next step and records its attempts: every failure the
look-ahead found is handed over to the real attempt of the same call from the
same state instead of simulated again (:meth:`LookAhead.known`; also when the
answer was "plan", and then the next step's attempts from the planned state,
equal to the goals' state, take them over). So the attempts, their outcomes and
the failure facts are the same as with every motion planned, and only motion
plans for nothing are left out. A pick whose fingers, at the place, lie across
a neighbouring block is one (``packed`` on the PR2); the first grasp of the
paper's pick-and-place scene, whose three placements meet the big bottle, another.

The answer is "plan" (the motions are planned as before) as soon as one
alternative of the next step passes its goals (that pass is kept and not done
again: :mod:`grounding.goalpass`), when the next step's body has no
alternative of its own kind (``why_none``) or raises, and when the attempt
budget would run out before the next step's alternatives do.

What is assumed: the filter pass is a function of the state, the operations
and the generator (IK restarts and straight lines tracked from the start
configuration; the collision worlds' caches change no answer), so the next
step's real attempts meet what the look-ahead met; and an RRT-Connect query
between two collision-free configurations that is left unplanned would have
found a path (if it would not, the attempt that was recorded as grounded
without motion would have failed, and the search goes on differently). No
such query failed in the runs compared (docs/benchmarks.md); the failures of
motions seen there were all straight lines, which are planned. The engine
refuses a success of a step after an unplanned one (it would be a bug, not a
run).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from kb import KnowledgeBase

from .bodies import BodyContext, LaterStep
from .bodies.registry import Body
from .ops import Alternative
from .goalpass import same_ops
from .repeats import RepeatedFailures
from .robot import Robot, Simulation
from .simstate import SimState

__all__ = ["Known", "LookAhead"]


@dataclass(frozen=True, eq=False)
class Known:
    """A next step's alternative whose goals failed in the look-ahead: what its real attempt takes over."""

    label: str
    ops: tuple[object, ...]
    state: SimState
    sim: Simulation
    #: the world objects its failed collision checks named (what :class:`RepeatedFailures` keeps with it)
    touched: frozenset[str]


class LookAhead:
    """The look-ahead of one plan's grounding: the next step's failures found before a motion was planned.

    :param robot: the robot whose filter pass checks the goals.
    :param repeats: the run's failures taken over (a next step's alternative found there fails as it did).
    :param kb: the knowledge base the bodies read; ``settings``: the bodies' settings; ``seed``: the run seed.
    """

    def __init__(self, robot: Robot, repeats: RepeatedFailures, kb: KnowledgeBase, settings: Mapping[str, Any],
                 seed: int) -> None:
        self.robot = robot
        self.repeats = repeats
        self.kb, self.settings, self.seed = kb, dict(settings), seed
        self._known: dict[tuple[int, int], Known] = {}
        #: alternatives whose motions the look-ahead left unplanned (for the run's statistics)
        self.unplanned = 0

    def planner(self, step: int, template: str, action: str, args: Sequence[str], body: Body, calls: Sequence[int],
                room: int, rng: Callable[[int, int], np.random.Generator], later: tuple[LaterStep, ...] = ()
                ) -> Callable[[SimState], bool]:
        """What :meth:`grounding.robot.Robot.simulate` asks before the motions of an alternative of the step
        before ``step``: whether to plan them (not when :meth:`fails`).

        :param calls: the engine's body calls per step (read when asked: the next call's number).
        :param room: how many alternatives the attempt budget leaves.
        :param rng: the generator of ``seeding: per_call`` of a call of the step's body (``which`` 0) or of the
            robot for its alternative (1).
        :param later: the plan's steps after ``step``, as the step's own body sees them (:attr:`BodyContext.later`).
        """
        def plan(after: SimState) -> bool:
            first = calls[step]

            def context(j: int, history: list[str]) -> BodyContext:
                return BodyContext(self.kb, template, action, history, rng(first + j, 0), after.pose,
                                   after.joint_values, after.holding, dict(self.settings), seed=self.seed, later=later)

            return not self.fails(step, template, args, body, after, first_call=first, room=room, context=context,
                                  robot_rng=lambda j: rng(first + j, 1))
        return plan

    def fails(self, step: int, template: str, args: Sequence[str], body: Body, state: SimState, *,
              first_call: int, room: int, context: Callable[[int, list[str]], BodyContext],
              robot_rng: Callable[[int], np.random.Generator]) -> bool:
        """Whether every alternative of step ``step`` (its body ``body``, its ``template`` and ``args``) fails
        its goals from ``state``. Each failure found is kept for the step's real attempt of the same call from
        the same state (:meth:`known`), whatever the answer: a function of the state, the operations and the
        generator, it is what that attempt would find again.

        :param first_call: the number of the step's body call that entering the step makes first.
        :param room: how many alternatives the attempt budget leaves.
        :param context: the body's context of a call (its number after ``first_call``, the history).
        :param robot_rng: the robot's generator for the alternative of a call (its number after ``first_call``).
        """
        history: list[str] = []
        saved = set(self.robot.touched)
        try:
            for j in range(room + 1):
                ctx = context(j, history)
                try:
                    alt = body(ctx, *args)
                except Exception:  # noqa: BLE001 - the engine's own call raises it again, with the step named
                    return False
                if alt is None:
                    return ctx.why_none is None
                if not isinstance(alt, Alternative) or j == room:
                    return False
                if self.repeats.find(template, args, alt, state) is not None:
                    continue  # the engine takes that failure over itself
                self.robot.touched.clear()
                sim = self.robot.simulate(state, alt.ops, rng=robot_rng(j), grasp=str(alt.params.get("grasp", "")),
                                          removes=alt.removes, goals_only=True)
                if sim.ok:
                    return False
                self._known[(step, first_call + j)] = Known(alt.label, tuple(alt.ops), state, sim,
                                                            frozenset(self.robot.touched))
            return False
        finally:
            self.robot.touched.clear()
            self.robot.touched.update(saved)

    def reset(self) -> None:
        """Forget the failures kept: a plan's grounding starts (its draws depend on which plan it is)."""
        self._known.clear()

    def commit(self) -> None:
        """Count an alternative left unplanned (its straight lines passed and it ends where its goals did)."""
        self.unplanned += 1

    def known(self, step: int, call: int, alt: Alternative, state: SimState) -> Known | None:
        """The look-ahead's failure of ``alt`` at call ``call`` of step ``step`` from ``state`` (``None`` if it
        checked none such)."""
        k = self._known.pop((step, call), None)
        if k is None or (k.state is not state and k.state != state) or k.label != alt.label or not same_ops(k.ops, tuple(alt.ops)):
            return None
        return k
