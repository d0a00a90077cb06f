"""CLI commands over a written trace: ``replay`` (the motion rebuilt without planning) and ``report`` (HTML).

``pragmata replay TRACE.json`` rebuilds the run's motion from the trace alone
(:func:`grounding.replay.replay`), prints where every object ends and how far
that is from the pose the run recorded, and exits 1 if any is off by more
than a millimetre; with ``--animate out.gif --scene SCENE.yaml`` it also
films it (the scene gives the objects' geometry). ``pragmata report
TRACE.json -o run.html`` writes one self-contained HTML page
(:func:`grounding.report.write_report`); ``pragmata view TRACE.json --scene
SCENE.yaml -o run3d.html`` an interactive 3D view that plays the motion
(:func:`grounding.view3d.write_view`, three.js); ``pragmata export-bag TRACE.json
-o run_bag`` a ROS 2 bag (:func:`grounding.bag.write_bag`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from kb import extras
from kb.errors import GroundingError, where

from .common import PATH, app, echo, fail, handle_errors, ontology_option, open_kb, table_text

__all__ = ["export_bag", "read_trace", "replay", "report", "view"]

_trace_argument = click.argument("trace", type=PATH, help="A trace written by 'pragmata run --trace'.")


def _fps_option(default: float) -> Any:
    return click.option("--fps", type=float, default=default, help="Frames per second of the animation.")


def _frames_option(default: int) -> Any:
    return click.option("--max-frames", type=int, default=default, help="At most this many frames in the animation.")


#: largest distance (m) between a replayed and a recorded final pose that ``replay`` accepts
TOLERANCE = 0.001


def read_trace(path: Path) -> dict[str, Any]:
    """A trace file, parsed and validated against the trace schema (:func:`grounding.trace.read_trace`).

    :raises GroundingError: naming the file (and line for JSON syntax errors).
    """
    from grounding.trace import read_trace as read

    return read(path)


def _in_file(trace: Path, e: GroundingError) -> GroundingError:
    """``e`` naming the trace file when it is about the trace's content (:func:`grounding.replay.check_motion`)."""
    return GroundingError(f"{where(trace)}: {e}") if getattr(e, "in_trace", False) else e


@app.command()
@_trace_argument
@click.option("--animate", type=PATH, help="Also write the motion as a film (.gif or .mp4); needs --scene.")
@click.option("--scene", "-s", type=PATH, help="The run's scene file (the objects' geometry, for --animate).")
@_fps_option(8.0)
@_frames_option(120)
@ontology_option
def replay(trace: Path, animate: Path | None, scene: Path | None, fps: float, max_frames: int,
           ontology: tuple[Path, ...]) -> None:
    """Rebuild a run's motion from its trace alone (no planning); print where each object ends."""
    if animate is not None and scene is None:
        raise fail("--animate needs --scene: the scene file gives the objects' geometry", 2)
    if animate is not None:  # the 'films' extra, checked before the replay
        extras.require("imageio", *(("imageio_ffmpeg",) if animate.suffix.lower() == ".mp4" else ()),
                       what=f"--animate {animate.name}")
    with handle_errors():
        data = read_trace(trace)
        from grounding.replay import final_poses, pose_of
        from grounding.replay import replay as replay_motion

        from grounding.replay import final_robot_mismatch

        try:
            frames = replay_motion(data)  # refuses a motion that does not fit the robot's URDF
        except GroundingError as e:
            raise _in_file(trace, e) from None
        ends = final_poses(frames)
        joints_off = final_robot_mismatch(data, frames)
        recorded = {n: pose_of(p) for n, p in data["motion"]["final"]["objects"].items()}
        rows, off = [], []
        for name in sorted(set(ends) | set(recorded)):
            if name not in ends or name not in recorded:
                rows.append([name, "-" if name not in ends else " ".join(f"{c:.4f}" for c in ends[name].p),
                             "missing in the " + ("replay" if name not in ends else "trace")])
                off.append(name)
                continue
            d = ends[name].distance(recorded[name])[0]
            rows.append([name, " ".join(f"{c:.4f}" for c in ends[name].p), f"{d * 1000:.3f}"])
            if d > TOLERANCE:
                off.append(name)
        if animate is not None:
            assert scene is not None
            from grounding.animate import animate as film

            from .plan_cmds import open_scene

            kb = open_kb(ontology)
            open_scene(kb, scene, data["robot"], seed=int(data.get("seed", 0)))
            film(kb, data, animate, fps=fps, max_frames=max_frames)
    echo(f"replayed {len(frames)} frames, {frames[-1].time:.1f} s of motion, from {trace}")
    echo(table_text(["object", "final position (m)", "off the recorded pose (mm)"], rows))
    if animate is not None:
        echo(f"animation written to {where(animate)}", err=True)
    if off:
        raise fail(f"the replay does not end where the run did: {', '.join(off)}")
    if joints_off:
        shown = ", ".join(joints_off[:5]) + (f" and {len(joints_off) - 5} more" if len(joints_off) > 5 else "")
        raise fail(f"the replay does not end where the run did: the robot's final joints differ from the "
                   f"trace's motion/final/robot: {shown}")


