"""Pictures of a world: every object of the kb world and the robot, drawn to PNG.

Rendering path. SAPIEN 3.0.3 renders on the CPU only through a software Vulkan
from Mesa 25 or newer. On this machine (Debian 12.11) the configured apt
sources offer ``mesa-vulkan-drivers`` 22.3.6 only, which lacks a feature SAPIEN
needs (``sapien.Scene()`` fails: "failed to find a rendering device"); Mesa 25
would need the ``bookworm-backports`` apt source added to the system, which the
project's own files should not do. So pictures are drawn from the geometry
instead: trimesh primitives (boxes, cylinders, spheres, capsules, meshes) for
every object shape (``kb.get_prop(name, "geometry")``, articulated links posed
with :meth:`kb.values.Geometry.link_pose`) and for every robot link's
*collision* shapes (read from the SAPIEN articulation that
:class:`grounding.sim.RobotModel` loads; posed with
:meth:`~grounding.sim.RobotModel.link_pose`), rasterized with a small numpy
depth buffer (:mod:`grounding.render_raster`) and annotated with matplotlib
(Agg backend: title, legend). No GPU, no display, no extra system package.

What a picture shows: flat-shaded surfaces with outlines, shadows of a light
overhead (so a held object's height above the table shows), a checkered floor
of 0.5 m tiles, a legend with one colour per object (and its state facts other
than ``on``, e.g. ``filled ketchup``, ``cut``) and the robot's arms.

API::

    render_scene(kb, path="out/start.png", title="pick and place: start")
    render_frames(kb, [(robot_values, object_poses), ...], path="out/motion.png")

Output is deterministic (same inputs, same bytes). Measured on this machine:
≈ 0.7 s per picture at 960 × 720, ≈ 0.3 s at 480 × 360 (one frame of a
contact sheet); the first call also loads the robot model (≈ 0.3 s).
"""

from __future__ import annotations

import functools
import logging
import math
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Collection, Mapping, Optional, Sequence, Union

import numpy as np

from kb.errors import GroundingError
from kb.pose import Pose
from kb.values import Geometry, Shape

from .render_raster import Camera, Triangles, render

if TYPE_CHECKING:
    from kb.knowledge import KnowledgeBase
    from kb.robots import RobotDescription

    from .sim.robot import RobotModel

log = logging.getLogger(__name__)

__all__ = ["Camera", "VIEWS", "Frame", "Part", "RobotValues", "scene_parts", "render_image", "render_scene",
           "render_frames"]

VIEWS: dict[str, Camera] = {
    "front_left": Camera(eye=(2.3, 1.0, 2.3), target=(0.45, -0.08, 0.88), fov_deg=31.0),
    "front": Camera(eye=(2.6, 0.0, 1.75), target=(0.45, 0.0, 0.85), fov_deg=36.0),
    "left": Camera(eye=(0.55, 2.5, 1.6), target=(0.5, 0.0, 0.85), fov_deg=38.0),
    "top": Camera(eye=(0.45, 0.0, 3.6), target=(0.45, 0.0, 0.75), up=(1.0, 0.0, 0.0), fov_deg=36.0),
}
"""Fixed cameras by name (the robot stands at the origin facing ``+x``)."""

PALETTE: tuple[tuple[float, float, float], ...] = (
    (0.84, 0.24, 0.20),  # red
    (0.96, 0.60, 0.12),  # orange
    (0.56, 0.38, 0.74),  # purple
    (0.10, 0.62, 0.60),  # teal
    (0.93, 0.80, 0.18),  # yellow
    (0.90, 0.44, 0.66),  # pink
    (0.52, 0.33, 0.20),  # brown
    (0.55, 0.62, 0.12),  # olive
    (0.18, 0.30, 0.62),  # navy
    (0.30, 0.66, 0.28),  # green
)
"""Object colours; each object keeps a colour derived from its name (free slots by probing)."""

CLASS_COLORS: dict[str, tuple[float, float, float]] = {"table": (0.80, 0.68, 0.52)}
ROBOT_BODY = (0.66, 0.67, 0.70)
ARM_COLORS = ((0.55, 0.68, 0.86), (0.60, 0.80, 0.62))  # first arm, second arm
HAND_DARKEN = 0.62

RobotValues = Mapping[str, Any]
"""Robot joint values by joint name, or arm name → 7 values (shoulder to wrist), or both mixed."""


