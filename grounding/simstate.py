"""Values of the simulated grounding: the planning state, operation outcomes, settings, timing.

A :class:`SimState` is what the simulated world looks like between two
operations: object poses and joint values, the robot's joint values, what each
hand holds. It is immutable, so the grounding engine keeps one per plan step
and undoes a step's effects by going back to the state before it.

An :class:`OpOutcome` is the value an operation returns (convention 6:
expected failures are values): ``ok`` or failed with a
:class:`~grounding.reasons.Reason` (kind ``no_ik``, ``collision`` with the pair,
``no_path``, ...; the sentence is rendered from it), the state afterwards and the :class:`Segment` pieces needed to
execute it later in the physics.
"""

from __future__ import annotations

import contextlib
import math
import time
import typing
from dataclasses import dataclass, field, fields, replace
from types import MappingProxyType
from typing import Any, Iterator, Mapping

import numpy as np

from kb.errors import GroundingError
from kb.physical import CONTACT_TOLERANCE, TOLERANCE_RANGE
from kb.pose import Pose

from .reasons import Reason

__all__ = ["Held", "OpContext", "OpOutcome", "Segment", "Settings", "SimState", "Stats", "Work"]


def _frozen(m: Mapping[str, Any]) -> Mapping[str, Any]:
    return MappingProxyType(dict(m))


@dataclass(frozen=True)
class Held:
    """What a hand holds: ``link`` of ``obj`` at ``relative`` (the link's pose in the tool frame).

    ``fixed`` objects (static, e.g. a dispenser's pump on a fixed body) do not
    ride with the hand: the hand follows the link instead.
    """

    obj: str
    link: str
    relative: Pose
    grasp: str = ""
    fixed: bool = False


@dataclass(frozen=True)
class SimState:
    """The simulated world at one moment (immutable; see :meth:`replace`)."""

    poses: Mapping[str, Pose]
    joints: Mapping[str, Mapping[str, float]]
    robot: Mapping[str, float]
    held: Mapping[str, Held] = field(default_factory=dict)
    reach: Mapping[str, str] = field(default_factory=dict)  # arm -> object it last moved to
    removed: frozenset[str] = frozenset()

    def __post_init__(self) -> None:
        object.__setattr__(self, "poses", _frozen(self.poses))
        object.__setattr__(self, "joints", _frozen({k: _frozen(v) for k, v in self.joints.items()}))
        object.__setattr__(self, "robot", _frozen({k: float(v) for k, v in self.robot.items()}))
        object.__setattr__(self, "held", _frozen(self.held))
        object.__setattr__(self, "reach", _frozen(self.reach))

    def replace(self, **changes: Any) -> "SimState":
        """A copy with some fields changed."""
        return replace(self, **changes)

    def pose(self, obj: str) -> Pose:
        """World pose of an object; :class:`GroundingError` if it is not in the simulation."""
        if obj not in self.poses or obj in self.removed:
            raise GroundingError(f"no object {obj!r} in the simulation (objects: {', '.join(sorted(self.poses))})")
        return self.poses[obj]

    def joint_values(self, obj: str) -> dict[str, float]:
        return dict(self.joints.get(obj, {}))

    def holder(self, obj: str) -> list[str]:
        """The arms holding ``obj`` (in name order)."""
        return sorted(a for a, h in self.held.items() if h.obj == obj)

    def holding(self, arm: str) -> tuple[str, str] | None:
        """``(object, grasp name)`` held by ``arm``, as a body's context reads it."""
        h = self.held.get(arm)
        return None if h is None else (h.obj, h.grasp)

    def moved(self, other: "SimState", tol: float = 1e-6) -> list[str]:
        """Objects whose pose or joint values differ between ``other`` and this state."""
        out = []
        for name, pose in self.poses.items():
            old = other.poses.get(name)
            jv, ojv = self.joints.get(name, {}), other.joints.get(name, {})
            if old is None or max(pose.distance(old)) > tol or any(abs(jv[k] - ojv.get(k, jv[k])) > tol for k in jv):
                out.append(name)
        return sorted(out)


