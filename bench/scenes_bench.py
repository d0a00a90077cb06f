"""Benchmark of the paper's experiments: every scene, several seeds, end to end.

Each run is what ``pragmata run SCENE --seed N`` does (plan, ground with
backtracking and replanning, execute in SAPIEN's physics), through the public
``run_task``. Per scene and robot it prints the success rate and the medians
of the wall time and its parts — symbolic planning, IK, collision checks,
motion planning (RRTConnect and Cartesian paths), physics execution — and of
the number of attempts, backtracks and replans, as a Markdown table.

Run: ``python bench/scenes_bench.py [--seeds 5] [--only cut_ribbon ...]``.
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from reasoner.progress import to_stderr  # noqa: E402
from runs import PARTS, median, parts, timed_run  # noqa: E402

#: (scene, robot or None for the scene's own)
CASES: tuple[tuple[str, str | None], ...] = (
    ("pick_and_place", None),
    ("serve_ketchup_bottle", None),
    ("serve_ketchup_dispenser", None),
    ("cut_ribbon", None),
    ("serve_ketchup_both", None),
    ("serve_ketchup_both", "single_arm"),
)


@dataclass(frozen=True)
class Sample:
    """One run: success, wall time, the trace's time per part, attempts, backtracks, replans."""

    ok: bool
    wall: float
    parts: dict[str, float]
    attempts: int
    backtracks: int
    replans: int
    how: str  # the serve / cut template that was executed, for the both-containers scene


def run_once(scene: str, robot: str | None, seed: int) -> Sample:
    res, wall = timed_run(ROOT / "scenes" / f"{scene}.yaml", seed, robot=robot)
    tr = res.trace
    last = res.steps[-1].template if res.steps else "-"
    return Sample(res.success, wall, parts(res), len(tr.attempts), tr.backtracks, tr.replans, last)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=5, help="seeds 0 .. N-1 per scene")
    ap.add_argument("--only", nargs="*", help="only these scenes")
    ap.add_argument("--quiet", "-q", action="store_true", help="no progress lines on stderr (also PRAGMATA_QUIET=1)")
    args = ap.parse_args(argv)
    say = to_stderr(args.quiet) or (lambda text: None)
    logging.disable(logging.WARNING)
    rows = []
    t_all = time.perf_counter()
    for scene, robot in CASES:
        if args.only and scene not in args.only:
            continue
        samples = []
        for seed in range(args.seeds):
            s = run_once(scene, robot, seed)
            samples.append(s)
            say(f"  {scene} ({robot or 'scene robot'}) seed {seed}: {'ok' if s.ok else 'FAILED'} "
                f"{s.wall:.1f} s, {s.attempts} attempts, {s.backtracks} backtracks, {s.replans} replans")
        rows.append((scene, robot or "justin", samples))
    print(f"\n{args.seeds} seeds per scene, total {time.perf_counter() - t_all:.0f} s; times are medians in "
          "seconds (collision = collision checks outside IK and motion planning)\n")
    head = ["scene", "robot", "success", "wall", *PARTS, "attempts", "backtracks", "replans", "served/cut by"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for scene, robot, samples in rows:
        ok = sum(s.ok for s in samples)
        hows = sorted({s.how for s in samples})
        cells = [scene, robot, f"{ok}/{len(samples)}", f"{median([s.wall for s in samples]):.1f}",
                 *(f"{median([s.parts[k] for s in samples]):.2f}" for k in PARTS),
                 f"{median([float(s.attempts) for s in samples]):g}",
                 f"{median([float(s.backtracks) for s in samples]):g}",
                 f"{median([float(s.replans) for s in samples]):g}", ", ".join(hows)]
        print("| " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