@dataclass(frozen=True)
class Part:
    """One coloured group of triangles: an object, or a part of the robot.

    :param name: object or robot-part name (``table``, ``right_arm``, ``right_arm hand``).
    :param label: legend text, or ``""`` to leave it out of the legend.
    :param color: RGB in 0..1.
    :param triangles: world vertices ``(n, 3, 3)``.
    """

    name: str
    label: str
    color: tuple[float, float, float]
    triangles: np.ndarray


# --- primitive meshes ---------------------------------------------------------
@functools.lru_cache(maxsize=256)
def _primitive(kind: str, a: float, b: float = 0.0, c: float = 0.0, mesh: str = "") -> np.ndarray:
    """Triangles ``(n, 3, 3)`` of a primitive centred at the origin (cylinders and capsules along z)."""
    import trimesh

    if kind == "box":
        m = trimesh.creation.box(extents=(a, b, c))
    elif kind == "cylinder":  # radius a, height b
        m = trimesh.creation.cylinder(radius=a, height=b, sections=28)
    elif kind == "sphere":
        m = trimesh.creation.icosphere(subdivisions=2, radius=a)
    elif kind == "capsule":  # radius a, cylinder length b
        m = trimesh.creation.capsule(height=b, radius=a, count=[16, 16])
    else:
        raise GroundingError(f"cannot draw shape kind {kind!r}")
    tris = np.asarray(m.triangles, dtype=float)
    tris.setflags(write=False)
    return tris


def _placed(tris: np.ndarray, pose: Pose) -> np.ndarray:
    return tris @ pose.rotation().T + np.asarray(pose.p)


def shape_triangles(shape: Shape) -> np.ndarray:
    """Triangles of a kb shape in its link's frame (``offset`` applied)."""
    if shape.kind == "box":
        tris = _primitive("box", *shape.size)
    elif shape.kind == "cylinder":
        tris = _primitive("cylinder", shape.radius, shape.height)
    elif shape.kind == "sphere":
        tris = _primitive("sphere", shape.radius)
    else:  # the mesh itself (kb.meshes: unit, scale and offset applied)
        from kb.meshes import shape_mesh

        return np.asarray(shape_mesh(shape).triangles, dtype=float)
    return _placed(tris, shape.offset)


def geometry_triangles(geometry: Geometry, pose: Pose, joint_values: Mapping[str, float] | None = None) -> np.ndarray:
    """World triangles of an object's geometry at world ``pose`` and joint values (rest otherwise)."""
    chunks = [_placed(shape_triangles(s), pose * geometry.link_pose(s.link, dict(joint_values or {})))
              for s in geometry.shapes]
    return np.concatenate(chunks) if chunks else np.zeros((0, 3, 3))


# --- the robot ----------------------------------------------------------------------
_SAPIEN_X_TO_Z = Pose((0, 0, 0), (math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0))  # z axis onto x


@functools.lru_cache(maxsize=4)
def _robot_kit(desc: "RobotDescription") -> tuple["RobotModel", tuple[tuple[str, str, np.ndarray], ...]]:
    """The robot model and, per link with collision shapes, (link, group, triangles in the link frame)."""
    from .world_scene import model_of

    model = model_of(desc)
    name = desc.name
    links = []
    for link in model.articulation.get_links():
        chunks = []
        for shape in link.get_collision_shapes():
            kind = type(shape).__name__
            lp = shape.local_pose
            local = Pose(tuple(float(v) for v in lp.p), tuple(float(v) for v in lp.q))  # type: ignore[arg-type]
            if kind.endswith("Box"):
                tris = _primitive("box", *(2.0 * float(h) for h in shape.half_size))
            elif kind.endswith("Sphere"):
                tris = _primitive("sphere", float(shape.radius))
            elif kind.endswith("Cylinder"):  # SAPIEN cylinders lie along x
                tris = _placed(_primitive("cylinder", float(shape.radius), 2.0 * float(shape.half_length)),
                               _SAPIEN_X_TO_Z)
            elif kind.endswith("Capsule"):
                tris = _placed(_primitive("capsule", float(shape.radius), 2.0 * float(shape.half_length)),
                               _SAPIEN_X_TO_Z)
            elif kind.endswith("ConvexMesh") or kind.endswith("TriangleMesh"):
                verts = np.asarray(shape.get_vertices(), dtype=float) * np.asarray(shape.scale, dtype=float)
                tris = verts[np.asarray(shape.get_triangles(), dtype=int)]
            else:
                log.debug("robot %s link %s: skipping collision shape %s", name, link.name, kind)
                continue
            chunks.append(_placed(tris, local))
        if chunks:
            links.append((link.name, _robot_group(model, link.name), np.concatenate(chunks)))
    return model, tuple(links)