@dataclass(frozen=True, eq=False)
class Segment:
    """One piece of a grounded step to execute in the physics, in order.

    ``kind``: ``path`` (``paths`` per arm, rows of 7 joint values), ``hand``
    (finger opening ``value``), ``squeeze`` (force ``value``; 0 = back to the
    holding grip), ``bind`` / ``release`` (``obj``, ``link``, ``fixed``),
    ``remove`` (``obj`` leaves the world).
    """

    kind: str
    arms: tuple[str, ...] = ()
    paths: Mapping[str, np.ndarray] = field(default_factory=dict)
    value: float = 0.0
    obj: str = ""
    link: str = "base"
    fixed: bool = False
    op: str = ""  # the operation it comes from

    KINDS = ("path", "hand", "squeeze", "bind", "release", "remove")

    def __post_init__(self) -> None:
        if self.kind not in self.KINDS:
            raise GroundingError(f"segment kind {self.kind!r} must be one of {', '.join(self.KINDS)}")


@dataclass(frozen=True, eq=False)
class OpOutcome:
    """The value an operation returns: ok or why not, the state after it, what to execute."""

    ok: bool
    state: SimState
    why: Reason | None = None  # why it failed, as data (the sentence is ``reason``)
    segments: tuple[Segment, ...] = ()
    manipulator: str = ""
    obj: str = ""  # the object the failed operation was about (for failure facts)

    @property
    def reason(self) -> str:
        """Why it failed, as a sentence rendered from :attr:`why` (``""`` when it did not)."""
        return self.why.text() if self.why is not None else ""

    @classmethod
    def failed(cls, state: SimState, why: Reason, manipulator: str = "", obj: str = "") -> "OpOutcome":
        return cls(False, state, why, (), manipulator, obj)

    def failed_as(self, state: SimState, manipulator: str, obj: str = "") -> "OpOutcome":
        """This failure, reported for ``manipulator`` and ``obj`` from ``state`` (its reason kept; the reason's
        own arm and object, where it names none, become ``manipulator`` and ``obj``)."""
        assert self.why is not None, "failed_as on a successful outcome"
        why = replace(self.why, arm=self.why.arm or manipulator, obj=self.why.obj or obj)
        return OpOutcome(False, state, why, (), manipulator, obj)


