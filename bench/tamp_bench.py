"""Benchmark on the field's task-and-motion-planning problems (docs/tamp.md).

Per problem and robot, seeds 0 .. N-1 (20 by default), each run what the
problem's task script does (plan, ground with backtracking and replanning,
execute in SAPIEN's physics) through the public ``run_task``, with a fixed
budget stated in work, never in wall-clock time: at most ``max_attempts``
simulated alternatives per plan, ``max_replans`` replans, and
``motion_budget`` collision checks per RRT-Connect attempt (the defaults of
:class:`grounding.simstate.Settings` unless given). Printed as a Markdown
table: success rate, median and max wall time, the medians of its parts
(symbolic planning, IK, collision checks, motion planning, execution), of
attempts, backtracks, replans, failure facts written (``unreachable``) and
obstacle facts (``obstructs``), and the plan
length; where PDDLStream was measured on the same problem (docs/benchmarks.md),
its result is printed beside, with its source.

Run: ``python bench/tamp_bench.py [--seeds 20] [--only packed ...] [--robots justin pr2 panda]``
(long: run it in the background with output to a file).
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from grounding.simstate import Settings  # noqa: E402
from reasoner.progress import to_stderr  # noqa: E402
from reasoner.run import RunResult  # noqa: E402
from runs import PARTS, median, parts, timed_run  # noqa: E402

#: (problem label, scene file, settings the task script passes)
PROBLEMS: tuple[tuple[str, str, dict[str, Any]], ...] = (
    ("kitchen", "kitchen", {}),
    ("packed", "packed", {"placement": "packing"}),
    ("sorting", "sorting", {}),
    ("tower", "tower", {}),
    ("packed-uniform", "packed", {}),  # the uniform sampler of the paper scenes
    ("blocked", "blocked", {}),  # the blocker must be moved first (closing the loop)
    ("nonmonotonic", "nonmonotonic", {}),  # Lagriffoul et al.: the blocker leaves its goal and comes back
)
#: PDDLStream on this machine kind (measured here, rebuilt from source; docs/benchmarks.md):
#: adaptive, ff-wastar3, its PR2 with a mobile base, IKFast, kinematic replay only, no physics
PDDLSTREAM = {
    "packed": "PDDLStream (PR2, no physics): 6/7 in 120 s, median 69 s (40-114 s), plan length 20",
    "blocked": "PDDLStream (PR2, no physics): 5/5, median 48 s (18-100 s), plan length 8-16",
}


@dataclass(frozen=True)
class Sample:
    """One run: success, wall time, the trace's time per part, counts, plan length, why it failed."""

    ok: bool
    wall: float
    parts: dict[str, float]
    attempts: int
    backtracks: int
    replans: int
    unreachable: int
    obstacles: int
    length: int
    why: str


def why_failed(res: RunResult) -> str:
    """How a failed run ended (:attr:`RunResult.ending`) and, for a grounding failure, the last plan's reason."""
    failure = res.trace.plans[-1].failure if res.trace.plans else None
    detail = str(failure["reason"]) if failure and failure.get("reason") else res.message.splitlines()[0]
    return f"{res.ending}: {detail}"[:200]


def run_once(scene: str, robot: str | None, seed: int, settings: dict[str, Any], max_replans: int) -> Sample:
    res, wall = timed_run(ROOT / "scenes" / f"{scene}.yaml", seed, robot=robot, settings=settings,
                          max_replans=max_replans)
    tr = res.trace
    kinds = [f[0] for f in res.failures]
    return Sample(res.success, wall, parts(res), len(tr.attempts), tr.backtracks, tr.replans,
                  kinds.count("unreachable"), kinds.count("obstructs"), len(res.steps),
                  "" if res.success else why_failed(res))


def row(label: str, robot: str, samples: list[Sample]) -> str:
    """One Markdown table row: success rate, wall median and max, medians of the parts and counts."""
    ok = sum(s.ok for s in samples)
    lengths = sorted({s.length for s in samples if s.ok})
    cells = [label, robot, f"{ok}/{len(samples)}", f"{median([s.wall for s in samples]):.1f}",
             f"{max(s.wall for s in samples):.1f}",
             *(f"{median([s.parts[k] for s in samples]):.2f}" for k in PARTS),
             *(f"{median([float(getattr(s, k)) for s in samples]):g}"
               for k in ("attempts", "backtracks", "replans", "unreachable", "obstacles")),
             ("-".join(str(n) for n in sorted({lengths[0], lengths[-1]})) if lengths else "-")]
    return "| " + " | ".join(cells) + " |"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=20, help="seeds 0 .. N-1 per problem and robot")
    ap.add_argument("--only", nargs="*", help="only these problems (" + ", ".join(p[0] for p in PROBLEMS) + ")")
    ap.add_argument("--robots", nargs="*", default=["justin", "pr2", "panda"], help="robots (default: justin pr2 panda)")
    ap.add_argument("--max-attempts", type=int, default=Settings.max_attempts)
    ap.add_argument("--max-replans", type=int, default=3)
    ap.add_argument("--motion-budget", type=int, default=Settings.motion_budget)
    ap.add_argument("--quiet", "-q", action="store_true", help="no progress lines on stderr (also PRAGMATA_QUIET=1)")
    args = ap.parse_args(argv)
    say = to_stderr(args.quiet) or (lambda text: None)
    logging.disable(logging.WARNING)
    budget = {"max_attempts": args.max_attempts, "motion_budget": args.motion_budget}
    rows = []
    t_all = time.perf_counter()
    print(f"{args.seeds} seeds (0-{args.seeds - 1}) per problem and robot. Budget per run: at most"
          f" {args.max_attempts} simulated alternatives per plan, {args.max_replans} replans,"
          f" {args.motion_budget} collision checks per RRT-Connect attempt (no wall-clock limit). Times in seconds:"
          " wall median and max, parts as medians (collision = checks outside IK and motion planning).\n")
    head = ["problem", "robot", "success", "wall median", "wall max", *PARTS, "attempts", "backtracks", "replans",
            "unreachable facts", "obstacle facts", "plan length"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head), flush=True)
    for robot in args.robots:
        for label, scene, extra in PROBLEMS:
            if args.only and label not in args.only:
                continue
            samples = []
            for seed in range(args.seeds):
                s = run_once(scene, robot, seed, {**extra, **budget}, args.max_replans)
                samples.append(s)
                say(f"  {label} ({robot}) seed {seed}: {'ok' if s.ok else 'FAILED ' + s.why} "
                    f"{s.wall:.1f} s, {s.attempts} attempts, {s.backtracks} backtracks, {s.replans} replans")
            rows.append((label, robot, samples))
            print(row(label, robot, samples), flush=True)
    print(f"\ntotal {time.perf_counter() - t_all:.0f} s")
    shown = {label.split("-")[0] for label, _, _ in rows}
    peers = [(k, v) for k, v in PDDLSTREAM.items() if k in shown]
    if peers:
        print("\nPublished peer on the same problem (measured on this machine kind, docs/benchmarks.md):\n")
        for k, v in peers:
            print(f"- {k}: {v}")
    failed = [(label, robot, seed, s.why) for label, robot, samples in rows for seed, s in enumerate(samples)
              if not s.ok]
    if failed:
        print("\nFailed runs:\n")
        for label, robot, seed, why in failed:
            print(f"- {label} ({robot}) seed {seed}: {why}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