def _robot_group(model: "RobotModel", link: str) -> str:
    for arm in model.arms:
        if link in model.arm(arm).links:
            hand = link in model.arm(arm).hand_links
            return f"{arm} hand" if hand else arm
    return "body"


def _robot_joint_values(model: "RobotModel", values: RobotValues | None) -> dict[str, float]:
    full = model.home_values()
    for key, v in (values or {}).items():
        if key in model.manipulators:
            q = np.asarray(v, dtype=float).reshape(-1)
            joints = model.arm(key).joints
            if len(q) != len(joints):
                raise GroundingError(f"robot_values[{key!r}] has {len(q)} values; arm {key!r} has {len(joints)} joints")
            full.update(zip(joints, (float(x) for x in q)))
        elif key in model.limits:
            full[key] = float(v)
        else:
            raise GroundingError(f"robot_values names {key!r}, which is neither a joint nor an arm of robot "
                                 f"{model.name!r} (arms: {', '.join(model.arms)})")
    return full


def robot_parts(desc: "RobotDescription", values: RobotValues | None = None) -> list[Part]:
    """The robot's collision shapes at ``values`` (home for missing joints), one part per arm, hand and body."""
    model, links = _robot_kit(desc)
    name = desc.name
    q = _robot_joint_values(model, values)
    groups: dict[str, list[np.ndarray]] = {}
    for link, group, tris in links:
        groups.setdefault(group, []).append(_placed(tris, model.link_pose(link, q)))
    parts = []
    for group, chunks in groups.items():
        if group == "body":
            color, label = ROBOT_BODY, name
        else:
            arm = group.split()[0]
            base = ARM_COLORS[model.arms.index(arm) % len(ARM_COLORS)]
            hand = group.endswith("hand")
            color = tuple(c * HAND_DARKEN for c in base) if hand else base  # type: ignore[assignment]
            label = "" if hand else f"{name}: {arm}"
        parts.append(Part(group, label, color, np.concatenate(chunks)))  # type: ignore[arg-type]
    return parts


# --- the world ---------------------------------------------------------------------
def object_colors(names: Sequence[str], classes: Mapping[str, str] | None = None) -> dict[str, tuple[float, float, float]]:
    """A colour per object: fixed ones by class (the table), else a palette slot chosen from the name.

    The slot depends only on the name (CRC-32), with the next free slot taken
    on a clash, so an object keeps its colour when others come and go.
    """
    out: dict[str, tuple[float, float, float]] = {}
    taken: set[int] = set()
    for n in sorted(names):
        cls = (classes or {}).get(n, n)
        if cls in CLASS_COLORS:
            out[n] = CLASS_COLORS[cls]
            continue
        slot = zlib.crc32(n.encode()) % len(PALETTE)
        for k in range(len(PALETTE)):
            if (slot + k) % len(PALETTE) not in taken:
                slot = (slot + k) % len(PALETTE)
                break
        taken.add(slot)
        if len(taken) == len(PALETTE):
            taken.clear()
        out[n] = PALETTE[slot]
    return out


def _label(kb: "KnowledgeBase", name: str, cls: str) -> str:
    text = name if name == cls else f"{name} ({cls})"
    state = [" ".join(f[:1] + f[2:]) for f in kb.world.facts() if len(f) >= 2 and f[1] == name and f[0] != "on"]
    return f"{text}: {', '.join(state)}" if state else text


