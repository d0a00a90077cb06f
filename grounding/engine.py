"""The backtracking grounder: a symbolic plan's steps, grounded one alternative at a time.

For step *i* the engine asks the step's template body for its next
alternative (a grasp, a placement sample) given the step's *object history*
(the labels it tried), and the robot simulates the alternative's operations
from the state before the step. On failure the step's next alternative is
tried; when the body has none left, the engine goes back to the latest earlier
step that still has one — the states before each step are kept, so going back
undoes the later steps' effects — and continues forward from there. A step
entered anew (after an earlier step changed) starts with a fresh history,
so a re-entered ``place`` gets its three samples again. The total number of
the bodies' alternatives simulated is bounded (``Settings.max_attempts``).

With the setting ``culprit_jump`` (off by default), going back skips steps
when the failure says which earlier step caused it
(:func:`_culprit`): when every alternative a step tried since it was entered
collided with one object that an earlier step of the plan moved, the engine
goes back to the latest step that moved it (the placement of the blocker
the target's placements all hit) instead of the step just before (another
grasp of the target, which leaves the blocker where it is); the steps between
are entered anew from there. Alternatives of those steps under the old
outcome of the step gone back to are not tried: a search order for the
attempt budget, not a proof (on ``blocked``, justin seeds 8 and 10 spent the
60 attempts on the target's grasps while the blocker's spot was in the way).
It is off by default because together with the room kept for later blocks
(:mod:`grounding.bodies.room`) it cost more than it gave on the TAMP table:
``packed-uniform`` PR2 seeds 3, 5, 7, 17 and Panda seed 3 used up their budget
with it, against ``blocked`` justin seeds 8 and 10 solved (docs/tamp.md).

Each alternative is simulated at its *stances* (:class:`grounding.base.Stances`):
where the robot stands, and on a mobile robot then base poses around its
first target, each an attempt of its own (``params``: ``base``, ``stance``,
``of``) and bounded in number per alternative (``stance_tries``). A stance
that fails moves on to the next; going back to a step asks the body for its
next alternative (with ``stance_backtrack``, the current alternative's
remaining stances come first). An
alternative that failed at every stance has one failure
(:meth:`~grounding.base.Stances.failure`), and the step's failure is derived
from those, one per alternative, as on a robot that stands still.

Determinism: every random draw comes from a generator derived from the run
seed, in one of two ways (the setting ``seeding``). ``per_call``, the default:
the body and the robot get one generator each per call of the step's body,
from the run seed, the replan number, the step's index and how often its body
was called. ``per_alternative``: from the identity of what is drawn for
(:mod:`grounding.seeding`): a body's from its step (template, arguments,
which occurrence of that step in the plan) and the alternatives chosen at the
steps before it, the robot's for one alternative from the step and the
alternative's key (a grasp's name, a placement's spot); not from the replan
number nor from how often a step was entered, so removing, adding or
reordering one alternative moves no other alternative's geometry, and an
alternative tried again from the same state goes the same way (in another
plan, in the next run). Either way the same world, plan, seed and settings
give the same attempts.

An alternative that failed before in this run on geometry that has not
changed since (the filter pass's IK and collision checks: the same step's
objects, every object a failed check named, the hands' loads and the joints
the alternative does not move all as they were) is not simulated again: its
failure is taken over (:mod:`grounding.repeats`; the attempt counts and says
``repeats`` in its ``params``). Backtracking re-enters a ``pick`` after a
``place`` ran out of samples and asks for the same grasps again.

Before an alternative's motions are planned, the next step's alternatives are checked at their goals from
where it ends (:mod:`grounding.lookahead`, the setting ``look_ahead``): when none passes there, and its
straight lines and checks do, its RRT-Connect queries are not planned (``params``: ``motion: not planned``);
the next step's attempts then take over the failures found, so every attempt is as with every motion planned.

A failed attempt that had planned motions before its failed operation
(the filter pass plans none) keeps them as its ``motion``
(:func:`grounding.keyframes.attempt_motion`), for the first
:data:`MAX_ATTEMPT_MOTIONS` such attempts of a run: the trace stays bounded.

A motion query stopped by its wall-clock safety net
(:class:`~grounding.sim.motion.MotionSafetyTimeout`) has no answer, so it is
neither a failed alternative nor a reason to backtrack: it aborts the
grounding (the exception propagates, naming the step and alternative), and no
failure fact is derived from it.

When the plan has no geometric alternative left, :class:`GroundingResult`
names the failure: the deepest step reached (the first that never
succeeded), the manipulator whose operations failed there most often and the
object they were about — what the reasoner writes as
``(unreachable ?o ?m)``. The failure is data (:class:`Failure`), all of it
derived from the :class:`~grounding.reasons.Reason` each failed operation
returned: the last failure itself (``cause``), the commonest coarse kind
(:attr:`Reason.family <grounding.reasons.Reason.family>`: ``no_ik``, ``collision``,
``no_path``, ``out_of_reach``, ...), the commonest colliding pair, the
obstacles the step's alternatives hit, every alternative tried with its own
reason (:func:`fact_reason`), and the world instances the failure depends on;
:meth:`Failure.record` turns it into the :class:`kb.FailureRecord` the world
stores with a geometry fingerprint.
"""

