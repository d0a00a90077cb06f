"""Everything the knowledge base knows about one class or instance, in one record.

:func:`describe` gathers what ``pragmata show`` prints: the class chain, the
effective properties with the ``file:line (class)`` each came from, grasp sets
by name, task frames, and the templates the class has, inherits or overrides.
:func:`value_text` renders the typed values compactly.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from .errors import OntologyError, where
from .ontology import closest
from .pose import Pose
from .records import PropSource, TemplateUse
from .values import Articulation, Footprint, Geometry, Grasp, Joint, Shape, SupportArea, TaskFrame

if TYPE_CHECKING:
    from .hands import HandMeasure
    from .knowledge import KnowledgeBase

__all__ = ["Description", "GraspSetView", "HandView", "InstanceState", "PropLine", "describe", "pose_text",
           "value_text"]


@dataclass(frozen=True)
class PropLine:
    """One effective property: its value, a readable text, and where it was defined."""

    name: str
    value: Any
    text: str
    source: PropSource

    @property
    def texts(self) -> tuple[str, ...]:
        """One text per value (several for shapes, joints, operations)."""
        if isinstance(self.value, (list, tuple)) and not all(isinstance(v, (str, int, float)) for v in self.value) \
                and self.name != "manipulator":
            return tuple(value_text(v) for v in self.value) or ("(none)",)
        return (self.text,)


@dataclass(frozen=True)
class GraspSetView:
    """A hand type's effective grasp set: grasp names in rank order, tags, source."""

    hand: str
    grasps: tuple[Grasp, ...]
    source: PropSource

    @property
    def names(self) -> tuple[str, ...]:
        """The grasp names, tagged ones as ``name[tag,...]``."""
        return tuple(g.name + (f"[{','.join(sorted(g.tags))}]" if g.tags else "") for g in self.grasps)


@dataclass(frozen=True)
class InstanceState:
    """What the world says about an instance."""

    pose: Pose | None
    probability: float
    joint_values: tuple[tuple[str, float], ...]
    facts: tuple[tuple[str, ...], ...]


@dataclass(frozen=True)
class Description:
    """A class or an instance as the knowledge base sees it (see :func:`describe`)."""

    name: str
    kind: str  # "class" | "instance"
    cls: str
    chain: tuple[str, ...]
    abstract: bool
    comment: str
    defined_at: str
    subclasses: tuple[str, ...]
    instance: InstanceState | None
    props: tuple[PropLine, ...]
    grasp_sets: tuple[GraspSetView, ...]
    task_frames: tuple[tuple[TaskFrame, PropSource], ...]
    templates: tuple[TemplateUse, ...]
    hands: tuple["HandView", ...] = ()
    """For a robot class: each manipulator's hand as measured on the URDF."""
    #: the classes of the chain with several parents, and those parents
    several_parents: tuple[tuple[str, tuple[str, ...]], ...] = ()



@dataclass(frozen=True)
class HandView:
    """One manipulator's hand as forward kinematics of the robot's URDF measures it (:mod:`kb.hands`).

    :param measure: the measurement, or ``None`` with ``error`` saying why there is none.
    :param shoulder: where the arm is mounted, derived from the URDF (base frame), or ``None``.
    """

    arm: str
    hand: str
    tip: str
    tcp: Pose
    shoulder: tuple[float, float, float] | None
    measure: "HandMeasure | None"
    error: str = ""


