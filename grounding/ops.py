"""Operations: the vocabulary a template body speaks to a robot.

A body never moves the robot; it returns a list of :class:`Op` values such as
the paper's ``('move_hand', manip, g.approach_grasp)``. The robot maps each
operation name to one of its own methods through one table
(:data:`grounding.robot.OPERATIONS`), and decides how to do it.

==============  ===============================================================
``move_hand``   set a hand's finger opening (metres)
``plan_to``     collision-free motion of a manipulator so that its tool frame —
                or the object it holds (``Target.moving``) — reaches a target
``bind``        the object moves with the hand from now on (and is part of the
                moving geometry in collision checks)
``release``     the hand lets go of the object
``squeeze``     raise the grip force (a squeeze bottle)
``follow``      move one or two manipulators along Cartesian waypoints at the
                same time (an articulated tool held in both hands)
``retreat``     move the tool frame straight by an offset (lift after a grasp)
==============  ===============================================================
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from kb.pose import Pose


@dataclass(frozen=True)
class Target:
    """Where a ``plan_to`` goes: ``pose`` in the frame of ``ref`` (its link ``link``), or in the world.

    With ``moving`` set, the pose is for the held object's frame instead of
    the tool frame; the robot composes it with the grasp it holds the object by.
    ``backoff``: further poses in the same frame, tried in order only when
    ``pose`` has IK solutions that all collide (a pre-grasp moved farther back
    along its approach axis, from which the straight approach is longer).
    """

    pose: Pose
    ref: str | None = None
    link: str = "base"
    moving: str | None = None
    backoff: tuple[Pose, ...] = ()


@dataclass(frozen=True)
class Waypoint:
    """A waypoint of ``follow``: the held object's world pose and its joint values."""

    pose: Pose
    joints: tuple[tuple[str, float], ...] = ()


@dataclass(frozen=True)
class Op:
    """One operation of a body's grounding; ``args`` as documented per name in this module."""

    name: str
    manipulators: tuple[str, ...]
    args: tuple[Any, ...] = ()

    def __str__(self) -> str:
        shown = ", ".join(_short(a) for a in self.args)
        return f"{self.name}({', '.join(self.manipulators)}{', ' if shown else ''}{shown})"


def _short(a: Any) -> str:
    if isinstance(a, float):
        return f"{a:.3f}"
    if isinstance(a, Target):
        where = f"{a.ref}.{a.link}" if a.ref else "world"
        who = f"{a.moving}@" if a.moving else ""
        return f"{who}{where}[{a.pose.lexical()}]"
    if isinstance(a, tuple) and a and isinstance(a[0], Waypoint):
        return f"{len(a)} waypoints"
    return str(a)


def move_hand(m: str, opening: float) -> Op:
    return Op("move_hand", (m,), (float(opening),))


def plan_to(m: str, target: Target) -> Op:
    return Op("plan_to", (m,), (target,))


def bind(m: str, obj: str, link: str = "base") -> Op:
    return Op("bind", (m,), (obj, link))


def release(m: str, obj: str) -> Op:
    return Op("release", (m,), (obj,))


def squeeze(m: str, force: float) -> Op:
    return Op("squeeze", (m,), (float(force),))


def follow(ms: tuple[str, ...], obj: str, waypoints: tuple[Waypoint, ...]) -> Op:
    return Op("follow", tuple(ms), (obj, tuple(waypoints)))


def retreat(m: str, offset: tuple[float, float, float], frame: str = "world") -> Op:
    """Move the tool frame straight by ``offset``, in ``world`` axes or the ``tool`` frame's own."""
    if frame not in ("world", "tool"):
        raise ValueError(f"retreat frame {frame!r} must be 'world' or 'tool'")
    return Op("retreat", (m,), (tuple(float(c) for c in offset), frame))


@dataclass(frozen=True)
class Alternative:
    """One way of grounding a step: what was chosen (for the trace) and the operations.

    ``params`` records the chosen parameters (grasp name, placement sample) so a
    successful run can store them; ``removes`` names objects the step takes out
    of the world geometrically (a cut ribbon). ``key`` is what identifies the
    alternative within its step whatever else is tried (a grasp's name, a
    placement's spot on its support; default: the label): the robot's random
    draws for it are derived from the run seed, the step and this key
    (:mod:`grounding.seeding`), so it goes the same way from the same state
    wherever it comes in the search, and in the next run.
    """

    label: str
    ops: tuple[Op, ...]
    params: dict[str, Any] = field(default_factory=dict)
    removes: tuple[str, ...] = ()
    key: str = ""

    @property
    def identity(self) -> str:
        """:attr:`key`, or the label when the body gave none."""
        return self.key or self.label