from __future__ import annotations

import logging
from collections import Counter
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from kb import FailureReason, FailureRecord, KnowledgeBase, TriedAlternative
from kb.errors import GroundingError, OntologyError, PragmataError

from .base import StanceSettings, Stances, base_params
from .bodies import BodyContext, LaterStep, resolve
from .bodies.registry import declare_setting
from .lookahead import LookAhead
from .ops import Alternative
from .reasons import Reason
from .repeats import RepeatedFailures
from .robot import Robot, Simulation
from .seeding import derive
from .sim.motion import MotionSafetyTimeout
from .simstate import Segment, SimState
from .trace import Attempt

#: failed attempts per run whose planned motion (what they planned before the failed operation) the trace keeps
MAX_ATTEMPT_MOTIONS = 32

#: failure kinds that say nothing about the world's geometry: no failure fact is written for them
NO_FACT_KINDS = ("no_grasp_fits", "knowledge")

__all__ = ["ChosenStep", "Failure", "Grounder", "GroundingResult", "StepSpec", "fact_reason"]

log = logging.getLogger(__name__)

Progress = Callable[[str], None]


@dataclass(frozen=True)
class StepSpec:
    """One plan step as grounding needs it: template, its body and action name, the arguments, and the objects
    it moves (read by the reasoner from its action's effects: :func:`reasoner.obstacles.moved_objects`)."""

    template: str
    body: str
    action: str
    args: tuple[str, ...]
    moves: tuple[str, ...] = ()

    def __str__(self) -> str:
        return " ".join((self.template, *self.args))


def _obstacle(pair: tuple[str, str], objects: set[str]) -> str:
    """The world instance a colliding pair names (``cubby`` for ``cubby/roof``; the second member first)."""
    return next((x.split("/")[0] for x in reversed(pair) if x.split("/")[0] in objects), "")


def _numbers(reason: Reason) -> tuple[tuple[str, float], ...]:
    """The measured value of a reason, named: ``distance`` (``too_far``) or ``opening`` (a pre-grasp)."""
    if reason.value is None:
        return ()
    return (("distance" if reason.kind == "too_far" else "opening", reason.value),)


def fact_reason(reason: Reason, objects: set[str]) -> FailureReason:
    """What a failure fact stores of an operation's :class:`~grounding.reasons.Reason`: its coarse kind
    (:attr:`~grounding.reasons.Reason.family`), sentence, colliding pair, the obstacle (the world instance
    in ``objects`` the pair names), its measured value and the other arm in the way (``Reason.blocker``)."""
    obstacle = _obstacle(reason.pair, objects) if reason.pair is not None else ""
    return FailureReason(reason.family, reason.text(), reason.pair or (), obstacle, _numbers(reason), reason.blocker)