def describe(kb: "KnowledgeBase", name: str) -> Description:
    """Describe the world instance or class ``name`` (an instance wins if both exist).

    :raises OntologyError: if there is neither, suggesting the closest name.
    """
    world = kb.world
    if world.has(name):
        kind, cls = "instance", world.class_of(name)
    elif name in kb.classes:
        kind, cls = "class", name
    else:
        candidates = [*kb.classes, *world.instances()]
        raise OntologyError(f"no class or instance named {name!r}{closest(name, candidates)}")
    info = kb.classes[cls]
    state = None
    if kind == "instance":
        facts = tuple(f for f in world.facts() if name in f[1:])
        state = InstanceState(world.pose(name) if world.has_pose(name) else None, world.probability(name),
                              tuple(sorted(world.joint_values(name).items())), facts)
    props = []
    for p, (v, s) in kb.effective_props(cls).items():
        if p.startswith("graspSet[") or p == "taskFrame":
            continue  # listed by hand and by name below
        text = value_text(v)
        if p == "manipulator" and cls in kb.robots():
            text = ", ".join(f"{m.name} ({m.cls}, {m.hand})" for m in kb.robot(cls).manipulators)
        props.append(PropLine(p, v, text, s))
    grasps = tuple(GraspSetView(h, tuple(g), s) for h, (g, s) in kb.grasp_sets(cls).items())
    return Description(
        name=name, kind=kind, cls=cls, chain=kb.ancestors(cls), abstract=info.abstract, comment=info.comment,
        defined_at=where(info.file, info.line), subclasses=tuple(kb.children(cls)), instance=state,
        props=tuple(props), grasp_sets=grasps, task_frames=tuple(kb.task_frames(cls)),
        templates=tuple(kb.templates_for(cls)), hands=_hands(kb, cls) if cls in kb.robots() else (),
        several_parents=tuple((c, kb.classes[c].parents) for c in kb.ancestors(cls) if len(kb.classes[c].parents) > 1),
    )


def _hands(kb: "KnowledgeBase", robot: str) -> tuple[HandView, ...]:
    """Each manipulator's measured hand (a description or URDF that cannot be measured: the reason)."""
    from .hands import measure_hand

    try:
        desc = kb.robot(robot)
    except OntologyError as e:
        return (HandView("", "", "", Pose(), None, None, str(e)),)
    out = []
    for a in desc.arms:
        try:
            m, err = measure_hand(desc, a.name), ""
        except OntologyError as e:
            m, err = None, str(e)
        out.append(HandView(a.name, a.hand, a.tip, a.tcp, a.shoulder, m, err))
    return tuple(out)


def _num(x: float) -> str:
    return f"{x:.4g}"


def pose_text(p: Pose) -> str:
    """``x y z`` for a pure translation, ``x y z roll pitch yaw`` (degrees) otherwise."""
    nums = p.lexical().split()
    return " ".join(nums[:3]) if all(float(n) == 0 for n in nums[3:]) else " ".join(nums)


def value_text(v: Any) -> str:
    """A compact one-line text for a property value (shapes, frames, joints, literals)."""
    if isinstance(v, (list, tuple)):
        return "; ".join(value_text(x) for x in v) if v else "(none)"
    if isinstance(v, Shape):
        at = f" at {pose_text(v.offset)}" if v.offset != Pose() else ""
        link = f" on {v.link}" if v.link != "base" else ""
        if v.kind == "box":
            dims = "x".join(_num(s) for s in v.size)
        elif v.kind == "cylinder":
            dims = f"r={_num(v.radius)} h={_num(v.height)}"
        elif v.kind == "sphere":
            dims = f"r={_num(v.radius)}"
        else:
            dims = f"{v.mesh} scale={_num(v.scale)}"
        return f"{v.kind} {dims}{at}{link}"
    if isinstance(v, Geometry):
        joints = f", {len(v.joints)} joint(s)" if v.joints else ""
        return f"{len(v.shapes)} shape(s) on {len(v.links)} link(s){joints}, height {_num(v.height())}"
    if isinstance(v, Footprint):
        if v.kind == "circle":
            return f"circle r={_num(v.radius)}"
        return f"rectangle {_num(v.size[0])}x{_num(v.size[1])}"
    if isinstance(v, SupportArea):
        return f"rectangle {_num(v.size[0])}x{_num(v.size[1])} at {pose_text(v.offset)}"
    if isinstance(v, TaskFrame):
        return f"{v.name} at {pose_text(v.pose)}" + (f" on {v.link}" if v.link != "base" else "")
    if isinstance(v, Joint):
        return (f"{v.name} {v.kind} {v.parent}->{v.child} [{_num(v.lower)}, {_num(v.upper)}] "
                f"rest {_num(v.rest)}")
    if isinstance(v, Articulation):
        return f"{v.joint} {_num(v.open)} -> {_num(v.closed)} about {v.task_frame} ({v.steps} steps)"
    if isinstance(v, Grasp):
        return v.name
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return _num(v)
    if hasattr(v, "value") and not isinstance(v, (str, bytes)):
        from .store import term_text

        return str(term_text(v))
    return str(v)
