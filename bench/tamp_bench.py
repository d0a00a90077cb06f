"""Benchmark on the field's task-and-motion-planning problems (docs/tamp.md).

Per problem and robot, seeds 0 .. N-1 (20 by default), each run what the
problem's task script does (plan, ground with backtracking and replanning,
execute in SAPIEN's physics) through the public ``run_task``, with a fixed
budget stated in work, never in wall-clock time: at most ``max_attempts``
simulated alternatives per plan, ``max_replans`` replans, and
``motion_budget`` collision checks per RRT-Connect attempt (the defaults of
:class:`grounding.simstate.Settings` unless given). Printed as a Markdown
table: success rate, median and max wall time, the medians of its parts
(symbolic planning, IK, collision checks, the arms' motion planning, a mobile
base's placement and motion, execution), of attempts, backtracks, replans,
failure facts written (``unreachable``), obstacle facts (``obstructs``) and
base moves, and the plan length; where PDDLStream was measured on the same
problem (docs/benchmarks.md), its result is printed beside, with its source.

``--sweep FILE`` runs another sweep file: ``bench/tamp_mobile.yaml`` holds the
mobile problems (PDDLStream's ``packed`` and ``blocked`` in their own layout,
``blocked`` with a spare, the kitchen on three counters, two rooms) on the
mobile PR2 and the mobile justin (docs/mobile.md).

The runs are a sweep (:mod:`reasoner.sweep`, ``pragmata sweep``) on a local
Dask cluster of ``--workers`` processes (1 by default: one run at a time, as
before); ``--out DIR`` also writes its CSV, Parquet, traces and plots.

With ``--experience`` the seeds of a problem and robot run as a chain that reuses what the runs before
learned (failure facts, the alternatives that worked: the sweep's ``experience: true``).

Run: ``python bench/tamp_bench.py [--sweep bench/tamp_mobile.yaml] [--seeds 20] [--only packed ...]
[--robots justin pr2 panda] [--workers 2] [--experience]``
(long: run it in the background with output to a file).
"""

from __future__ import annotations

import argparse
import logging
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from grounding.simstate import Settings  # noqa: E402
from reasoner.progress import to_stderr  # noqa: E402
from reasoner.sweep import Outcome, Row, Sweep, run_sweep, sweep_from_yaml, write_results  # noqa: E402
from reasoner.sweep.plots import write_pages  # noqa: E402
from reasoner.sweep.results import SUMMARY_HEAD, summary_rows  # noqa: E402

#: the problems, robots and seeds by default: the sweep file ``pragmata sweep`` runs too
DEFAULT = ROOT / "bench" / "tamp.yaml"
#: PDDLStream (adaptive, ff-wastar3, its mobile PR2, IKFast, kinematic replay, no physics; rebuilt from source)
#: on this machine kind, one process at a
#: time, seeds 0-4: (successes, median process wall s, median planning s, plan length); docs/benchmarks.md
PDDLSTREAM = {
    "packed": ("5/5", 36.5, 34.1, "20 (10 base motions)"),
    "blocked": ("5/5", 20.4, 18.0, "8"),
}


def peer_of(label: str) -> str | None:
    """The peer's problem a label is a version of (``packed``, ``packed-peer``, ``blocked-mobile``: its first
    word), or ``None``: the peer ran ``blocked`` without spare targets, so a ``spare`` version is not its."""
    words = label.split("-")
    return words[0] if words[0] in PDDLSTREAM and "spare" not in words else None


def peer_rows(rows: list[Row]) -> list[list[str]]:
    """Per problem and robot whose problem the peer ran (:func:`peer_of`): pragmata's median in-process
    run time (what ``run_task`` takes: planning, grounding and physics) and its ratio to the peer's median
    planning time; the target is at most 0.1 (a tenth of the peer's time)."""
    groups: dict[tuple[str, str], list[Row]] = {}
    for r in rows:
        if peer_of(r.problem) is not None:
            groups.setdefault((r.problem, r.robot), []).append(r)
    out = []
    for (problem, robot), group in groups.items():
        ok, _, planning, _ = PDDLSTREAM[peer_of(problem) or ""]
        wall = statistics.median(r.wall for r in group)
        out.append([problem, robot, f"{sum(r.success for r in group)}/{len(group)}", f"{wall:.1f}",
                    f"{ok}, {planning:.1f}", f"{wall / planning:.2f}"])
    return out