@app.command()
@_trace_argument
@click.option("--output", "-o", type=PATH, default=Path("run.html"), help="The HTML file to write.")
@click.option("--animation", type=PATH, help="A film of the run (.gif or .mp4) to embed.")
@click.option("--image", type=PATH, multiple=True, help="A picture to embed (repeatable).")
@click.option("--scene", "-s", type=PATH, help="The run's scene file: adds pictures of the start, the end and the "
              "motion (the attempt tree is always drawn).")
@ontology_option
def report(trace: Path, output: Path, animation: Path | None, image: tuple[Path, ...], scene: Path | None,
           ontology: tuple[Path, ...]) -> None:
    """Write one self-contained HTML page for a run: plan, attempt tree, pictures, animation, timings."""
    import tempfile

    with handle_errors():
        data = read_trace(trace)
        from grounding.report import write_report
        from grounding.run_pictures import run_pictures

        with tempfile.TemporaryDirectory(prefix="pragmata-report-") as tmp:
            if scene is not None:
                from .plan_cmds import open_scene

                kb = open_kb(ontology)
                open_scene(kb, scene, data["robot"], seed=int(data.get("seed", 0)))
                drawn = run_pictures(kb, data, tmp)
            else:
                from grounding.plots import plot_attempt_tree

                drawn = [plot_attempt_tree(data, Path(tmp) / "attempts.png")]
            out = write_report(trace, output, images=[*drawn, *image], animation=animation)
    echo(f"report written to {where(out)}" + ("" if scene is not None else
         " (the attempt tree only: --scene SCENE adds the start, final and motion pictures)"), err=True)


@app.command()
@_trace_argument
@click.option("--scene", "-s", type=PATH, required=True, help="The run's scene file (the objects' geometry).")
@click.option("--output", "-o", type=PATH, default=Path("run3d.html"), help="The HTML file to write.")
@_fps_option(10.0)
@_frames_option(200)
@ontology_option
def view(trace: Path, scene: Path, output: Path, fps: float, max_frames: int, ontology: tuple[Path, ...]) -> None:
    """Write an interactive 3D view of a run (three.js, one self-contained HTML file) that plays its motion."""
    with handle_errors():
        data = read_trace(trace)
        from grounding.view3d import write_view

        from .plan_cmds import open_scene

        kb = open_kb(ontology)
        open_scene(kb, scene, data["robot"], seed=int(data.get("seed", 0)))
        try:
            out = write_view(kb, data, output, fps=fps, max_frames=max_frames)
        except GroundingError as e:
            raise _in_file(trace, e) from None
    echo(f"3D view written to {where(out)}", err=True)


@app.command("export-bag")
@_trace_argument
@click.option("--output", "-o", type=PATH, required=True, help="The bag directory to write (it must not exist).")
def export_bag(trace: Path, output: Path) -> None:
    """Export a run as a ROS 2 bag (MCAP): joint states, commanded trajectories, object poses as tf."""
    with handle_errors():
        data = read_trace(trace)
        from grounding.bag import write_bag

        out = write_bag(data, output)
    counts = ", ".join(f"{n} {topic}" for topic, n in out.counts.items())
    echo(f"bag written to {where(out.path)}: {counts} ({out.joint_states} joint states, {out.seconds:.1f} s)",
         err=True)
