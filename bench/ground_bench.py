"""Benchmark of grounding on the pick-and-place scene: where the time goes, and filter-first or not.

For each seed the whole run (:func:`reasoner.run.run_task`: plan, ground with
backtracking, apply effects) is done twice, once with ``filter_first`` (the
goal configurations of an alternative's operations — IK + collision check —
are checked before any motion planning, and only collision-free IK solutions
reach the planner) and once without (each operation plans as it comes; the
planner rejects goals in collision), interleaved so that both see the same
machine. Execution in the physics is timed in one extra run (it does not
depend on the variant).

Printed: per query kind (IK call, collision check, motion plan — RRTConnect or
a straight line — and execution) the count, the time per call and the share of
the whole run; then both variants side by side with their ratio, and which is
faster (``grounding.simstate.Settings.filter_first`` should name that one).

Usage::

    python bench/ground_bench.py               # seeds 0-4, about a minute
    python bench/ground_bench.py --seeds 10
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from grounding.simstate import Settings  # noqa: E402
from kb import load_kb, load_scene  # noqa: E402
from reasoner.cli.common import table_text  # noqa: E402
from reasoner.progress import to_stderr  # noqa: E402
from reasoner.run import RunResult, run_task  # noqa: E402

SCENE = Path(__file__).resolve().parent.parent / "scenes" / "pick_and_place.yaml"
KINDS = (("ik", "IK call"), ("collision", "collision check"), ("motion", "motion plan"), ("planning", "symbolic plan"))


def one_run(seed: int, filter_first: bool, execute: bool = False) -> RunResult:
    kb = load_kb(use_env=False)
    scene = load_scene(kb, SCENE)
    assert scene.goal is not None
    return run_task(kb, scene.goal, seed=seed, settings={"filter_first": filter_first, "execute": execute},
                    scene=scene.name)


def ms(x: float) -> str:
    return f"{x * 1000:.3f}"


def per_query(results: list[RunResult], exec_run: RunResult) -> str:
    total = sum(r.trace.times["total"] for r in results)
    rows = []
    for kind, label in KINDS:
        samples = [s for r in results if r.stats for s in r.stats.samples.get(kind, [])]
        if not samples:
            continue
        spent = sum(samples)
        rows.append([label, str(len(samples)), ms(statistics.mean(samples)), ms(statistics.median(samples)),
                     ms(max(samples)), f"{spent:.3f}", f"{100 * spent / total:.1f} %"])
    other = total - sum(float(r[5]) for r in rows)
    rows.append(["other (bodies, syncing, effects)", "", "", "", "", f"{other:.3f}", f"{100 * other / total:.1f} %"])
    rows.append(["whole run", str(len(results)), ms(total / len(results)), "", "", f"{total:.3f}", "100 %"])
    ex = exec_run.trace.times["execution"]
    rows.append(["execution (one extra run)", "1", ms(ex), "", "", f"{ex:.3f}",
                 f"{100 * ex / exec_run.trace.times['total']:.1f} % of that run"])
    return table_text(["query", "calls", "mean ms", "median ms", "max ms", "total s", "share"], rows)


def variant_row(name: str, results: list[RunResult]) -> list[str]:
    t = [r.trace.times["total"] for r in results]
    c: dict[str, int] = {k: sum(r.trace.counts.get(k, 0) for r in results) for k in ("ik", "collision", "motion")}
    motion = sum(r.trace.times["motion"] for r in results)
    return [name, f"{sum(r.success for r in results)}/{len(results)}",
            str(sum(len(r.trace.attempts) for r in results)), str(c["motion"]), f"{motion:.2f}", str(c["ik"]),
            str(c["collision"]), f"{statistics.mean(t):.3f}", f"{statistics.median(t):.3f}", f"{sum(t):.2f}"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=5, help="seeds 0 .. N-1 (default 5)")
    ap.add_argument("--quiet", "-q", action="store_true", help="no progress lines on stderr (also PRAGMATA_QUIET=1)")
    args = ap.parse_args(argv)
    say = to_stderr(args.quiet) or (lambda text: None)
    say("warm-up run (imports, first SAPIEN scene)")
    one_run(0, True)  # warm-up: imports, first SAPIEN scene
    runs: dict[bool, list[RunResult]] = {True: [], False: []}
    for seed in range(args.seeds):
        for ff in (True, False):
            r = one_run(seed, ff)
            runs[ff].append(r)
            say(f"  seed {seed} {'filter-first' if ff else 'no filter'}: {'ok' if r.success else 'FAILED'} "
                f"{r.trace.times['total']:.1f} s, {len(r.trace.attempts)} attempts")
    say("one run with execution in physics")
    exec_run = one_run(0, Settings().filter_first, execute=True)
    print(f"pick and place ({SCENE.name}), seeds 0-{args.seeds - 1}, planning + grounding + effects per run\n")
    print("where the time goes (filter-first runs):")
    print(per_query(runs[True], exec_run))
    print("\nfilter-first against planning as the operations come (same seeds, interleaved):")
    header = ["variant", "success", "attempts", "motion plans", "motion s", "IK calls", "checks", "mean s", "median s",
              "total s"]
    print(table_text(header, [variant_row("filter-first", runs[True]), variant_row("no filter", runs[False])]))
    t_on = sum(r.trace.times["total"] for r in runs[True])
    t_off = sum(r.trace.times["total"] for r in runs[False])
    m_on = sum(r.trace.counts.get("motion", 0) for r in runs[True])
    m_off = sum(r.trace.counts.get("motion", 0) for r in runs[False])
    print(f"\nratio no-filter / filter-first: total time {t_off / t_on:.2f}x, motion plans {m_off / max(1, m_on):.2f}x")
    same = sum(a == b for a, b in zip(_keys(runs[True]), _keys(runs[False])))
    print(f"runs whose attempts had the same outcomes in both variants: {same}/{args.seeds}")
    faster = t_on <= t_off
    default = Settings().filter_first
    print(f"faster: {'filter-first' if faster else 'no filter'}; default Settings.filter_first = {default}"
          + ("" if faster == default else "  <-- the default is the slower variant"))
    return 0


def _keys(results: list[RunResult]) -> list[Any]:
    return [tuple((a.id, a.outcome) for a in r.trace.attempts) for r in results]


if __name__ == "__main__":
    sys.exit(main())
