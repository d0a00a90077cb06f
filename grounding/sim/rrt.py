"""RRT-Connect for one arm (OMPL), bounded by a budget of collision checks, not by the clock.

:func:`rrt_connect` runs OMPL's own ``RRTConnect`` (PyPI ``ompl`` 2.0.1) in
the arm's joint space (a ``RealVectorStateSpace`` over the arm's joint
limits, whatever its number of joints). Every state OMPL asks about is
checked in a :class:`~grounding.sim.collision.CollisionWorld` (the padded
planning world, with the allowed contacts of the query already applied), and
each check is one unit of work. The planner stops when it found a path, or
when ``budget`` checks are spent (``NO_PATH``), or — only as a safety net for
a pathological query — when the run has used ``safety_time`` seconds of its
thread's CPU time (``SAFETY_TIMEOUT``, never to be taken for a geometric
answer). CPU time, not wall time: a machine loaded by other work slows the
run's wall clock, not its CPU time, so the net fires on the query, never on
the load (a sweep at load 35 fired a 60 s wall-clock net once).

Determinism. What a run returns depends only on the world, start, goal,
``seed`` and ``budget``:

* OMPL's random generators are seeded from one process-wide seed generator:
  every ``ompl::RNG`` takes its seed from it when it is created. Calling
  ``ompl.util.RNG.setSeed(s)`` re-seeds that generator (OMPL logs an error
  once generation has started, which is silenced here because it is
  expected). Each run therefore calls ``setSeed`` first and then creates
  everything anew (state space, space information, problem, planner), so the
  generators of this run — the state sampler and the pivot selectors of the
  two nearest-neighbour trees (GNAT) — are seeded by the same sequence,
  whatever ran before in the process. Measured: the same query alone in a
  fresh process and after other plans (other seeds, the other arm) gives the
  identical path and check count
  (``tests/grounding/test_motion.py::test_same_query_same_path_whatever_ran_before``).
  A custom state sampler drawing from a numpy generator was not an option:
  the bindings do not expose ``setStateSamplerAllocator``, and a Python
  subclass of ``RealVectorStateSpace`` does not override
  ``allocDefaultStateSampler`` (measured: OMPL kept its own sampler).
* The termination condition is a Python callable that OMPL evaluates once per
  iteration (``ob.PlannerTerminationCondition(fn)`` without a period, so no
  thread is involved); it reads the check counter. An iteration's connect
  phase may overrun the budget by the checks of one extension; that overrun
  is itself deterministic.

Why OMPL and not mplib's ``OMPLPlanner``: mplib 0.2.1 bounds its RRTConnect
only by ``time=``, so on a loaded machine a query that succeeds idle returned
"Approximate solution".
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from enum import Enum

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from .collision import CollisionWorld

__all__ = ["RRTResult", "RRTStatus", "rrt_connect", "ompl_seed"]


class RRTStatus(Enum):
    """How an RRT-Connect run ended."""

    FOUND = "found"
    BUDGET = "budget"  # the budget of collision checks is spent: no path
    SAFETY_TIMEOUT = "safety_timeout"  # the CPU-time safety net fired: no answer


@dataclass(frozen=True, eq=False)
class RRTResult:
    """The outcome of one run: the path (rows of joint values, start and goal included) if found,
    and the work done (``checks``: collision checks)."""

    status: RRTStatus
    path: np.ndarray | None
    checks: int
    seconds: float


def ompl_seed(seed: int, attempt: int = 0) -> int:
    """The OMPL seed of attempt ``attempt`` of a query seeded ``seed`` (OMPL ignores 0)."""
    return 1 + (int(seed) * 7919 + int(attempt)) % 2_000_000_000


def _set_ompl_seed(seed: int) -> None:
    """Re-seed OMPL's seed generator; its "generation already started" error is expected here."""
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    try:
        ou.RNG.setSeed(int(seed))
    finally:
        ou.setLogLevel(level)


def rrt_connect(world: CollisionWorld, arm: str, start: np.ndarray, goal: np.ndarray, *, seed: int,
                budget: int, step: float, safety_time: float, rrt_range: float = 0.0) -> RRTResult:
    """An RRT-Connect path of ``arm`` from ``start`` to ``goal`` in ``world`` (as it is configured).

    :param world: the collision world; its other joints, objects and allowed contacts stay as they
        are, the arm's joints are restored to ``start`` afterwards.
    :param arm: the manipulator (its joints and limits come from ``world.robot.arm(arm)``).
    :param seed: OMPL seed (> 0, see :func:`ompl_seed`).
    :param budget: collision checks after which the run gives up (``RRTStatus.BUDGET``).
    :param step: largest joint-space distance (Euclidean, radians) between two checked states of an edge.
    :param rrt_range: RRT extension length (radians); 0 lets OMPL choose (a fifth of the space's extent).
    :param safety_time: safety net in CPU seconds of the calling thread; when it fires the result is ``SAFETY_TIMEOUT``.
    """
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_WARN)  # OMPL's info and debug lines would go to stdout
    try:
        return _run(world, arm, start, goal, seed, budget, step, rrt_range, safety_time)
    finally:
        ou.setLogLevel(level)
        world.set_arm_q(arm, start)


def _run(world: CollisionWorld, arm: str, start: np.ndarray, goal: np.ndarray, seed: int, budget: int,
         step: float, rrt_range: float, safety_time: float) -> RRTResult:
    t0 = time.perf_counter()
    m = world.robot.arm(arm)
    dof = m.dof
    _set_ompl_seed(seed)
    space = ob.RealVectorStateSpace(dof)
    bounds = ob.RealVectorBounds(dof)
    for i, (lo, hi) in enumerate(zip(m.lower, m.upper)):
        bounds.setLow(i, float(lo))
        bounds.setHigh(i, float(hi))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    idx = world.arm_indices(arm)
    full = world.full_q()
    model, planning = world.model, world.world
    checks = 0

    def valid(state: ob.State) -> bool:
        nonlocal checks
        checks += 1
        for k in range(dof):
            full[idx[k]] = state[k]
        model.set_qpos(full, True)
        return not planning.is_state_colliding()

    si.setStateValidityChecker(valid)
    si.setStateValidityCheckingResolution(min(1.0, step / space.getMaximumExtent()))
    si.setup()
    a, b = si.allocState(), si.allocState()
    for k in range(dof):
        a[k], b[k] = float(start[k]), float(goal[k])
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(a, b)
    planner = og.RRTConnect(si)
    if rrt_range > 0:
        planner.setRange(rrt_range)
    planner.setProblemDefinition(pdef)
    planner.setup()
    deadline = time.thread_time() + safety_time
    timed_out = False

    def stop() -> bool:
        nonlocal timed_out
        if checks >= budget:
            return True
        if time.thread_time() > deadline:
            timed_out = True
            return True
        return False

    planner.solve(ob.PlannerTerminationCondition(stop))
    seconds = time.perf_counter() - t0
    if pdef.hasExactSolution():
        sol = pdef.getSolutionPath()
        path = np.array([[sol.getState(i)[k] for k in range(dof)] for i in range(sol.getStateCount())])
        return RRTResult(RRTStatus.FOUND, path, checks, seconds)
    return RRTResult(RRTStatus.SAFETY_TIMEOUT if timed_out else RRTStatus.BUDGET, None, checks, seconds)