def main(argv: list[str] | None = None) -> int:
    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--sweep", type=Path, default=DEFAULT)
    table = sweep_from_yaml(pre.parse_known_args(argv)[0].sweep)  # the defaults below come from it
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sweep", type=Path, default=DEFAULT, help="the sweep file of problems, robots and seeds "
                    "(default bench/tamp.yaml; the mobile problems: bench/tamp_mobile.yaml)")
    ap.add_argument("--seeds", type=int, default=len(table.seeds), help="seeds 0 .. N-1 per problem and robot")
    ap.add_argument("--only", nargs="*", help="only these problems (" + ", ".join(p.label for p in table.problems) + ")")
    ap.add_argument("--robots", nargs="*", default=list(table.robots), help="robots (default: "
                    + " ".join(str(r) for r in table.robots) + ")")
    ap.add_argument("--max-attempts", type=int, default=Settings.max_attempts)
    ap.add_argument("--max-replans", type=int, default=table.max_replans)
    ap.add_argument("--motion-budget", type=int, default=Settings.motion_budget)
    ap.add_argument("--workers", type=int, default=1, help="worker processes of the local Dask cluster (default 1)")
    ap.add_argument("--out", type=Path, help="also write the sweep's results.csv, results.parquet, traces and plots here")
    ap.add_argument("--quiet", "-q", action="store_true", help="no progress lines on stderr (also PRAGMATA_QUIET=1)")
    ap.add_argument("--experience", action="store_true", help="experience reused across seeds: the runs of a "
                    "problem and robot form a chain, each starting with the failure facts and experience of the "
                    "one before it (the sweep's `experience: true`)")
    args = ap.parse_args(argv)
    say = to_stderr(args.quiet) or (lambda text: None)
    logging.disable(logging.WARNING)
    budget = {"max_attempts": args.max_attempts, "motion_budget": args.motion_budget}
    t_all = time.perf_counter()
    print(f"{args.seeds} seeds (0-{args.seeds - 1}) per problem and robot. Budget per run: at most"
          f" {args.max_attempts} simulated alternatives per plan, {args.max_replans} replans,"
          f" {args.motion_budget} collision checks per RRT-Connect attempt (no wall-clock limit). Times in seconds:"
          " wall median and max, parts as medians (collision = checks outside IK and motion planning, base"
          " placement's included; arm motion = the arms' motion plans; base placement and base motion: a mobile"
          " base's).\n")
    problems = tuple(p for p in table.problems if not args.only or p.label in args.only)
    sweep = Sweep(problems, tuple(args.robots), tuple(range(args.seeds)), (budget,), max_replans=args.max_replans,
                  experience=args.experience)
    if args.experience:
        print("Experience reused across seeds: seed k starts with what seeds 0 .. k-1 learned.\n")

    print("| " + " | ".join(SUMMARY_HEAD) + " |")
    print("|" + "---|" * len(SUMMARY_HEAD), flush=True)
    finished: dict[tuple[str, str], list[Row]] = {}

    def done(o: Outcome, n: int, failed: int, remaining: int) -> None:
        r = o.row
        say(f"  [{n} done, {failed} failed, {remaining} remaining] {r.problem} ({r.robot}) seed {r.seed}: "
            f"{'ok' if r.success else 'FAILED ' + r.why} {r.wall:.1f} s, {r.attempts} attempts, {r.backtracks} "
            f"backtracks, {r.replans} replans")
        group = finished.setdefault((r.problem, r.robot), [])
        group.append(r)
        if len(group) == args.seeds:  # a problem and robot done: its row at once
            (cells,) = summary_rows(sorted(group, key=lambda x: x.seed))
            print("| " + " | ".join(cells) + " |", flush=True)

    outcomes = run_sweep(sweep.chains(), workers=args.workers, done=done)
    rows = [o.row for o in outcomes]
    if args.out is not None:
        write_results(outcomes, args.out)
        write_pages(rows, args.out)
    print(f"\ntotal {time.perf_counter() - t_all:.0f} s")
    shown = {peer_of(r.problem) for r in rows}
    peers = [(k, v) for k, v in PDDLSTREAM.items() if k in shown]
    if peers:
        print("\nThe peer on the same problem (PDDLStream, measured on this machine kind, docs/benchmarks.md):\n")
        for k, (ok, wall, planning, length) in peers:
            print(f"- {k}: {ok}, median process wall {wall} s, median planning {planning} s, plan length {length}")
        print("\n| problem | robot | success | run median (s) | peer success, planning median (s) "
              "| run / peer planning (target <= 0.1) |\n|---|---|---|---|---|---|")
        for cells in peer_rows(rows):
            print("| " + " | ".join(cells) + " |")
    failed = [(r.problem, r.robot, r.seed, r.why) for r in rows if not r.success]
    if failed:
        print("\nFailed runs:\n")
        for label, robot, seed, why in failed:
            print(f"- {label} ({robot}) seed {seed}: {why}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
