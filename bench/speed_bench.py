"""Before and after, in one run: whole ``pragmata run`` processes of two source trees, interleaved.

Each run is the command a user types, ``pragmata run SCENE --robot R --seed S``
(with the problem's ``--set`` from ``bench/tamp.yaml``), in a process of its
own, with ``PYTHONPATH`` pointing at one tree or the other: the *before* tree
(``--before``, e.g. an export of the base commit: ``git archive BASE | tar -x
-C DIR``) and this repository (*after*). The runs alternate (before, after,
before, ...) so that both see the same load of a shared machine; medians are
compared, never single times. Per problem, robot and tree the table gives the
successes, the median process wall (interpreter start to exit: imports, kb,
scene, run, trace), the median in-process run (what ``run_task`` takes, from
the trace: ``times.total``), its execution part, the process's CPU seconds
(user + system, less sensitive to other processes than the wall), and the
ratio after/before of each (and in how many seeds the trace's plans, every attempt and
its outcome, are the same in both trees), and the simulated seconds of physics per second of
execution. The targets (a tenth of PDDLStream's planning time in process, a
fifth of its process wall; docs/benchmarks.md) are printed beside, with
whether the medians meet them here.

Run: ``python bench/speed_bench.py --before /tmp/base [--seeds 5] [--only packed blocked] [--robots justin pr2]``
(long: run it in the background with output to a file).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from reasoner.sweep import sweep_from_yaml  # noqa: E402

#: (in-process run, whole process) targets in seconds: a tenth of PDDLStream's median planning time and a fifth
#: of its median process wall on this machine kind (docs/benchmarks.md)
TARGETS = {"packed": (3.4, 7.3), "blocked": (1.8, 4.1)}


def one_run(tree: Path, scene: str, robot: str, seed: int, settings: dict[str, object]) -> dict[str, object]:
    """One ``pragmata run`` process of ``tree``: success, process wall and CPU, the trace's times."""
    with tempfile.TemporaryDirectory() as tmp:
        trace = Path(tmp) / "trace.json"
        cmd = [sys.executable, "-m", "reasoner.cli", "-q", "run", scene, "--robot", robot, "--seed", str(seed),
               "--trace", str(trace)]
        for k, v in settings.items():
            cmd += ["--set", f"{k}={v}"]
        env = {**os.environ, "PYTHONPATH": str(tree), "PRAGMATA_QUIET": "1"}
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        done = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        data = json.loads(trace.read_text()) if trace.is_file() else {}
    times = data.get("times", {})
    executed = data.get("execution") or {}
    return {"ok": bool(data.get("success")), "rc": done.returncode, "process": wall, "cpu": cpu,
            "run": float(times.get("total", 0.0)), "execution": float(times.get("execution", 0.0)),
            "simulated": float(executed.get("simulated_seconds", 0.0)),
            "attempts": sum(len(p.get("attempts", [])) for p in data.get("plans", [])),
            "plans": hashlib.sha256(json.dumps(data.get("plans"), sort_keys=True).encode()).hexdigest(),
            "error": done.stderr.strip().splitlines()[-1:]}


def med(rows: list[dict[str, object]], key: str) -> float:
    return statistics.median(float(r[key]) for r in rows) if rows else 0.0  # type: ignore[arg-type]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--before", type=Path, required=True, help="the source tree to compare with (its root folder)")
    ap.add_argument("--seeds", type=int, default=5, help="seeds 0 .. N-1 per problem and robot")
    ap.add_argument("--only", nargs="*", default=["packed", "blocked"], help="problems of bench/tamp.yaml")
    ap.add_argument("--robots", nargs="*", default=["justin", "pr2"])
    args = ap.parse_args(argv)
    table = sweep_from_yaml(ROOT / "bench" / "tamp.yaml")
    problems = [p for p in table.problems if p.label in args.only]
    trees = {"before": args.before.resolve(), "after": ROOT}
    results: dict[tuple[str, str, str], list[dict[str, object]]] = {}
    for p in problems:
        scene = str(Path(p.scene).resolve().relative_to(ROOT))
        for robot in args.robots:
            for seed in range(args.seeds):
                for tag in (("before", "after") if seed % 2 == 0 else ("after", "before")):
                    r = one_run(trees[tag], scene, robot, seed, dict(p.settings))
                    results.setdefault((p.label, robot, tag), []).append(r)
                    print(f"  {p.label} {robot} seed {seed} {tag}: ok={r['ok']} process {r['process']:.1f} s, "
                          f"run {r['run']:.1f} s, execution {r['execution']:.1f} s, cpu {r['cpu']:.1f} s, "
                          f"{r['attempts']} attempts {r['error'] if not r['ok'] else ''}", file=sys.stderr, flush=True)
    keys = ("process", "run", "execution", "cpu")
    print("| problem | robot | tree | successes | process wall | run | execution | CPU | simulated s per "
          "execution s | attempts |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    verdicts = []
    for p in problems:
        for robot in args.robots:
            rows = {t: results.get((p.label, robot, t), []) for t in trees}
            for t in trees:
                rs = rows[t]
                rate = med(rs, "simulated") / med(rs, "execution") if med(rs, "execution") else 0.0
                print(f"| {p.label} | {robot} | {t} | {sum(bool(r['ok']) for r in rs)}/{len(rs)} | "
                      + " | ".join(f"{med(rs, k):.2f}" for k in keys) + f" | {rate:.1f} | {med(rs, 'attempts'):.0f} |")
            ratio = [med(rows['after'], k) / med(rows['before'], k) if med(rows['before'], k) else 0.0 for k in keys]
            same = sum(a["plans"] == b["plans"] for a, b in zip(rows["after"], rows["before"]))
            print(f"| {p.label} | {robot} | after/before | same plans and attempts: {same}/{len(rows['after'])} | "
                  + " | ".join(f"{x:.2f}" for x in ratio) + " | | |")
            if p.label in TARGETS:
                run_t, proc_t = TARGETS[p.label]
                proc, run = med(rows['after'], 'process'), med(rows['after'], 'run')
                print(f"| {p.label} | {robot} | after/target | | {proc / proc_t:.2f} (target {proc_t} s) | "
                      f"{run / run_t:.2f} (target {run_t} s) | | | | |")
                verdicts.append(f"- {p.label} {robot}: run {run:.2f} s against {run_t} s "
                                f"({'met' if run <= run_t else 'not met'}), process {proc:.2f} s against {proc_t} s "
                                f"({'met' if proc <= proc_t else 'not met'}) on this machine now")
    if verdicts:
        print("\nThe targets, measured here (a loaded machine inflates every time; the ratios compare):\n")
        print("\n".join(verdicts))
    return 0


if __name__ == "__main__":
    sys.exit(main())