def scene_parts(kb: "KnowledgeBase", *, robot: str | None = None, robot_values: RobotValues | None = None,
                object_poses: Mapping[str, Pose] | None = None,
                joint_values: Mapping[str, Mapping[str, float]] | None = None,
                states: bool = True, omit: Collection[str] = ()) -> list[Part]:
    """Everything to draw: the world's objects (with a pose and a geometry) and the robot.

    :param robot: robot to draw (a robot class of the kb); default the
        world's robot (``kb.world.robot()``); none if the world has none.
    :param robot_values: joint values (see :data:`RobotValues`); home for the rest.
    :param object_poses: world poses that override the world graph's.
    :param joint_values: per articulated object, joint values that override the world graph's.
    :param states: add state facts (``filled ketchup``) to the legend labels.
    :param omit: objects to leave out (gone from the world at that moment, e.g. a cut ribbon).
    :raises GroundingError: for an override naming no drawable object, or bad robot values.
    """
    world = kb.world
    classes = world.classes()
    drawable: dict[str, Geometry] = {}
    for name in classes:
        if name in omit or (not world.has_pose(name) and name not in (object_poses or {})):
            continue
        geom = kb.get_prop(name, "geometry", default=None)
        if isinstance(geom, Geometry) and geom.shapes:
            drawable[name] = geom
    for what, given in (("object_poses", object_poses), ("joint_values", joint_values)):
        unknown = sorted(set(given or {}) - set(drawable))
        if unknown:
            raise GroundingError(f"{what} names {', '.join(map(repr, unknown))}, not a drawable object of the world "
                                 f"(objects: {', '.join(sorted(drawable)) or 'none'})")
    colors = object_colors(list(drawable), classes)
    parts = []
    for name, geom in drawable.items():
        pose = (object_poses or {}).get(name) or world.pose(name)
        jv = {**world.joint_values(name), **dict((joint_values or {}).get(name, {}))}
        unknown_j = sorted(set(jv) - {j.name for j in geom.joints})
        if unknown_j:
            raise GroundingError(f"joint values for {name!r} name {', '.join(map(repr, unknown_j))}; its joints: "
                                 f"{', '.join(j.name for j in geom.joints) or 'none'}")
        label = _label(kb, name, classes[name]) if states else name
        parts.append(Part(name, label, colors[name], geometry_triangles(geom, pose, jv)))
    robot_name = robot or world.robot()
    if robot_name:
        from .world_scene import robot_description

        parts.extend(robot_parts(robot_description(kb, robot_name), robot_values))
    elif robot_values:
        raise GroundingError("robot_values given, but the world has no robot and none was named")
    return parts


def _camera(view: str | Camera) -> Camera:
    if isinstance(view, Camera):
        return view
    try:
        return VIEWS[view]
    except KeyError:
        raise GroundingError(f"unknown view {view!r}; views: {', '.join(VIEWS)}") from None


def render_image(parts: Sequence[Part], *, view: str | Camera = "front_left", size: tuple[int, int] = (960, 720),
                 supersample: int = 2, shadows: bool = True) -> np.ndarray:
    """Rasterize ``parts`` to an ``(height, width, 3)`` float RGB array (no text)."""
    width, height = size
    if width < 16 or height < 16:
        raise GroundingError(f"image size {size} is too small (at least 16 x 16 pixels)")
    tris = [p.triangles for p in parts]
    verts = np.concatenate(tris) if tris else np.zeros((0, 3, 3))
    part_idx = np.concatenate([np.full(len(t), i) for i, t in enumerate(tris)]) if tris else np.zeros(0, int)
    colors = np.array([p.color for p in parts], dtype=float).reshape(-1, 3)
    if len(colors) == 0:
        colors = np.zeros((1, 3))
    return render(Triangles(verts, part_idx.astype(int), colors), _camera(view), width, height,
                  supersample=supersample, shadows=shadows)


def _annotate(ax: Any, parts: Sequence[Part], title: str | None, *, fontsize: float, legend: bool = True) -> None:
    from matplotlib.patches import Patch

    ax.set_axis_off()
    if title:
        ax.text(0.015, 0.985, title, transform=ax.transAxes, ha="left", va="top", fontsize=fontsize * 1.3,
                fontweight="bold", color="0.15")
    if legend:
        handles = [Patch(facecolor=p.color, edgecolor="0.25", linewidth=0.6, label=p.label) for p in parts if p.label]
        if handles:
            ax.legend(handles=handles, loc="lower left",  # over the table's front face, which says little fontsize=fontsize, frameon=True, framealpha=0.85,
                      edgecolor="0.7", borderpad=0.5, handlelength=1.2, handleheight=1.0)


def _figure(width: int, height: int, dpi: int) -> Any:
    from matplotlib.figure import Figure  # a bare Figure prints PNG through Agg; no pyplot, no display

    return Figure(figsize=(width / dpi, height / dpi), dpi=dpi)


def _save(fig: Any, path: str | Path, dpi: int) -> Path:
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi, format="png", metadata={"Software": None})
    return out


