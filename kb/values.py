"""Typed values the knowledge base hands out: shapes, links, joints, grasps, frames.

These are what :meth:`kb.KnowledgeBase.get_prop` returns for the structured
properties of a functional object class. They are immutable; the ontology
loader (:mod:`kb.knowledge`) builds them from the Turtle files.

Object frame convention: every object's frame sits at the centre of its
footprint on the supporting surface (the bottom), ``+z`` up. A shape's
``offset`` is its centre's pose in the frame of the link it belongs to.

Each value checks itself at construction (finite numbers, positive sizes,
coordinates within the bounds of :mod:`kb.limits`) and raises ``ValueError``;
the ontology loader adds the file and line.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from . import limits
from .pose import IDENTITY, Pose


@dataclass(frozen=True)
class Shape:
    """A primitive or mesh collision shape of one link.

    ``kind`` is ``box`` (``size`` = full extents x y z), ``cylinder`` (``radius``,
    ``height``, axis along the link's z), ``sphere`` (``radius``) or ``mesh``
    (``mesh``: the resolved file path; ``scale``: metres per file unit;
    ``collision``: ``hull`` or ``decomposition``; ``bounds``: the mesh's
    axis-aligned bounds in the link frame, offset applied; see :mod:`kb.meshes`).
    """

    kind: str
    offset: Pose = IDENTITY
    size: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius: float = 0.0
    height: float = 0.0
    mesh: str | None = None
    scale: float = 1.0
    link: str = "base"
    collision: str = "hull"
    bounds: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("box", "cylinder", "sphere", "mesh"):
            raise ValueError(f"unknown shape kind {self.kind!r}; expected box, cylinder, sphere or mesh")
        if self.kind == "box":
            for x in self.size:
                limits.length(x, f"box size {' '.join(f'{v:g}' for v in self.size)}: extent")
        if self.kind in ("cylinder", "sphere"):
            limits.length(self.radius, f"{self.kind} radius")
        if self.kind == "cylinder":
            limits.length(self.height, "cylinder height")
        if self.kind == "mesh":
            if not self.mesh:
                raise ValueError("a mesh shape needs a mesh file")
            limits.length(self.scale, "mesh scale")
        limits.check_pose(self.offset, "shape offset")
        if self.collision not in ("hull", "decomposition"):
            raise ValueError(f"mesh collision {self.collision!r} must be 'hull' or 'decomposition'")


@dataclass(frozen=True)
class Joint:
    """One joint of an articulated object: ``child`` moves relative to ``parent``.

    ``origin`` is the joint frame in the parent link's frame; the child link's
    frame coincides with the joint frame at position 0. ``axis`` is in the
    joint frame. Limits are metres (prismatic) or radians (revolute).
    """

    name: str
    kind: str  # "prismatic" | "revolute"
    parent: str
    child: str
    origin: Pose = IDENTITY
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    lower: float = 0.0
    upper: float = 0.0
    rest: float = 0.0
    stiffness: float = 0.0  # a spring back to ``rest`` (a pump returns up)
    damping: float = 1.0

    def __post_init__(self) -> None:
        if self.kind not in ("prismatic", "revolute"):
            raise ValueError(f"joint {self.name!r}: kind {self.kind!r} must be prismatic or revolute")
        for what in ("lower", "upper", "rest"):
            limits.coordinate(getattr(self, what), f"joint {self.name!r}: {what}")
        if self.lower > self.upper:
            raise ValueError(f"joint {self.name!r}: lower limit {self.lower} exceeds upper {self.upper}")
        if not self.lower <= self.rest <= self.upper:
            raise ValueError(f"joint {self.name!r}: rest {self.rest} lies outside its limits {self.lower}..{self.upper}")
        for what in ("stiffness", "damping"):
            x = limits.number(getattr(self, what), f"joint {self.name!r}: {what}")
            if x < 0:
                raise ValueError(f"joint {self.name!r}: {what} {x} must not be negative")
        axis = [limits.number(a, f"joint {self.name!r}: axis") for a in self.axis]
        if not any(axis):
            raise ValueError(f"joint {self.name!r}: axis {' '.join(f'{a:g}' for a in axis)} has zero length")
        limits.check_pose(self.origin, f"joint {self.name!r}: origin")

    def transform(self, value: float) -> Pose:
        """Pose of the child link in the parent link's frame at joint ``value``."""
        from .pose import quat_from_axis_angle

        if self.kind == "prismatic":
            ax = self.axis
            return self.origin * Pose((ax[0] * value, ax[1] * value, ax[2] * value))
        return self.origin * Pose((0, 0, 0), quat_from_axis_angle(self.axis, value))


@dataclass(frozen=True)
class Geometry:
    """All shapes of an object, grouped by link, with its joints (empty if rigid)."""

    shapes: tuple[Shape, ...]
    joints: tuple[Joint, ...] = ()

    def __post_init__(self) -> None:
        parent_of: dict[str, str] = {}
        for j in self.joints:
            if j.child == "base" or j.child in parent_of:
                raise ValueError(f"joint {j.name!r}: link {j.child!r} is already moved by "
                                 f"{'nothing: it is the object frame' if j.child == 'base' else 'another joint'}")
            parent_of[j.child] = j.parent
        links = {"base", *parent_of}
        for j in self.joints:
            if j.parent not in links:
                raise ValueError(f"joint {j.name!r}: parent link {j.parent!r} is neither 'base' nor moved by a joint")
            seen, link = {j.child}, j.parent
            while link != "base":  # every chain of joints ends at the object frame
                if link in seen:
                    raise ValueError(f"joint {j.name!r}: its links form a cycle through {link!r}")
                seen.add(link)
                link = parent_of[link]
        for s in self.shapes:
            if s.link not in links:
                raise ValueError(f"a shape is on link {s.link!r}, which no pc:joint moves (links: "
                                 f"{', '.join(sorted(links))})")

    @property
    def links(self) -> tuple[str, ...]:
        """Link names, ``base`` first."""
        names = ["base"]
        for j in self.joints:
            if j.child not in names:
                names.append(j.child)
        for s in self.shapes:
            if s.link not in names:
                names.append(s.link)
        return tuple(names)

    @property
    def articulated(self) -> bool:
        """Whether the object has joints."""
        return bool(self.joints)

    def link_pose(self, link: str, joint_values: dict[str, float] | None = None) -> Pose:
        """Pose of ``link`` in the object frame for the given joint values (rest otherwise)."""
        if link == "base":
            return IDENTITY
        values = joint_values or {}
        for j in self.joints:
            if j.child == link:
                v = values.get(j.name, j.rest)
                return self.link_pose(j.parent, values) * j.transform(v)
        raise KeyError(f"no link {link!r} in this geometry (links: {', '.join(self.links)})")

    def height(self) -> float:
        """Top of the highest shape above the object frame (rest configuration)."""
        top = 0.0
        for s in self.shapes:
            if s.kind == "mesh" and s.bounds is not None:  # bounds are in the link frame already
                link = self.link_pose(s.link)
                lo, hi = s.bounds
                corners = [(x, y, z) for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
                top = max(top, max(float(link.apply(c)[2]) for c in corners))
                continue
            c = self.link_pose(s.link) * s.offset
            half = {"box": s.size[2] / 2, "cylinder": s.height / 2, "sphere": s.radius}.get(s.kind, 0.0)
            top = max(top, c.p[2] + half)
        return top


@dataclass(frozen=True)
class Footprint:
    """The area an object covers on a surface: an axis-aligned rectangle or a circle."""

    kind: str  # "rectangle" | "circle"
    size: tuple[float, float] = (0.0, 0.0)  # rectangle extents x y
    radius: float = 0.0

    def __post_init__(self) -> None:
        if self.kind == "circle":
            limits.length(self.radius, "footprint radius")
        elif self.kind == "rectangle":
            for x in self.size:
                limits.length(x, "footprint size: extent")
        else:
            raise ValueError(f"footprint kind {self.kind!r} must be rectangle or circle")

    def half_extents(self) -> tuple[float, float]:
        """Half the footprint's extent along x and y."""
        if self.kind == "circle":
            return (self.radius, self.radius)
        return (self.size[0] / 2, self.size[1] / 2)


@dataclass(frozen=True)
class Grasp:
    """One grasp of a grasp set, as in the paper's pick listing.

    Frames are poses of the hand's tool frame relative to ``link`` of the object
    (``base`` for rigid objects). Hand configurations are finger openings in
    metres (gap between the two fingers). ``tags`` restrict the grasp to the
    actions they name (a ``serve``-tagged pump grasp); an untagged grasp is for
    any action.
    """

    name: str
    grasp_frame: Pose
    approach_frame: Pose
    approach_hand: float
    pre_grasp: float
    grasp: float
    link: str = "base"
    tags: frozenset[str] = field(default_factory=frozenset)
    rank: int = 0
    source: str = ""  # the class that defined it
    #: the object's width across the closing axis at the grasp (m; ``None``: not stated, a written grasp)
    width: float | None = None
    #: how far the object reaches behind the tool frame towards the palm (m; ``None``: not known)
    depth: float | None = None

    def __post_init__(self) -> None:
        limits.check_pose(self.grasp_frame, f"grasp {self.name!r}: grasp frame")
        limits.check_pose(self.approach_frame, f"grasp {self.name!r}: approach frame")
        for what, x in (("approach hand opening", self.approach_hand), ("pre-grasp opening", self.pre_grasp),
                        ("grasp width", self.grasp)):
            limits.nonnegative(x, f"grasp {self.name!r}: {what}")

    def usable_for(self, action: str) -> bool:
        """A tagged grasp serves only the actions its tags name."""
        return not self.tags or action in self.tags


@dataclass(frozen=True)
class Articulation:
    """How an articulated tool moves: a joint driven as a function of a parameter.

    For a shear: the blade joint's opening angle goes ``open`` → ``closed``
    (radians), expressed about the tool's task frame ``task_frame``;
    :func:`discretize` samples it at run time.
    """

    joint: str
    task_frame: str
    open: float
    closed: float
    steps: int = 10

    def __post_init__(self) -> None:
        limits.coordinate(self.open, f"articulation of {self.joint!r}: open value")
        limits.coordinate(self.closed, f"articulation of {self.joint!r}: closed value")
        limits.count(self.steps, f"articulation of {self.joint!r}: steps", low=2)

    def discretize(self, steps: int | None = None) -> tuple[float, ...]:
        """Joint values from open to closed in ``steps`` (at least 2) equal steps."""
        n = max(2, steps or self.steps)
        return tuple(self.open + (self.closed - self.open) * i / (n - 1) for i in range(n))


@dataclass(frozen=True)
class TaskFrame:
    """A named frame of an object (nozzle outlet, fill point, cut point), on a link."""

    name: str
    pose: Pose
    link: str = "base"

    def __post_init__(self) -> None:
        limits.check_pose(self.pose, f"task frame {self.name!r}")


@dataclass(frozen=True)
class SupportArea:
    """Where objects can be placed: a rectangle ``size`` centred at ``offset`` (top surface)."""

    size: tuple[float, float]
    offset: Pose = IDENTITY

    def __post_init__(self) -> None:
        for x in self.size:
            limits.length(x, "support area size: extent")
        limits.check_pose(self.offset, "support area offset")