@dataclass(frozen=True)
class Settings:
    """How grounding works; a ``dict`` of the same names (``place_samples`` etc.) configures it.

    :param filter_first: before any motion planning of an alternative, check the goal
        configurations of all its operations (IK + collision check); the motions are then
        planned to exactly those configurations. Off: each operation finds its goal (the same
        collision-free IK) and plans its motion as it comes, so an alternative whose last goal
        is unreachable has its first motions planned for nothing.
    :param place_samples: placement samples per ``place`` call (the paper's three).
    :param max_attempts: bound on the alternatives simulated per plan (the bodies' alternatives: a mobile robot's
        base poses for one alternative, at most ``stance_tries``, count once).
    :param ik_attempts: CLIK restarts per IK query; ``best_of``: solutions compared for comfort.
    :param ik_retries: with ``filter_first``, how many other IK solutions of a ``plan_to`` goal are tried
        when a straight motion of the same arm right after it (an approach, a descent, a lift) fails
        from the one chosen (:meth:`grounding.robot.Robot.simulate`); 0: none.
    :param cartesian_reach: a ``plan_to`` whose goal is nearer than this (metres, and within
        ``cartesian_angle`` degrees) moves in a straight line instead of planning a path.
    :param motion_budget: collision checks an RRT-Connect attempt may spend before a motion query
        counts as having no path: the work bound that makes results independent of the machine's
        speed. Measured (0.5 rad extensions): successful plans of the paper's scenes, seeds 0-5, used
        a median of about 300 checks and at most 6,881; the hard query of ``test_engine_robot``
        (closed fingers just beside a bottle) 1,126-17,591 by seed. A failed plan costs the budget
        (about 0.6 s at 60 µs a check).
    :param motion_safety_time: safety net per RRT-Connect attempt, in CPU seconds of the planning thread. It never decides an
        attempt: when it fires the run stops with an error (:class:`grounding.sim.motion.MotionSafetyTimeout`).
    :param execute: execute the plan in a physics scene after grounding.
    :param deviation: largest accepted distance (m) between simulated and executed object poses.
    :param faults: probability of each seeded execution fault (a slip per grasp, a displacement per step).
    :param max_recoveries: bound on recoveries from deviations seen by execution monitoring.
    :param contact_tolerance: metres of gap or overlap that still count as contact when a loaded
        world is checked for being physically possible (:mod:`kb.physical`; the robot at its start
        configuration is checked when grounding starts).
    :param physics: the physics that executes a grounded plan, a name of :data:`grounding.physics.PHYSICS`
        (``fine``: 480 Hz and SAPIEN's default solver; ``fast``: 120 Hz; ``quick``, the default: 60 Hz).
        Monitored step-by-step execution (``faults``, ``monitor``) keeps ``fine``.
    :param park_away: an idle arm parked at its home and still in the way is parked at a rest pose away
        from the other arm's goal (:meth:`grounding.robot.Robot.simulate`); off: at its home only, as before
        rest poses existed (to compare, and to meet an arm that stays in the way).
    :param look_ahead: with ``filter_first`` and ``seeding: per_call``, before an alternative's motions are
        planned, check the goal configurations of the next step's alternatives from the state it leaves
        (:mod:`grounding.lookahead`); when none passes, its motions are not planned (the same attempts and
        outcomes, fewer motion plans). Off: every alternative that passes its goals has its motions planned.
    :param seeding: where grounding's random draws come from, one of :data:`grounding.seeding.SEEDINGS`:
        ``per_call`` (the default) one generator per call of a step's body, from the run seed, the replan
        number, the step's index and how often its body was called; ``per_alternative`` one per
        alternative, from the run seed and the alternative's identity (:mod:`grounding.seeding`).
    """

    filter_first: bool = True
    place_samples: int = 3
    max_attempts: int = 60
    ik_attempts: int = 40
    best_of: int = 4
    ik_retries: int = 3
    cartesian_reach: float = 0.16
    cartesian_angle: float = 30.0
    motion_budget: int = 10_000
    motion_safety_time: float = 60.0
    execute: bool = True
    deviation: float = 0.02
    #: probability of each seeded execution fault (:mod:`grounding.faults`); 0: none
    faults: float = 0.0
    #: how often a run recovers from a deviation seen in execution (replan from the observed state)
    max_recoveries: int = 3
    #: gaps and overlaps up to this many metres count as contact in the physical checks of a world
    contact_tolerance: float = CONTACT_TOLERANCE
    physics: str = "quick"
    seeding: str = "per_call"
    park_away: bool = True
    look_ahead: bool = True

    @classmethod
    def from_dict(cls, values: Mapping[str, Any] | None) -> "Settings":
        """Settings from a dict, every entry checked first (:func:`grounding.bodies.registry.check_settings`:
        a known name, its type and its range from :data:`SETTING_RANGES`); the names that are not grounding's
        are kept for the bodies.

        :raises GroundingError: for an unknown name or a value of the wrong type or out of range.
        """
        from .bodies.registry import check_settings

        check_settings(values or {})
        names = {f.name for f in fields(cls)}
        known = {k: v for k, v in (values or {}).items() if k in names}
        try:
            made = cls(**known)
        except TypeError as e:  # pragma: no cover - only keyword names reach here
            raise GroundingError(f"bad grounding settings: {e}") from None
        hints = typing.get_type_hints(cls)
        for f in fields(cls):
            check_setting(f.name, hints[f.name], getattr(made, f.name))
        return made


#: THE table of every numeric setting's range — grounding's (:class:`Settings`), the run's
#: (``slip_probability``, ...) and the bodies' (:func:`grounding.bodies.registry.declare_setting` adds
#: theirs): (lowest, highest, whether the lowest is allowed, what it takes in words). Every bound is
#: finite: a count bounds work (a run's outcome never depends on how long an absurd count would take),
#: a length lies in a physical range.
SETTING_RANGES: dict[str, tuple[float, float, bool, str]] = {
    "place_samples": (1, 1_000, True, "a positive whole number of samples, at most 1000"),
    "max_attempts": (1, 10_000, True, "a positive whole number of alternatives, at most 10000"),
    "ik_attempts": (1, 1_000, True, "a positive whole number of restarts, at most 1000"),
    "best_of": (1, 1_000, True, "a positive whole number of solutions, at most 1000"),
    "ik_retries": (0, 100, True, "a whole number of other IK solutions, 0 or more, at most 100"),
    "cartesian_reach": (0, 10, True, "a number of metres, 0 or more, at most 10"),
    "cartesian_angle": (0, 180, True, "a number of degrees from 0 to 180"),
    "motion_budget": (1, 10_000_000, True, "a positive whole number of collision checks, at most 10000000"),
    "motion_safety_time": (0, 86_400, False, "a positive number of seconds, at most 86400 (a day)"),
    "deviation": (0, 10, False, "a positive number of metres, at most 10"),
    "faults": (0, 1, True, "a probability from 0 to 1"),
    "max_recoveries": (0, 1_000, True, "a whole number of recoveries, 0 or more, at most 1000"),
    "slip_probability": (0, 1, True, "a probability from 0 to 1"),
    "displace_probability": (0, 1, True, "a probability from 0 to 1"),
    "max_faults": (0, 10_000, True, "a whole number of faults, 0 or more, at most 10000"),
    "contact_tolerance": TOLERANCE_RANGE,
}


