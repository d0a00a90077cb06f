"""Why an operation failed, as data: a kind from a fixed taxonomy and the fields it needs.

A :class:`Reason` is what a failed operation returns (convention 14: a failure
taxonomy, not free text). The sentence a person reads (``collision between
right_arm_palm and ketchup_dispenser along the path``) is rendered from the
fields by :meth:`Reason.text`, one renderer per kind (:data:`RENDER`); nothing
parses a sentence back. Traces carry the fields (:meth:`Reason.to_json`, the
``reason`` object of the trace schema ``docs/schema/trace-v2.schema.json``).

Kinds (:data:`KINDS`):

``no_ik``
    no inverse kinematics solution for ``arm`` at ``target`` (``at``: ``line`` along a
    straight line, ``follow`` following ``object``, ``rest``: no rest pose of an arm in the way
    farther from ``target`` than its home).
``collision``
    ``pair`` collides (``more`` further pairs); ``at``: ``goal``, ``start``, ``path``,
    ``end``, ``closing`` / ``opening`` (the hand), ``pregrasp`` (``value``: the opening, m),
    ``ik`` (IK found solutions for ``target``, all in collision: ``pair`` is the last).
``no_path``
    the motion planner found no path for ``arm`` to ``target`` (``status``: the planner's
    status, ``detail``: its own words).
``not_held`` / ``empty_hand`` / ``already_holding`` / ``already_held`` / ``static`` / ``too_far``
    what a hand holds does not allow the operation (``value`` for ``too_far``: the distance, m).
``not_provided``
    the robot does not provide the operation (``detail``: the operation).
``no_stance``
    a mobile robot found no base pose from which ``arm`` reaches ``target`` (of ``obj``):
    ``value`` base poses were tried (:mod:`grounding.base.stand`), ``status`` is the commonest
    way they failed (a family: ``collision``, ``no_ik``, ``no_path``, ...), ``detail`` lists each
    pose with its outcome. Its family is ``out_of_reach``.
``knowledge``
    the knowledge base lacks what the step's body needs of ``obj`` (``detail``: the error, with its
    file and line where it has one — what ``pragmata lint`` reports). Like ``no_grasp_fits`` it is no
    geometric failure of the world: grounding stops with it and no failure fact is written.
``no_grasp_fits``
    no grasp of ``obj`` fits the hand of ``arm`` (``status``: the commonest misfit kind,
    ``too_wide`` / ``too_narrow`` / ``too_deep`` of :data:`kb.grasps.MISFITS`; ``value``: the
    object's measure, m; ``detail``: the sentence with the hand's limit). A body returns it
    instead of an alternative, before anything is simulated; it is no geometric failure of the
    world, so no failure fact is written for it.

Any kind may name ``blocker``: another manipulator of the same robot whose
links (or the object it holds) are in the colliding pair (an idle arm standing
where it last placed something). The robot moves such an arm to its home
configuration and tries again, and if it is still in the way, to a rest pose
away from the other arm's goal (:meth:`grounding.robot.Robot.simulate`); a
reason that still names a blocker is one where that did not help (``detail``:
what failed with the arm parked, or nothing when it could not be parked).

:attr:`Reason.family` groups the kinds coarsely (``collision``, ``no_ik``,
``no_path``, ``out_of_reach``, ``precondition``, ``unsupported``): these are the
kinds a failure fact records (``kb.records.REASON_KINDS``), so the world's
failure graph is derived from the same reasons, never from their sentences.

A motion query stopped by its CPU-time safety net (``MotionStatus.SAFETY_TIMEOUT``)
is no reason: it has no answer, so it aborts the run
(:class:`~grounding.sim.motion.MotionSafetyTimeout`) instead of failing an
alternative. A ``no_path`` keeps the planner's status (``no_path``: the RRT spent
its budget of collision checks) and words in ``status`` and ``detail``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Callable, Mapping

__all__ = ["KINDS", "RENDER", "Reason"]


def _xyz(p: tuple[float, float, float] | None) -> str:
    return "(?)" if p is None else "(" + ", ".join(f"{c:.3f}" for c in p) + ")"


def _pair(r: "Reason") -> str:
    if r.pair is None:
        return r.detail or "collision"
    more = f" (and {r.more} more pair{'s' if r.more > 1 else ''})" if r.more else ""
    return f"collision between {r.pair[0]} and {r.pair[1]}{more}"


def _part(r: "Reason") -> str:
    return r.obj if r.link in ("", "base") else f"{r.obj}/{r.link}"


_AT = {"goal": " at the goal", "start": " at the start", "path": " along the path", "end": " at the end"}


def _no_ik(r: "Reason") -> str:
    if r.at == "line":
        return f"no IK for {r.arm} along the straight line to {_xyz(r.target)}"
    if r.at == "follow":
        return f"no IK for {r.arm} following {r.obj} to {_xyz(r.target)}"
    if r.at == "rest":
        return f"no rest pose of {r.arm} farther from {_xyz(r.target)} than its home"
    return f"no IK for {r.arm} at {_xyz(r.target)}"


def _collision(r: "Reason") -> str:
    if r.at in ("closing", "opening"):
        return f"{r.at} the hand: {_pair(r)}"
    if r.at == "pregrasp":
        return f"pre-grasp opening {r.value or 0.0:.3f} m: {_pair(r)}"
    if r.at == "ik":
        return f"no collision-free IK for {r.arm} at {_xyz(r.target)}: {_pair(r)}"
    return _pair(r) + _AT.get(r.at, "")


#: one renderer per kind: the sentence for a reason, from its fields only
RENDER: Mapping[str, Callable[["Reason"], str]] = {
    "no_ik": _no_ik,
    "collision": _collision,
    "no_path": lambda r: f"no path for {r.arm} to {_xyz(r.target)} ({r.detail or r.status})",
    "not_held": lambda r: f"{r.arm} does not hold {r.obj}",
    "empty_hand": lambda r: f"{r.arm} holds nothing to squeeze",
    "already_holding": lambda r: f"{r.arm} already holds {r.obj}",
    "already_held": lambda r: f"{_part(r)} is already held",
    "static": lambda r: f"{r.obj} is static; it cannot be held",
    "too_far": lambda r: f"{r.arm} is {r.value or 0.0:.2f} m from {_part(r)}; too far to hold it",
    "not_provided": lambda r: f"robot {r.robot} does not provide operation {r.detail}",
    "no_stance": lambda r: (f"no base pose lets {r.arm} reach {r.obj or 'its target'} at {_xyz(r.target)}: "
                            + (f"{int(r.value)} tried, mostly {r.status} ({r.detail})" if r.value
                               else "none lies within the base's bounds")),
    "no_grasp_fits": lambda r: f"no grasp of {r.obj} fits the hand of {r.arm}: {r.detail}",
    "knowledge": lambda r: f"the knowledge of {r.obj or 'the step'} lacks what the step needs: {r.detail}",
}
KINDS: tuple[str, ...] = tuple(RENDER)
_FAMILY = {"collision": "collision", "no_ik": "no_ik", "no_path": "no_path", "too_far": "out_of_reach",
           "no_stance": "out_of_reach", "not_provided": "unsupported", "no_grasp_fits": "no_grasp_fits",
           "knowledge": "knowledge"}


@dataclass(frozen=True)
class Reason:
    """Why an operation failed (see the module docstring for the kinds and their fields).

    :param kind: one of :data:`KINDS`.
    :param arm: the manipulator concerned.
    :param obj: the object concerned (held, reached for, followed).
    :param link: the object's link (``base`` for the body itself).
    :param target: the tool frame's goal position (world, metres).
    :param pair: the colliding pair (robot links first), ``more``: how many further pairs collided.
    :param at: where on the motion or which hand action (see the kinds).
    :param value: the number the kind is about (an opening or a distance, metres).
    :param status: the motion planner's status (``no_path``, ``goal_in_collision``, ...).
    :param detail: a library's own words (a planner status text) or an operation name.
    :param robot: the robot (for ``not_provided``).
    :param blocker: another manipulator of the robot in the way (its links in ``pair``).
    """

    kind: str
    arm: str = ""
    obj: str = ""
    link: str = ""
    target: tuple[float, float, float] | None = None
    pair: tuple[str, str] | None = None
    more: int = 0
    at: str = ""
    value: float | None = None
    status: str = ""
    detail: str = ""
    robot: str = ""
    blocker: str = ""

    def __post_init__(self) -> None:
        if self.kind not in RENDER:
            raise ValueError(f"reason kind {self.kind!r} must be one of {', '.join(KINDS)}")
        if self.target is not None:
            object.__setattr__(self, "target", tuple(float(c) for c in self.target))
        if self.pair is not None:
            object.__setattr__(self, "pair", (str(self.pair[0]), str(self.pair[1])))
        if self.value is not None:
            object.__setattr__(self, "value", float(self.value))

    @property
    def family(self) -> str:
        """The coarse kind: ``collision``, ``no_ik``, ``no_path``, ``out_of_reach`` (``too_far``),
        ``unsupported``, ``no_grasp_fits`` or ``precondition`` (what a hand holds does not allow the
        operation)."""
        return _FAMILY.get(self.kind, "precondition")

    def text(self) -> str:
        """The sentence, rendered from the fields."""
        if self.blocker:  # the reason itself, then the arm in the way (and why parking it failed: ``detail``)
            base = RENDER[self.kind](replace(self, blocker="", detail="" if self.pair else self.detail))
            return base + f" ({self.blocker} in the way" + (f"; parked, then: {self.detail})" if self.detail
                                                            else ")")
        return RENDER[self.kind](self)

    def __str__(self) -> str:
        return self.text()

    def to_json(self) -> dict[str, Any]:
        """The fields that are set (``kind`` always), JSON-ready, plus the rendered ``text``."""
        out: dict[str, Any] = {"kind": self.kind}
        for key, name in (("arm", "arm"), ("object", "obj"), ("link", "link"), ("at", "at"), ("status", "status"),
                          ("detail", "detail"), ("robot", "robot"), ("blocker", "blocker")):
            if getattr(self, name):
                out[key] = getattr(self, name)
        if self.target is not None:
            out["target"] = list(self.target)
        if self.pair is not None:
            out["pair"] = list(self.pair)
            out["more_pairs"] = self.more
        if self.value is not None:
            out["value"] = self.value
        out["text"] = self.text()
        return out

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "Reason":
        """The reason a :meth:`to_json` dict describes (``text`` is ignored: it is rendered)."""
        pair = data.get("pair")
        target = data.get("target")
        return cls(str(data["kind"]), str(data.get("arm", "")), str(data.get("object", "")), str(data.get("link", "")),
                   tuple(target) if target is not None else None,  # type: ignore[arg-type]
                   (pair[0], pair[1]) if pair is not None else None, int(data.get("more_pairs", 0)),
                   str(data.get("at", "")), data.get("value"), str(data.get("status", "")),
                   str(data.get("detail", "")), str(data.get("robot", "")), str(data.get("blocker", "")))