@dataclass(frozen=True)
class Failure:
    """Why a whole plan has no geometric grounding: the object and manipulator concerned, as data.

    Everything here is derived from the :class:`~grounding.reasons.Reason` values the
    operations returned (the attempts' :attr:`~grounding.trace.Attempt.why`); nothing is
    parsed back from a sentence.

    :param step: the failed step's index (0-based).
    :param reason: the sentence for people (it quotes the last failure, :attr:`cause`).
    :param tried: a one-line summary of every attempt of the plan (for the trace).
    :param cause: the last failure of the blamed manipulator at that step, as data (``None``
        when the step had no alternative at all).
    :param kind: the commonest coarse kind (:attr:`Reason.family <grounding.reasons.Reason.family>`,
        ``kb.records.REASON_KINDS``) of the step's failed alternatives; ``no_alternative`` if none was
        tried; ``no_grasp_fits`` when no grasp of the object fits the hand (the body's reason, ``cause``;
        grounding stops there, and no fact is written for it). ``pair``: the commonest colliding pair when ``kind`` is ``collision``.
    :param alternatives: the alternatives tried at the failed step, each with its own reason.
    :param obstacles: world objects the failed alternatives collided with.
    :param depends_on: world instances whose poses the failure was derived from (the step's
        arguments and the obstacles).
    """

    obj: str
    manipulator: str
    step: int
    template: str
    reason: str
    tried: str
    cause: Reason | None = None
    kind: str = "other"
    pair: tuple[str, str] | None = None
    alternatives: tuple[TriedAlternative, ...] = ()
    obstacles: tuple[str, ...] = ()
    depends_on: tuple[str, ...] = ()
    #: objects the step's body found in the way when it had no alternative (a surface with no free spot)
    in_the_way: tuple[str, ...] = ()
    #: the attempt budget (``Settings.max_attempts``) ran out before the alternatives did: what failed
    #: says nothing about what is possible, so no failure fact may be written from it
    exhausted: bool = False

    @property
    def fact(self) -> tuple[str, str, str]:
        return ("unreachable", self.obj, self.manipulator)

    @property
    def writes_fact(self) -> bool:
        """Whether the reasoner records this failure as a fact: not for the kinds of :data:`NO_FACT_KINDS`
        (no grasp fits the hand, missing knowledge), which say nothing about the world's geometry, nor when
        the attempt budget ran out before the alternatives did."""
        return self.kind not in NO_FACT_KINDS and not self.exhausted

    def record(self, *, seed: int | None = None, run: str = "") -> FailureRecord:
        """The failure fact ``(unreachable obj manipulator)`` with its provenance, for :meth:`kb.World.add_failure`."""
        numbers = _numbers(self.cause) if self.cause is not None and self.cause.family == self.kind else ()
        reason = FailureReason(self.kind, self.reason, self.pair or (), self.obstacles[0] if self.obstacles else "",
                               numbers, self.cause.blocker if self.cause is not None else "")
        return FailureRecord(self.fact[0], self.fact[1:], reason, self.alternatives, self.depends_on, self.step + 1,
                             self.template, run, seed)

    def to_json(self) -> dict[str, Any]:
        return {"fact": f"(unreachable {self.obj} {self.manipulator})" if self.writes_fact else "", "object": self.obj,
                "manipulator": self.manipulator, "step": self.step, "template": self.template,
                "reason": self.reason, "kind": self.kind, "pair": list(self.pair) if self.pair else None,
                "obstacles": list(self.obstacles), "in_the_way": list(self.in_the_way), "tried": self.tried,
                "cause": self.cause.to_json() if self.cause is not None else None, "exhausted": self.exhausted}


@dataclass(frozen=True, eq=False)
class ChosenStep:
    """The alternative that grounded a step in the successful chain, with what to execute."""

    step: int
    attempt: str
    alternative: Alternative
    segments: tuple[Segment, ...]
    #: the simulated state after the step (what execution monitoring expects)
    after: SimState | None = None


