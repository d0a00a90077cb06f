"""The pictures of a run, made from its trace: the start, the end, a sheet of the motion, the attempt tree.

:func:`run_pictures` needs only the trace and a knowledge base holding the
run's scene (for the objects' geometry; ``pragmata report`` loads the scene the
trace holds, :mod:`grounding.trace_scene`): the motion is replayed from the
trace (:func:`grounding.replay.replay`, nothing planned), so ``pragmata
report TRACE`` draws the same pictures as the demo that ran the task. Without motion (a run that found no plan) only the attempt tree is drawn.
Objects a run removed (a cut ribbon) are left out of the frames after their
removal.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, Sequence

from .animate import frame_view
from .replay import ReplayFrame, replay

if TYPE_CHECKING:
    from kb.knowledge import KnowledgeBase

__all__ = ["run_pictures", "sheet_frames"]


def sheet_frames(frames: Sequence[ReplayFrame], count: int = 6) -> list[ReplayFrame]:
    """``count`` frames evenly spaced from the first to the last (all of them if there are fewer)."""
    n = len(frames)
    if n <= count:
        return list(frames)
    return [frames[k] for k in sorted({round(i * (n - 1) / (count - 1)) for i in range(count)})]


def run_pictures(kb: "KnowledgeBase", trace: Mapping[str, Any], outdir: str | Path, *, name: str | None = None,
                 sheet: int = 6) -> list[Path]:
    """Write the run's pictures as PNG files into ``outdir``; return their paths (start, final, motion, tree).

    :param kb: a knowledge base holding the run's scene (objects, their geometry, the robot).
    :param trace: the trace document (validated by the caller).
    :param name: the files' stem (default the trace's scene name, else ``run``).
    :param sheet: keyframes on the motion sheet.
    :raises GroundingError: for a trace whose objects or joints the scene does not have.
    """
    from .plots import plot_attempt_tree
    from .render import render_frames, render_scene

    out = Path(outdir)
    stem = name or str(trace.get("scene") or "run")
    label = stem.replace("_", " ")
    paths: list[Path] = []
    if trace.get("motion"):
        frames = replay(trace)
        for when, f in (("start", frames[0]), ("final", frames[-1])):
            paths.append(render_scene(kb, path=out / f"{stem}_{when}.png", title=f"{label}: {when}",
                                      **frame_view(kb, f)))
        picks = sheet_frames(frames, sheet)
        cells = [frame_view(kb, f) for f in picks]
        paths.append(render_frames(kb, [(c["robot_values"], c["object_poses"], c["joint_values"]) for c in cells],
                                   path=out / f"{stem}_motion.png", omit=[c["omit"] for c in cells],
                                   titles=[f"{f.time:.1f} s  {f.caption}" for f in picks],
                                   title=f"{label}: motion ({len(picks)} of {len(frames)} frames)"))
    paths.append(plot_attempt_tree(trace, out / f"{stem}_attempts.png"))
    return paths