def check_setting(name: str, kind: type, value: Any) -> None:
    """``value`` has the setting's type (a flag, a whole number, a number, a text) and lies in
    :data:`SETTING_RANGES`.

    :raises GroundingError: naming the setting, what it takes and the value given.
    """
    if kind is bool:
        if not isinstance(value, bool):
            raise GroundingError(f"setting {name} must be true or false, got {value!r}")
        return
    if kind is str:
        if not isinstance(value, str):
            raise GroundingError(f"setting {name} must be a text, got {value!r}")
        return
    if name not in SETTING_RANGES:  # pragma: no cover - declare_setting refuses a number without a range
        raise GroundingError(f"setting {name} has no range in SETTING_RANGES")
    low, high, low_ok, what = SETTING_RANGES[name]
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    whole = isinstance(value, int) or kind is float
    if not (number and whole and (value > low or low_ok and value == low) and value <= high):
        raise GroundingError(f"setting {name} must be {what}, got {value!r}")


_check_setting = check_setting


@dataclass(frozen=True)
class Work:
    """The work of one query that is bounded by work (an RRT-Connect motion plan): its outcome
    (a :class:`~grounding.sim.motion.MotionStatus` value), the units spent (collision checks) and
    the seconds it took."""

    kind: str
    outcome: str
    units: int
    seconds: float


class Stats:
    """Time and count per kind of geometric query (``ik``, ``collision``, ``motion``, ...).

    Nested timers are exclusive: time spent in a collision check inside an IK
    query counts as collision time, not IK time. ``work`` lists the queries
    bounded by a budget of work (:class:`Work`); ``counts["motion_checks"]``
    adds up their units.
    """

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self.counts: dict[str, int] = {}
        self.samples: dict[str, list[float]] = {}
        self.work: list[Work] = []
        self._stack: list[list[float]] = []

    def record_work(self, kind: str, outcome: str, units: int, seconds: float) -> None:
        """Record one work-bounded query (``kind`` ``motion``: its units count as ``motion_checks``)."""
        self.work.append(Work(kind, outcome, int(units), float(seconds)))
        key = f"{kind}_checks"
        self.counts[key] = self.counts.get(key, 0) + int(units)

    @contextlib.contextmanager
    def timing(self, kind: str) -> Iterator[None]:
        """Time a query of ``kind`` (exclusive of nested timings)."""
        t0 = time.perf_counter()
        self._stack.append([0.0])
        try:
            yield
        finally:
            inner = self._stack.pop()[0]
            total = time.perf_counter() - t0
            own = total - inner
            self.seconds[kind] = self.seconds.get(kind, 0.0) + own
            self.counts[kind] = self.counts.get(kind, 0) + 1
            self.samples.setdefault(kind, []).append(own)
            if self._stack:
                self._stack[-1][0] += total

    def add(self, kind: str, seconds: float, count: int = 1) -> None:
        """Add time measured elsewhere."""
        self.seconds[kind] = self.seconds.get(kind, 0.0) + seconds
        self.counts[kind] = self.counts.get(kind, 0) + count


@dataclass(frozen=True)
class OpContext:
    """Per-operation inputs: the random source, whether only goals are checked, the grasp chosen."""

    rng: np.random.Generator
    dry: bool = False
    grasp: str = ""
    consumed: tuple[str, ...] = ()  # objects the alternative takes out of the world (a ribbon being cut)
    #: shared by the goal-check pass and the planning pass of one operation: the goal configuration
    #: found first is the one planned to, so both passes see the same states
    memo: dict[str, np.ndarray] = field(default_factory=dict)
    pregrasp: bool = False  # a closing move_hand that a narrower one follows: the fingers must stay clear
    #: a planning pass without its RRT-Connect queries (they end where their goal is): every straight line and
    #: check planned as in the full pass, for an alternative whose motions are left unplanned (grounding.lookahead)
    lines: bool = False