@dataclass(frozen=True, eq=False)
class GroundingResult:
    """The grounding of one plan: success with the chosen alternatives, or the failure."""

    success: bool
    attempts: tuple[Attempt, ...]
    backtracks: int
    final: SimState
    chosen: tuple[ChosenStep, ...] = ()
    failure: Failure | None = None
    message: str = ""


declare_setting("culprit_jump", bool, False, "going back from a step whose every alternative collided with one "
                "object an earlier step moved goes to that step, skipping the steps between (a search order)")


def _culprit(states: Sequence[SimState | None], i: int, tried: Sequence[TriedAlternative]) -> tuple[int, str] | None:
    """The earlier step to go back to when step ``i`` has no alternative left, if not the one before it.

    When every alternative ``tried`` at step ``i`` (since it was last entered) collided with one and the same
    object that an earlier step of the plan moved, what step ``i`` needs is another outcome of the latest step
    that moved it (the placement of an obstacle the plan put in the way), not another alternative of the steps
    between: ``(that step, the object)``. ``None`` when some alternative failed otherwise, on an object the plan
    did not move or on another object too (on the Panda's packed plate, whose placements hit b1, b2 and b3, the
    next grasp of the block in hand is what works), or when that step is the one before ``i``.
    """
    hit = {t.reason.obstacle if t.reason is not None and t.reason.kind == "collision" else "" for t in tried}
    if len(hit) != 1 or "" in hit:  # several objects hit (a crowded surface): the steps between may matter
        return None
    (x,) = hit
    steps = [j for j in range(i) if x in _moved(states, j)]
    return None if not steps or steps[-1] >= i - 1 else (steps[-1], x)


def _moved(states: Sequence[SimState | None], j: int) -> list[str]:
    """The objects step ``j`` moved (its state before and after)."""
    before, after = states[j], states[j + 1]
    return [] if before is None or after is None else after.moved(before)