def render_scene(kb: "KnowledgeBase", *, path: str | Path, robot_values: RobotValues | None = None,
                 object_poses: Mapping[str, Pose] | None = None,
                 joint_values: Mapping[str, Mapping[str, float]] | None = None, title: str | None = None,
                 view: str | Camera = "front_left", robot: str | None = None, size: tuple[int, int] = (960, 720),
                 legend: bool = True, omit: Collection[str] = ()) -> Path:
    """Write a PNG of the world (objects and robot) exactly ``size`` pixels large.

    :param kb: the knowledge base whose world graph gives objects, poses, joint values and the robot.
    :param path: the PNG file to write (parent folders are created).
    :param robot_values: the robot's configuration (see :data:`RobotValues`); home otherwise.
    :param object_poses: world poses overriding the world graph's (a held object).
    :param joint_values: per object, joint values overriding the world graph's (a pressed pump).
    :param title: text at the top.
    :param view: a name from :data:`VIEWS` or a :class:`Camera`.
    :param robot: robot to draw instead of the world's.
    :param omit: objects to leave out.
    :returns: the path written.
    :raises GroundingError: for unknown objects, joints, views or robots.
    """
    parts = scene_parts(kb, robot=robot, robot_values=robot_values, object_poses=object_poses,
                        joint_values=joint_values, omit=omit)
    image = render_image(parts, view=view, size=size)
    dpi = 100
    fig = _figure(*size, dpi)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.imshow(image, interpolation="nearest")
    _annotate(ax, parts, title, fontsize=max(6.0, size[1] / 80.0), legend=legend)
    return _save(fig, path, dpi)


Frame = Union[tuple[Optional[RobotValues], Optional[Mapping[str, Pose]]],
              tuple[Optional[RobotValues], Optional[Mapping[str, Pose]], Optional[Mapping[str, Mapping[str, float]]]]]
"""One frame of a motion: ``(robot_values, object_poses)`` or ``(robot_values, object_poses, joint_values)``."""


def render_frames(kb: "KnowledgeBase", frames: Sequence[Frame], *, path: str | Path,
                  titles: Sequence[str] | None = None, title: str | None = None, columns: int = 3,
                  view: str | Camera = "front_left", robot: str | None = None,
                  cell_size: tuple[int, int] = (480, 360), omit: Sequence[Collection[str]] | None = None) -> Path:
    """Write a contact sheet PNG of a motion: ``columns`` frames per row (6 frames: 2 × 3).

    :param frames: per frame ``(robot_values, object_poses)`` or
        ``(robot_values, object_poses, joint_values)``; ``None`` entries mean the world's.
    :param titles: a caption per frame (default ``1``, ``2``, ...).
    :param title: a heading over the sheet.
    :param cell_size: pixels per frame; the sheet is ``columns * w`` by ``rows * h`` (plus a heading band).
    :param omit: per frame, objects to leave out.
    :returns: the path written.
    :raises GroundingError: for no frames, a malformed frame, or as :func:`render_scene`.
    """
    if not frames:
        raise GroundingError("render_frames needs at least one frame")
    if titles is not None and len(titles) != len(frames):
        raise GroundingError(f"{len(titles)} titles for {len(frames)} frames")
    if omit is not None and len(omit) != len(frames):
        raise GroundingError(f"{len(omit)} omit sets for {len(frames)} frames")
    if columns < 1:
        raise GroundingError(f"columns must be at least 1, got {columns}")
    cols = min(columns, len(frames))
    rows = math.ceil(len(frames) / cols)
    w, h = cell_size
    head = int(round(h * 0.12)) if title else 0
    width, height = cols * w, rows * h + head
    dpi = 100
    fig = _figure(width, height, dpi)
    for i, frame in enumerate(frames):
        if not isinstance(frame, (tuple, list)) or len(frame) not in (2, 3):
            raise GroundingError(f"frame {i}: expected (robot_values, object_poses[, joint_values]), got {frame!r:.80}")
        rv, op = frame[0], frame[1]
        jv = frame[2] if len(frame) == 3 else None  # type: ignore[misc]
        parts = scene_parts(kb, robot=robot, robot_values=rv, object_poses=op, joint_values=jv, states=False,
                            omit=omit[i] if omit is not None else ())
        image = render_image(parts, view=view, size=cell_size)
        r, c = divmod(i, cols)
        ax = fig.add_axes((c * w / width, (height - head - (r + 1) * h) / height, w / width, h / height))
        ax.imshow(image, interpolation="nearest")
        caption = titles[i] if titles is not None else str(i + 1)
        _annotate(ax, parts, None, fontsize=max(6.0, h / 60.0), legend=(i == 0))
        ax.text(0.98, 0.03, caption, transform=ax.transAxes, ha="right", va="bottom", fontsize=max(7.0, h / 40.0),
                color="0.1", bbox={"facecolor": "white", "edgecolor": "0.7", "alpha": 0.85, "pad": 2.5})
    if title:
        fig.text(0.5, 1.0 - head / height / 2.0, title, ha="center", va="center", fontsize=max(8.0, head / 2.5),
                 fontweight="bold", color="0.15")
    return _save(fig, path, dpi)
