"""What the run benchmarks share (scenes, robots, tamp, faults): one timed run of a scene file, its parts, medians.

The bench scripts put the repository root on ``sys.path`` before importing this module.
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path
from typing import Any, Iterable

from kb import load_kb, load_scene
from reasoner.run import RunResult, run_task

#: the parts of a run's time, as the trace names them
PARTS = ("planning", "ik", "collision", "motion", "execution")


def timed_run(path: Path, seed: int, *, robot: str | None = None, **run_args: Any) -> tuple[RunResult, float]:
    """Load a fresh kb and the scene file (its robot replaced by ``robot`` if given), run its goal; the result
    and the wall time of ``run_task`` alone."""
    kb = load_kb(use_env=False)
    sc = load_scene(kb, path, robot=robot, seed=seed)
    t0 = time.perf_counter()
    res = run_task(kb, sc.goal or "", robot=robot, seed=seed, scene=sc.name, **run_args)
    return res, time.perf_counter() - t0


def parts(res: RunResult) -> dict[str, float]:
    """Seconds per part of the run (:data:`PARTS`), from its trace."""
    return {k: float(res.trace.times.get(k, 0.0)) for k in PARTS}


def median(values: Iterable[float]) -> float:
    """The median, 0 for no values."""
    values = list(values)
    return statistics.median(values) if values else 0.0
