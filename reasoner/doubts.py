"""Doubting failure facts before they poison later runs: re-examine, and check without experience.

A failure fact constrains every later plan (and, on a shared world, every
robot's). :class:`Doubts` is the part of the run loop (:mod:`reasoner.run`)
that keeps a false one from doing harm:

- when the planner finds no plan, :meth:`Doubts._blocker` looks for an active
  failure fact without which there would be one (the least confirmed first);
  the run sets it aside and plans and grounds without it, once per fact: a
  grounded plan refutes it (it stays retracted), a failure confirms it (it goes
  back, with this run's evidence);
- when grounding fails after alternatives tried first because experience said
  they worked (:func:`from_experience`), no fact is written yet: that experience
  loses rank (a newer ``dead_end`` record of each such alternative) and grounding
  goes on without experience (:meth:`Doubts._demote`) — unless the failure is
  one no order of alternatives could change (:func:`covered_regardless`: a
  surface covered by what no earlier step moved).
"""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any, Callable, Collection, Sequence

from kb import ExperienceRecord, FailureFact, KnowledgeBase
from kb.failures import fact_quads
from kb.records import ORDERED_OUTCOME

from .solve import PlanOutcome, plan_goal


def _fact(f: tuple[str, ...]) -> str:
    return "(" + " ".join(f) + ")"

if TYPE_CHECKING:
    from grounding import Grounding

__all__ = ["Doubts", "covered_regardless", "from_experience"]


def from_experience(attempt: Any) -> bool:
    """Whether an attempt's alternative was tried first because experience said it worked before: the
    outcome of the experience record that ordered it, which the body puts into the alternative's
    parameters as data (:data:`kb.records.ORDERED_OUTCOME`), is
    ``ok`` (a ``dead_end`` record worked, but nothing after it did: it did not put the alternative first)."""
    return attempt.params.get(ORDERED_OUTCOME) == "ok"


def covered_regardless(failure: Any, moved: Collection[str]) -> bool:
    """Whether a grounding ``failure`` is one no order of alternatives could change: its step had no
    alternative at all because what stands on the surface covers it (``in_the_way``), and no earlier step of
    the plan moved any of that (``moved``: what the steps before the failed one move, read from their
    actions' effects by :func:`reasoner.obstacles.moved_objects`). Experience only reorders the earlier
    steps' alternatives, so it cannot have caused such a failure, and it is not doubted."""
    return failure.kind == "no_alternative" and bool(failure.in_the_way) and not set(moved) & set(failure.in_the_way)


class Doubts:
    """The run loop's doubts about failure facts (see the module docstring); mixed into the run."""

    kb: KnowledgeBase
    goal: str
    planner: str
    seed: int
    run_id: str
    say: Callable[[str], None]
    grounding: "Grounding"
    #: failure facts re-examined because they left the goal without a plan: {"fact", "outcome"}
    reexamined: list[dict[str, str]]
    #: the fact set aside while a plan without it is grounded, and its quads
    examining: tuple[FailureFact, list[Any]] | None
    #: a failure after alternatives from experience is checked without them (once per run)
    experience_off: bool

    def _blocker(self) -> FailureFact | None:
        """An active failure fact not re-examined yet without which the goal has a plan (the least
        confirmed first, then the most recent), or ``None``. One planner call per candidate."""
        world = self.kb.world
        done = {r["fact"] for r in self.reexamined}
        active = [f for f in world.failures(expired=False) if _fact(f.fact) not in done]
        for f in sorted(active, key=lambda f: (f.weight, [-ord(c) for c in f.recorded], f.fact)):
            quads = fact_quads(world, f)
            self.kb.store.remove(quads)
            try:
                solved = plan_goal(self.kb, self.goal, planner=self.planner).solved
            finally:
                self.kb.store.add(quads)
            if solved:
                return f
        return None

    def _set_aside(self, fact: FailureFact) -> None:
        """Take ``fact`` out of the world while a plan without it is grounded (put back unless refuted)."""
        quads = fact_quads(self.kb.world, fact)
        self.kb.store.remove(quads)
        self.examining = (fact, quads)
        self.say(f"  no plan while {_fact(fact.fact)} holds (weight {fact.weight}, {len(fact.evidence)} "
                 f"run(s)): re-examining it once, planning and grounding as if it did not hold")

    def _confirm(self, written: tuple[str, ...] | None = None) -> None:
        """Grounding without the fact set aside failed (or found no plan): the fact goes back, with the
        evidence of this run if it wrote the same fact again."""
        if self.examining is None:
            return
        fact, quads = self.examining
        self.examining = None
        self.kb.store.add(quads)
        outcome = "confirmed" if written == fact.fact else "not refuted"
        self.reexamined.append({"fact": _fact(fact.fact), "outcome": outcome})
        self.say(f"  {_fact(fact.fact)} {outcome}: it holds again")

    def _refuted(self) -> None:
        """A plan without the fact set aside was grounded: the fact was false and stays out of the world."""
        if self.examining is None:
            return
        fact, _ = self.examining
        self.examining = None
        self.reexamined.append({"fact": _fact(fact.fact), "outcome": "refuted"})
        self.say(f"  {_fact(fact.fact)} refuted: a plan without it was grounded; it is retracted")

    def _demote(self, outcome: PlanOutcome, misled: Sequence[Any]) -> None:
        """A failure after alternatives tried first because of experience: no fact yet. The experience
        loses rank (a ``dead_end`` record of each such alternative), and grounding goes on without
        experience, so a fact is written only once alternatives that did not come from it failed too."""
        from .run import _plain, _recorded  # the run's one way of recording parameters

        self.experience_off = True
        self.grounding.without_experience()
        records = []
        steps = outcome.steps
        for a in misled:
            args = tuple(steps[a.step].args) if a.step < len(steps) else ()
            if args and self.kb.world.has(args[0]):
                records.append(ExperienceRecord(a.template, self.kb.class_of(args[0]), a.alternative,
                                                json.dumps(_plain(_recorded(a.params)), sort_keys=True), args,
                                                self.seed, self.run_id, outcome="dead_end", op="",
                                                attempt=a.id))
        self.kb.world.record_experience(records)
        self.say(f"  the failure followed alternatives from experience ({', '.join(a.alternative for a in misled)}):"
                 f" they lose rank; trying again without experience before writing any fact")


