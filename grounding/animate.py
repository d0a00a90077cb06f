"""A run's motion as a film: the trace's trajectories rendered frame by frame to GIF or MP4.

:func:`animate` replays the trace (:func:`grounding.replay.replay`: the
recorded joint rows, grasps and releases, nothing planned), samples the motion
at a fixed rate (``fps``, at most ``max_frames`` frames), draws every frame
with the project's rasterizer (:func:`grounding.render.scene_parts` and
:func:`~grounding.render.render_image`: no GPU) and writes the file with
``imageio`` (GIF through Pillow; MP4 through ``imageio-ffmpeg``, which ships
its own ffmpeg). Each frame names the step and the attempt being executed
(``2 place: plan_to (place_8)``) and the time, drawn with Pillow's built-in
font. The named views stand the robot at the origin; a mobile robot's film
moves the view with its base (by the base joints' x and y in each frame), so
the robot stays in the picture wherever it drives.

The geometry comes from the knowledge base (``kb``: the object shapes), the
motion from the trace only. Deterministic: the same trace gives the same
frames; a GIF's bytes are the same too (tested).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np

from kb.errors import GroundingError

from .replay import ReplayFrame, frames_at, replay

if TYPE_CHECKING:
    from kb.knowledge import KnowledgeBase

    from .render_raster import Camera

__all__ = ["FORMATS", "animate", "following", "frame_view", "render_motion"]

#: file suffixes :func:`animate` writes
FORMATS = (".gif", ".mp4")


def _caption(image: np.ndarray, lines: Sequence[str]) -> np.ndarray:
    """``image`` (uint8 RGB) with ``lines`` in a white band at the top left."""
    from PIL import Image, ImageDraw, ImageFont

    pic = Image.fromarray(image)
    draw = ImageDraw.Draw(pic)
    font = ImageFont.load_default()
    y = 4
    for text in lines:
        left, top, right, bottom = draw.textbbox((6, y), text, font=font)
        draw.rectangle((left - 3, top - 2, right + 3, bottom + 2), fill=(255, 255, 255))
        draw.text((6, y), text, fill=(25, 25, 25), font=font)
        y = int(bottom) + 5
    return np.asarray(pic)


def frame_view(kb: "KnowledgeBase", frame: ReplayFrame) -> dict[str, Any]:
    """What to draw of one replayed frame (the keyword arguments of :func:`grounding.render.scene_parts`):
    the robot, the objects' poses and joints, and the objects the motion has removed by then (a cut ribbon)."""
    drawable = set(kb.world.classes())
    poses = {n: p for n, p in frame.poses.items() if n in drawable}
    return {"robot_values": dict(frame.robot), "object_poses": poses,
            "joint_values": {n: v for n, v in frame.joints.items() if n in poses},
            "omit": {n for n in drawable if n not in frame.poses and kb.world.has_pose(n)}}


def following(view: str, robot_values: Mapping[str, float]) -> "str | Camera":
    """The named ``view`` moved by a mobile base's x and y in ``robot_values`` (the view itself for a robot
    without base joints): a :class:`grounding.render.Camera`, or the name."""
    from .render import VIEWS
    from .robots.prepare import BASE_JOINTS

    if BASE_JOINTS[0] not in robot_values or view not in VIEWS:
        return view
    cam = VIEWS[view]
    dx, dy = float(robot_values[BASE_JOINTS[0]]), float(robot_values.get(BASE_JOINTS[1], 0.0))
    return dataclasses.replace(cam, eye=(cam.eye[0] + dx, cam.eye[1] + dy, cam.eye[2]),
                               target=(cam.target[0] + dx, cam.target[1] + dy, cam.target[2]))


def render_motion(kb: "KnowledgeBase", frames: Sequence[ReplayFrame], *, size: tuple[int, int] = (480, 360),
                  view: str = "front_left", title: str = "", robot: str | None = None) -> list[np.ndarray]:
    """Each replayed frame drawn as a ``(height, width, 3)`` uint8 image with its caption.

    Objects the world no longer has a pose for (a cut ribbon) are drawn from the frame's poses while it
    holds one.
    """
    from .render import render_image, scene_parts

    images = []
    for f in frames:
        parts = scene_parts(kb, robot=robot, states=False, **frame_view(kb, f))
        rgb = render_image(parts, view=following(view, f.robot), size=size, supersample=2)
        image = (np.clip(rgb, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
        lines = [title] if title else []
        lines.append(f"t = {f.time:5.2f} s   {f.caption}")
        images.append(_caption(image, lines))
    return images


def animate(kb: "KnowledgeBase", trace: Mapping[str, Any], path: str | Path, *, fps: float = 8.0,
            max_frames: int = 120, size: tuple[int, int] = (480, 360), view: str = "front_left",
            step: float = 0.05) -> Path:
    """Write the run's motion to ``path`` (``.gif`` or ``.mp4``); see the module docstring.

    :param kb: the knowledge base whose world gives the objects' geometry.
    :param trace: the run's trace (as :meth:`grounding.trace.Trace.to_json` writes it).
    :param fps: frames per second of the film (the motion plays at the times of its commanded trajectories).
    :param max_frames: upper bound on the frames; a longer run is sampled more sparsely.
    :param step: joint resolution (rad) of the replay the frames are sampled from.
    :returns: the path written.
    :raises GroundingError: for an unknown suffix, a trace without motion, or bad sizes.
    """
    import imageio.v3 as iio

    out = Path(path)
    suffix = out.suffix.lower()
    if suffix not in FORMATS:
        raise GroundingError(f"cannot write an animation to {out}: the suffix must be one of {', '.join(FORMATS)}")
    if max_frames < 2:
        raise GroundingError(f"max_frames must be at least 2, got {max_frames}")
    frames = frames_at(replay(trace, step=step), fps, max_frames=max_frames)
    title = f"{trace.get('scene') or 'run'}  seed {trace.get('seed', 0)}  {trace.get('goal', '')}"
    images = render_motion(kb, frames, size=size, view=view, title=title, robot=str(trace["robot"]))
    out.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".gif":
        iio.imwrite(out, np.stack(images), extension=".gif", duration=int(round(1000.0 / fps)), loop=0)
    else:
        try:
            iio.imwrite(out, np.stack(images), extension=".mp4", plugin="FFMPEG", fps=fps, codec="libx264",
                        macro_block_size=8, ffmpeg_log_level="error")
        except ImportError as e:  # imageio-ffmpeg missing
            raise GroundingError(f"cannot write {out}: MP4 needs the package imageio-ffmpeg ({e})") from None
    return out
