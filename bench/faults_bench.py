"""Benchmark of execution faults and recovery: success rate over seeded runs with fault probability p.

Each run is ``pragmata run SCENE --seed N --faults P``: plan, ground, execute
step by step in SAPIEN with seeded faults (a slip per grasp, a displacement
per step, each with probability P; :mod:`grounding.faults`), monitored, and
recovered by replanning from the observed state (at most ``--max-recoveries``).
Per scene it prints, as a Markdown table: runs, successes, runs with a fault,
the mean number of recoveries, the mean recovery time (from the deviation
being seen to the end of the run or the next recovery: observing, writing the
world, replanning, regrounding and executing the rest) and the median wall time. A failed run's reason is printed below.

Run: ``python bench/faults_bench.py [--runs 50] [--p 0.25] [--only pick_and_place ...]``
(50 runs per scene take long on a 2-core machine: run it in the background).
"""

from __future__ import annotations

import argparse
import logging
import statistics
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from runs import median, timed_run  # noqa: E402

SCENES = ("pick_and_place", "serve_ketchup_bottle")


@dataclass(frozen=True)
class Sample:
    ok: bool
    faults: int
    recoveries: int
    recovery_seconds: tuple[float, ...]
    wall: float
    message: str


def run_once(scene: str, seed: int, p: float, max_recoveries: int) -> Sample:
    res, wall = timed_run(ROOT / "scenes" / f"{scene}.yaml", seed,
                          settings={"faults": p, "max_recoveries": max_recoveries})
    faults = res.trace.execution.get("faults", [])
    ends = [float(r["at"]) for r in res.recoveries[1:]] + [float(res.trace.times.get("total", wall))]
    spans = tuple(end - float(r["at"]) for r, end in zip(res.recoveries, ends))
    return Sample(res.success, len(faults), len(res.recoveries), spans, wall, res.message.splitlines()[-1])


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=50)
    ap.add_argument("--p", type=float, default=0.25)
    ap.add_argument("--max-recoveries", type=int, default=3)
    ap.add_argument("--only", nargs="*", default=None)
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.ERROR)
    rows = []
    failures = []
    for scene in SCENES:
        if args.only and scene not in args.only:
            continue
        samples = []
        for seed in range(args.runs):
            s = run_once(scene, seed, args.p, args.max_recoveries)
            samples.append(s)
            print(f"{scene} seed {seed}: {'ok' if s.ok else 'FAILED'}, {s.faults} fault(s), "
                  f"{s.recoveries} recovery(ies), {s.wall:.1f} s", file=sys.stderr, flush=True)
            if not s.ok:
                failures.append(f"{scene} seed {seed}: {s.message}")
        rec = [x for s in samples for x in s.recovery_seconds]
        rows.append([scene, str(len(samples)), f"{sum(s.ok for s in samples)} "
                     f"({100 * sum(s.ok for s in samples) / len(samples):.0f}%)",
                     str(sum(1 for s in samples if s.faults)),
                     f"{statistics.mean(s.recoveries for s in samples):.2f}",
                     f"{statistics.mean(rec):.2f}" if rec else "-",
                     f"{median(s.wall for s in samples):.1f}"])
    head = ["scene", "runs", "success", "runs with a fault", "mean recoveries", "mean s per recovery",
            "median wall s"]
    print(f"p = {args.p}, max recoveries {args.max_recoveries}\n")
    print("| " + " | ".join(head) + " |")
    print("|" + "|".join("---" for _ in head) + "|")
    for r in rows:
        print("| " + " | ".join(r) + " |")
    for f in failures:
        print(f"- {f}")


if __name__ == "__main__":
    main()