class Grounder:
    """Grounds plans for one run: attempt ids count per action name across all its plans.

    :param kb: the knowledge base the bodies read.
    :param robot: the robot simulating the operations.
    :param seed: the run seed.
    :param body_settings: settings handed to every body (``place_samples``, ...).
    :param progress: called with a line of text per attempt and backtrack.
    """

    def __init__(self, kb: KnowledgeBase, robot: Robot, *, seed: int = 0,
                 body_settings: Mapping[str, Any] | None = None, progress: Progress | None = None) -> None:
        self.kb = kb
        self.robot = robot
        self.seed = int(seed)
        self.body_settings = dict(body_settings or {})
        self.body_settings.setdefault("place_samples", robot.settings.place_samples)
        self.stance = StanceSettings.from_settings(self.body_settings)  # where a mobile base may stand
        self.progress = progress or (lambda text: None)
        self.counters: Counter[str] = Counter()
        self.motions_kept = 0  # failed attempts whose planned motion the trace holds (:data:`MAX_ATTEMPT_MOTIONS`)

        #: filter-pass failures of this run, taken over where their geometry is unchanged (:mod:`grounding.repeats`)
        self.repeats = RepeatedFailures({a: robot.model.arm(a).joints for a in robot.model.arms})
        #: the next step's goals checked before an alternative's motions are planned (:mod:`grounding.lookahead`)
        self.ahead = LookAhead(robot, self.repeats, kb, self.body_settings, self.seed)

    def _rng(self, replan: int, step: int, call: int, which: int) -> np.random.Generator:
        """The generator of ``seeding: per_call``: of the body (``which`` 0) or the robot (1) at one call."""
        return np.random.default_rng([self.seed, replan, step, call, which])

    @staticmethod
    def _step_keys(steps: Sequence[StepSpec]) -> list[tuple[str, int]]:
        """Each step's identity for seeding: its text and which occurrence of that text in the plan it is."""
        seen: Counter[str] = Counter()
        out = []
        for s in steps:
            out.append((str(s), seen[str(s)]))
            seen[str(s)] += 1
        return out

    def ground(self, steps: Sequence[StepSpec], start: SimState, *, replan: int = 0) -> GroundingResult:
        """Ground ``steps`` from ``start`` with backtracking (see the module docstring).

        :param replan: which plan of the run this is (the draws of ``seeding: per_call`` depend on it).
        :raises GroundingError: when a body raises or returns something other than an
            alternative, or an operation meets bad input — naming the template and step.
        :raises MotionSafetyTimeout: when a motion query hits the safety net (see the module docstring).
        """
        n = len(steps)
        self.ahead.reset()
        bodies = [resolve(s.body, template=s.template) for s in steps]
        states: list[SimState | None] = [start] + [None] * n
        histories: list[list[str] | None] = [None] * n
        keys = self._step_keys(steps)
        later = [tuple(LaterStep(s.template, s.args, frozenset(s.moves)) for s in steps[k + 1:]) for k in range(n)]
        per_alternative = self.robot.settings.seeding == "per_alternative"
        calls = [0] * n  # body calls per step (the generators of ``seeding: per_call``)
        ever_ok = [False] * n
        active: list[str | None] = [None] * n
        chosen: list[ChosenStep | None] = [None] * n
        failed: list[list[tuple[str, str, str, str]]] = [[] for _ in range(n)]
        causes: list[list[Reason | None]] = [[] for _ in range(n)]
        attempts: list[Attempt] = []
        in_the_way: list[list[str]] = [[] for _ in range(n)]
        # per step: the current alternative's stances (where it stands, then a mobile base's poses), the
        # alternative, its attempts' ids; and every alternative that failed at every stance, with its failure
        stances: list[Stances | None] = [None] * n
        current: list[Alternative | None] = [None] * n
        ids: list[list[str]] = [[] for _ in range(n)]
        given: list[list[TriedAlternative]] = [[] for _ in range(n)]
        entered = [0] * n  # per step: how many failed alternatives it had when it was last entered
        backtracks = 0
        budget = self.robot.settings.max_attempts
        alternatives = 0  # the bodies' alternatives simulated: the budget counts these (their stances: StanceSettings)
        exhausted = False
        unplanned = [False] * n  # steps whose chosen alternative has no motions planned (grounding.lookahead)
        s = self.robot.settings
        looks = s.look_ahead and s.filter_first and not per_alternative and not self.robot.model.mobile

        def ahead(i: int) -> Callable[[SimState], bool] | None:
            """Step ``i``'s look-ahead: whether the motions of its alternative are worth planning."""
            if not looks or i + 1 >= n:
                return None
            nxt = steps[i + 1]
            return self.ahead.planner(i + 1, nxt.template, nxt.action, nxt.args, bodies[i + 1], calls,
                                      budget - alternatives, lambda call, which: self._rng(replan, i + 1, call, which),
                                      later[i + 1])

        i = 0
        while 0 <= i < n:
            step, state = steps[i], states[i]
            assert state is not None
            if histories[i] is None:
                histories[i] = []
                entered[i] = len(given[i])  # the alternatives that fail from here on are this entry's
            history = histories[i]
            assert history is not None
            where = f"step {i + 1} ({step})"
            group = stances[i]
            # the same alternative from its next base pose: after a failed stance, and on going back to the step
            # when the stances' settings say so (``stance_backtrack``)
            if group is not None and (not group.worked or self.stance.backtrack) and group.more():
                alt = current[i]
                assert alt is not None
                sim = self._stance(i, step, state, alt, group, ids[i], active, attempts, failed, causes, given)
                if sim is not None:
                    ever_ok[i] = True
                    chosen[i] = ChosenStep(i, attempts[-1].id, alt, sim.segments, sim.state)
                    states[i + 1] = sim.state
                    i += 1
                continue
            if per_alternative:
                path = tuple(c.alternative.identity for c in chosen[:i] if c is not None)
                body_key: tuple[Any, ...] = ("body", *keys[i], path)
                body_rng = derive(self.seed, *body_key, len(history))
            else:
                body_key, body_rng = (), self._rng(replan, i, calls[i], 0)
            calls[i] += 1
            ctx = BodyContext(self.kb, step.template, step.action, history, body_rng, state.pose,
                              state.joint_values, state.holding, dict(self.body_settings), seed=self.seed, key=body_key,
                              later=later[i])
            try:
                alt = bodies[i](ctx, *step.args)
            except OntologyError as e:  # the knowledge lacks what the body needs: a failure of its own kind
                detail = str(e)
                arm = next((a for a in step.args if a in self.robot.model.arms), "")
                ctx.why_none = Reason("knowledge", arm=arm, obj=step.args[0] if step.args else "", detail=detail)
                alt = None
            except Exception as e:  # a bug or bad data in a body: not a geometric alternative
                detail = e.message if isinstance(e, PragmataError) and hasattr(e, "message") else str(e)
                raise GroundingError(f"{where}: template {step.template}, body {step.body!r} raised "
                                     f"{type(e).__name__}: {detail}") from e
            in_the_way[i].extend(x for x in ctx.in_the_way if x not in in_the_way[i])
            if alt is None and ctx.why_none is not None:  # a failure of its own kind: backtracking cannot help
                why = ctx.why_none
                self.progress(f"  {where}: {why.text()}")
                failure = Failure(why.obj, why.arm, i, step.template, f"step {i + 1} ({step}): {why.text()}",
                                  "; ".join(f"{a.id} {a.alternative}: {a.outcome}" for a in attempts), why,
                                  why.kind, depends_on=tuple(x for x in step.args if x in self.robot.specs))
                return GroundingResult(False, tuple(attempts), backtracks, start, (), failure,
                                       f"grounding failed: {why.text()}")
            if alt is None:
                back = i - 1
                if i > 0:
                    backtracks += 1
                    culprit = _culprit(states, i, given[i][entered[i]:]) if self.body_settings.get("culprit_jump") \
                        else None
                    if culprit is not None:  # skip the steps between: none of them moved what was hit
                        back, hit = culprit
                        self.progress(f"  {where}: no alternative left; every one collided with {hit}, which "
                                      f"step {back + 1} put there: back to step {back + 1}")
                    else:
                        self.progress(f"  {where}: no alternative left; back to step {i}")
                for j in range(back + 1, i + 1):  # the steps after the one gone back to are entered anew
                    histories[j] = None
                    stances[j] = current[j] = None
                i = back
                continue
            if not isinstance(alt, Alternative):
                raise GroundingError(f"{where}: template {step.template}, body {step.body!r} returned "
                                     f"{type(alt).__name__}, not an Alternative or None")
            if alternatives >= budget:
                exhausted = True
                break
            alternatives += 1
            robot_rng = derive(self.seed, "robot", *keys[i], alt.identity) if per_alternative else \
                self._rng(replan, i, calls[i] - 1, 1)
            # failed before on the same geometry: taken over, not simulated again (a mobile base chooses where it
            # stands per attempt: never taken over)
            repeated = None if self.robot.model.mobile else self.repeats.find(step.template, step.args, alt, state)
            known = None if repeated or not looks else self.ahead.known(i, calls[i] - 1, alt, state)
            first = repeated[1] if repeated else known.sim if known else None
            group = stances[i] = Stances(self.robot, state, alt.ops, rng=robot_rng,
                                         grasp=str(alt.params.get("grasp", "")), removes=alt.removes,
                                         settings=self.stance, first=first, ahead=ahead(i))
            current[i], ids[i] = alt, []
            sim = self._stance(i, step, state, alt, group, ids[i], active, attempts, failed, causes, given,
                               repeats=repeated[0] if repeated else "", touched=known.touched if known else ())
            if sim is None:
                continue
            if i > 0 and unplanned[i - 1]:  # the look-ahead said this step fails at every alternative
                raise GroundingError(f"{where}: {attempts[-1].id} worked after step {i} was left unplanned "
                                     "(the look-ahead's checks differ from the step's own: a bug)")
            unplanned[i] = sim.phase == "unplanned"
            if unplanned[i]:
                self.ahead.commit()
            ever_ok[i] = True
            chosen[i] = ChosenStep(i, attempts[-1].id, alt, sim.segments, sim.state)
            states[i + 1] = sim.state
            i += 1
        if i == n:
            final = states[n]
            assert final is not None
            return GroundingResult(True, tuple(attempts), backtracks, final,
                                   tuple(c for c in chosen if c is not None))
        failure = self._failure(steps, ever_ok, failed, causes, attempts, exhausted, budget, in_the_way, given)
        what = f"the budget of {budget} attempts is used up" if exhausted else "no geometric alternative is left"
        msg = f"grounding failed: {what}; {failure.reason}"
        return GroundingResult(False, tuple(attempts), backtracks, start, (), failure, msg)

    def _stance(self, i: int, step: StepSpec, state: SimState, alt: Alternative, group: Stances, ids: list[str],
                active: list[str | None], attempts: list[Attempt], failed: list[list[tuple[str, str, str, str]]],
                causes: list[list[Reason | None]], given: list[list[TriedAlternative]], *,
                repeats: str = "", touched: Iterable[str] = ()) -> Simulation | None:
        """Simulate ``alt``'s next stance at step ``i`` (where the robot stands, then a mobile base's poses) as an
        attempt of its own; the simulation if it worked. Once the alternative has failed at every stance, its one
        failure (:meth:`~grounding.base.Stances.failure`) is what the step's failure facts are derived from.

        :param repeats: the earlier attempt whose failure the first stance takes over (:mod:`grounding.repeats`).
        :param touched: the objects the failed checks of a failure found by the look-ahead named
            (:mod:`grounding.lookahead`: the first stance takes that failure over).
        """
        where = f"step {i + 1} ({step})"
        self.counters[step.action] += 1
        aid = f"{step.action}_{self.counters[step.action]}"
        self.robot.touched.clear()
        self.robot.touched.update(touched)
        try:
            stance = group.next()
        except MotionSafetyTimeout as e:  # no answer at all: abort, never a failed alternative
            raise MotionSafetyTimeout(f"{where}: template {step.template}, alternative {alt.label!r}: {e}",
                                      arm=e.arm, seconds=e.seconds, checks=e.checks, limit=e.limit) from e
        except PragmataError as e:
            raise GroundingError(f"{where}: template {step.template}, alternative {alt.label!r}: {e}") from e
        sim = stance.sim
        if not stance.rank and not repeats and not self.robot.model.mobile:
            self.repeats.note(step.template, step.args, alt, state, sim, self.robot.touched, stance.params, aid)
        ids.append(aid)
        # where a mobile base stood (and which attempt's alternative it is), arms moved out of the way
        params: dict[str, Any] = {**alt.params, **stance.params, **({"of": ids[0]} if stance.rank else {}),
                                  **({"parked": list(sim.parked)} if sim.parked else {}),
                                  **({"motion": "not planned"} if sim.phase == "unplanned" else {}),
                                  **({"repeats": repeats} if repeats else {})}
        last = not sim.ok and not group.worked and not group.more()  # the alternative failed at every stance
        failure = group.failure() if last else None
        if failure is not None and group.record():
            assert failure.why is not None
            params["stances"] = {**group.record(ids[1:]), "failure": failure.why.to_json()}
        motion = None
        if not sim.ok and self.motions_kept < MAX_ATTEMPT_MOTIONS and any(g.kind == "path" for g in sim.segments):
            from .keyframes import attempt_motion  # keyframes imports this module

            motion = attempt_motion(self.robot, state, ChosenStep(i, aid, alt, sim.segments),
                                    step.template.split(".")[-1])
            self.motions_kept += 1
        attempts.append(Attempt(aid, i, step.template, alt.label, params, "ok" if sim.ok else "failed",
                                sim.why, sim.op, active[i - 1] if i > 0 else None, motion))
        at = f", base pose {stance.rank} {tuple(stance.params['base'])}" if stance.rank else ""
        self.progress(f"  {where}: {aid} [{alt.label}{at}] " +
                      ("ok" if sim.ok else f"failed{f' (as {repeats})' if repeats else ''}: "
                                           f"{sim.op.split('(')[0]}: {sim.reason}"))
        if failure is not None:
            failed[i].append((failure.manipulator, failure.obj, failure.reason, failure.op))
            causes[i].append(failure.why)
            fr = None if failure.why is None else fact_reason(failure.why, set(self.robot.specs))
            given[i].append(TriedAlternative(ids[0], alt.label, "failed", fr, failure.op.split("(")[0]))
        if not sim.ok:
            return None
        active[i] = aid
        return sim

    def _failure(self, steps: Sequence[StepSpec], ever_ok: list[bool], failed: list[list[tuple[str, str, str, str]]],
                 causes: list[list[Reason | None]], attempts: list[Attempt], exhausted: bool,
                 budget: int, in_the_way: Sequence[Sequence[str]] = (),
                 given: Sequence[Sequence[TriedAlternative]] = ()) -> Failure:
        """The (object, manipulator) pair to blame: at the deepest step reached, what failed most."""
        k = next((j for j, ok in enumerate(ever_ok) if not ok), len(steps) - 1)
        step = steps[k]
        arms = [a for a in step.args if a in self.robot.model.arms]
        tried = given[k] if k < len(given) else ()  # the step's alternatives, each with its one failure
        if failed[k]:
            manip = Counter(m for m, _, _, _ in failed[k] if m).most_common(1)
            m = manip[0][0] if manip else (arms[0] if arms else "")
            objs = Counter(o for mm, o, _, _ in failed[k] if mm == m and o).most_common(1)
            obj = objs[0][0] if objs else step.args[0]
            at = next(j for j in reversed(range(len(failed[k]))) if failed[k][j][0] == m) if manip else -1
            last, cause = failed[k][at], causes[k][at]
            why = f"{len(tried)} alternative(s) of step {k + 1} ({step}) failed; last: {last[3].split('(')[0]}: {last[2]}"
        else:
            m = arms[0] if arms else ""
            obj = step.args[0]
            cause = None
            why = f"step {k + 1} ({step}) has no alternative at all"
        if exhausted:
            why += f" (stopped after {budget} attempts)"
        summary = "; ".join(f"{a.id} {a.alternative}: {a.outcome}" for a in attempts)
        objects = set(self.robot.specs)
        kinds, pairs, obstacles = Counter[str](), Counter[tuple[str, str]](), []
        for t in tried:  # each failed alternative's Reason is the one source of what the failure fact records
            fr = t.reason
            if fr is None:
                continue
            kinds[fr.kind] += 1
            if fr.pair:
                pairs[(fr.pair[0], fr.pair[1])] += 1
            for x in (fr.obstacle, fr.blocker):
                if x and x not in obstacles:
                    obstacles.append(x)
        kind = kinds.most_common(1)[0][0] if kinds else "no_alternative"
        top = pairs.most_common(1)[0][0] if pairs and kind == "collision" else None
        if top is not None:  # the most frequent obstacle first
            first = _obstacle(top, objects)
            if first in obstacles:
                obstacles.remove(first)
                obstacles.insert(0, first)
        way = tuple(x for x in (in_the_way[k] if k < len(in_the_way) else ()) if x in objects)
        depends = [x for x in (*step.args, *obstacles, *way) if x in objects or x in self.robot.model.arms]
        return Failure(obj, m, k, step.template, why, summary, cause, kind, top, tuple(tried),
                       tuple(obstacles), tuple(dict.fromkeys(depends)), way, exhausted)
