"""Plain records the knowledge base hands out: where a value came from, templates, predicates,
failure facts and experience (robots: :mod:`kb.robots`)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

from .errors import where
from .locate import statement_line

__all__ = ["REASON_KINDS", "Dependency", "ExperienceRecord", "FailureFact", "FailureReason", "FailureRecord",
           "PredicateRecord", "PropSource", "TemplateRecord", "TemplateUse", "TriedAlternative"]


@dataclass(frozen=True)
class PropSource:
    """Where an effective property value was defined: the class, its file and line.

    ``statement`` is how the file writes the statement's subject and predicate
    (``("p:cup", "pc:mass")``); :attr:`line` finds it in the file when first
    asked (:func:`kb.locate.statement_line`), so a lookup does not read the file.
    ``note`` says how a value was obtained when it is not written literally
    (``derived from pc:shape`` for a footprint computed from the shapes).
    """

    cls: str
    file: Path | None
    statement: tuple[str, str] | None = None
    note: str = ""

    @cached_property
    def line(self) -> int | None:
        """The line of the statement in :attr:`file` (``None`` when unknown)."""
        return statement_line(self.file, *self.statement) if self.file is not None and self.statement else None

    def __str__(self) -> str:
        text = f"{where(self.file, self.line)} ({self.cls})"
        return f"{text}, {self.note}" if self.note else text


@dataclass(frozen=True)
class TemplateRecord:
    """An action template as the ontology states it (the header is parsed by the reasoner)."""

    name: str  # "_object.pick"
    owner: str  # "_object"
    action: str  # "pick"
    body: str  # registered body name
    header: str
    file: Path | None
    line: int | None  # line of the pc:header statement
    header_line: int | None  # line where the header text starts (for PDDL positions)


@dataclass(frozen=True)
class TemplateUse:
    """A template as seen from one class: ``own``, ``inherited`` or ``overridden``.

    A class's template overrides an ancestor's template with the same action
    name; ``overrides`` names those it hides, ``overridden_by`` the template
    that hides this one.
    """

    template: TemplateRecord
    status: str  # "own" | "inherited" | "overridden"
    overrides: tuple[str, ...] = ()
    overridden_by: str | None = None


@dataclass(frozen=True)
class PredicateRecord:
    """A symbolic predicate declared with ``pc:predicate`` on an OWL property."""

    name: str
    signature: str
    forbids: tuple[str, ...]
    file: Path | None
    line: int | None
    #: binary predicates this failure predicate is an obstacle for (``pc:obstacleFor``)
    obstacle_for: tuple[str, ...] = ()
    #: a derived predicate (``pc:unless``): it holds for every instance of its parameter's type unless
    #: the instance's boolean property of this name is true; never stored in the world
    unless: str | None = None

    @property
    def is_failure(self) -> bool:
        """Whether this is a failure predicate (written by grounding into the failure graph)."""
        return bool(self.forbids or self.obstacle_for)


@dataclass(frozen=True)
class FailureReason:
    """Why an alternative (or a whole step) failed, as data (see ``docs/failure-facts.md``).

    :param kind: ``no_ik``, ``collision``, ``no_path``, ``out_of_reach``, ``precondition``,
        ``unsupported``, ``no_alternative`` or ``other``.
    :param text: the sentence for people, rendered by grounding from the same data.
    :param pair: the colliding pair (robot link or held part first), for ``collision``.
    :param obstacle: the world instance the pair names, if any (``cubby`` for ``cubby/roof``).
    :param numbers: measured values, by name (``distance`` in metres, ...).
    :param blocker: another manipulator of the robot that was in the way of the one the fact is about
        (moving it to its home and to a rest pose away did not help): the fact then says less about that
        manipulator's reach than about where the other one stood.
    """

    kind: str
    text: str = ""
    pair: tuple[str, ...] = ()
    obstacle: str = ""
    numbers: tuple[tuple[str, float], ...] = ()
    blocker: str = ""

    def __post_init__(self) -> None:
        if self.kind not in REASON_KINDS:
            raise ValueError(f"failure reason kind {self.kind!r} must be one of {', '.join(REASON_KINDS)}")
        if self.pair and len(self.pair) != 2:
            raise ValueError(f"a colliding pair has two members, not {self.pair!r}")


#: the kinds a :class:`FailureReason` can have
REASON_KINDS = ("no_ik", "collision", "no_path", "out_of_reach", "precondition", "unsupported", "no_alternative",
                "other")


@dataclass(frozen=True)
class TriedAlternative:
    """One alternative tried for the step a failure fact is about, and how it ended."""

    attempt: str  # "pick_3"
    alternative: str  # "grasp ring_180"
    outcome: str  # "ok" | "failed"
    reason: FailureReason | None = None
    op: str = ""  # the operation that failed ("plan_to")


@dataclass(frozen=True)
class FailureRecord:
    """A failure fact to write: the fact, why, what was tried, and what it depended on.

    :param predicate: a declared failure predicate (``unreachable``).
    :param args: its arguments, world instance names.
    :param depends_on: world instances whose poses the failure was derived from (the fact's arguments
        with a pose, the step's objects, the obstacles of the failed alternatives); the world records
        their rounded poses and the robot as the fact's fingerprint.
    :param step: the plan step (1-based) and ``template`` that failed.
    :param run: an id of the run that wrote it; ``seed`` its seed.
    :param from_experience: an alternative the failure followed came from experience (so it is not an
        independent confirmation of the fact: see :attr:`FailureFact.weight`).
    """

    predicate: str
    args: tuple[str, ...]
    reason: FailureReason
    tried: tuple[TriedAlternative, ...] = ()
    depends_on: tuple[str, ...] = ()
    step: int = 0
    template: str = ""
    run: str = ""
    seed: int | None = None
    from_experience: bool = False


@dataclass(frozen=True)
class Evidence:
    """One run's observation of a failure fact: its node in the failure graph, the run, when, and whether
    an alternative it followed came from experience."""

    node: str
    run: str
    seed: int | None
    recorded: str
    from_experience: bool = False


@dataclass(frozen=True)
class Dependency:
    """One part of a failure fact's fingerprint: an instance and its pose when the fact was written.

    ``pose`` is the rounded lexical pose (``"0.650 -0.050 0.750 0.0 0.0 0.0"``), or ``""`` when
    the instance had no pose; ``now`` is the same for the current world (``None``: the instance
    is gone).
    """

    instance: str
    pose: str
    now: str | None = None

    @property
    def holds(self) -> bool:
        return self.now == self.pose


@dataclass(frozen=True)
class FailureFact:
    """A failure fact as stored in the failure graph, with its provenance and whether it still holds.

    ``expired`` is true when the world no longer matches its fingerprint: an instance it depended
    on moved or is gone, or another robot (or the robot from another base pose) acts; ``changed``
    names what differs.
    """

    node: str  # the IRI of its pc:Failure node
    predicate: str
    args: tuple[str, ...]
    reason: FailureReason
    tried: tuple[TriedAlternative, ...]
    dependencies: tuple[Dependency, ...]
    robot: str
    robot_now: str
    base: str  # the robot's rounded base pose when written
    base_now: str
    fingerprint: str
    step: int = 0
    template: str = ""
    run: str = ""
    seed: int | None = None
    recorded: str = ""
    #: every run's node of this same fact (same predicate, arguments and fingerprint), oldest first;
    #: identical facts written by several runs are one fact with the evidence of each
    evidence: tuple[Evidence, ...] = ()

    @property
    def weight(self) -> int:
        """How many runs confirmed the fact independently (not following an alternative from experience)."""
        return len({e.run for e in self.evidence if not e.from_experience})

    @property
    def fact(self) -> tuple[str, ...]:
        return (self.predicate, *self.args)

    @property
    def changed(self) -> tuple[str, ...]:
        """What no longer matches: instance names, and ``robot`` if another robot acts."""
        out = tuple(d.instance for d in self.dependencies if not d.holds)
        return out + (("robot",) if (self.robot_now, self.base_now) != (self.robot, self.base) else ())

    @property
    def expired(self) -> bool:
        return bool(self.changed)


#: an alternative's parameter that says, for people, why it came where it did (the experience record that put it there)
ORDERED_BY = "ordered_by"
#: an alternative's parameter that holds, as data, the :attr:`ExperienceRecord.outcome` of the record that put
#: it where it came (``ok``: it worked before)
ORDERED_OUTCOME = "ordered_by_outcome"
#: the parameters about an alternative's order, not about the alternative: experience does not keep them
ORDER_PARAMS = (ORDERED_BY, ORDERED_OUTCOME)


@dataclass(frozen=True)
class ExperienceRecord:
    """A grounded alternative and how it went: template, object class, the alternative and its parameters.

    :param outcome: ``ok`` (in the executed chain), ``dead_end`` (it worked, but no later step could
        follow from it) or ``failed`` (its own operations failed; ``op`` is the one that did).
    """

    template: str
    cls: str
    alternative: str
    params: str  # JSON object text
    args: tuple[str, ...]
    seed: int | None = None
    run: str = ""
    node: str = ""
    outcome: str = "ok"
    op: str = ""
    attempt: str = ""
