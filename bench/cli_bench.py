"""Benchmark: start-to-exit time of ``pragmata query`` against loading the kb, in the same run.

Times fresh interpreters (subprocesses), interleaved so that machine load hits
both alike, and prints the median of several runs of each:

- ``kb``: ``python -c "import kb; kb.load_kb()"`` — the floor: importing the
  knowledge base and loading the packaged ontology;
- ``pragmata query``: the console script answering a subclass query on the
  packaged ontology (``pragmata query 'SELECT ...'``);
- ``pragmata query -s``: the same with a scene's world loaded;
- ``pragmata plan``: the pick-and-place plan with pyperplan (no simulator).

The ratio column divides by the ``kb`` row; the target for ``pragmata query``
is at most 1.5.

Run: ``python bench/cli_bench.py [--runs 7]``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
QUERY = "SELECT ?c WHERE { ?c rdfs:subClassOf* p:_container }"
PNP = str(ROOT / "scenes" / "pick_and_place.yaml")


def _pragmata() -> list[str]:
    """The console script next to this interpreter, else ``python -m reasoner.cli``."""
    script = Path(sys.executable).parent / "pragmata"
    if script.is_file():
        return [str(script)]
    found = shutil.which("pragmata")
    return [found] if found else [sys.executable, "-m", "reasoner.cli"]


def _time(cmd: list[str], env: dict[str, str]) -> float:
    start = time.perf_counter()
    proc = subprocess.run(cmd, env=env, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, check=False)
    elapsed = time.perf_counter() - start
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode}): {proc.stderr.decode()}")
    return elapsed


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--runs", type=int, default=7, help="runs of each command (median reported)")
    args = ap.parse_args(argv)
    env = {k: v for k, v in os.environ.items() if k != "PRAGMATA_ONTOLOGY_PATH"}
    env["PYTHONPATH"] = str(ROOT) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    cli = _pragmata()
    commands = {
        "kb": [sys.executable, "-c", "import kb; kb.load_kb()"],
        "pragmata query": cli + ["query", QUERY],
        "pragmata query -s": cli + ["query", QUERY, "-s", PNP],
        "pragmata plan": cli + ["plan", PNP],
    }
    times: dict[str, list[float]] = {k: [] for k in commands}
    for name, cmd in commands.items():  # warm the file cache once, not timed
        _time(cmd, env)
    for i in range(args.runs):
        for name, cmd in commands.items():
            times[name].append(_time(cmd, env))
        print(f"run {i + 1}/{args.runs} done", file=sys.stderr)
    base = statistics.median(times["kb"])
    rows = [(name, statistics.median(t), min(t), max(t)) for name, t in times.items()]
    print(f"start-to-exit, median of {args.runs} runs (fresh interpreter each)")
    print(f"{'command':<20} {'median s':>9} {'min s':>7} {'max s':>7} {'ratio':>6}")
    print(f"{'-' * 20} {'-' * 9} {'-' * 7} {'-' * 7} {'-' * 6}")
    for name, med, lo, hi in rows:
        print(f"{name:<20} {med:9.3f} {lo:7.3f} {hi:7.3f} {med / base:6.2f}")
    ratio = statistics.median(times["pragmata query"]) / base
    print(f"\npragmata query / kb = {ratio:.2f} (target <= 1.5): {'met' if ratio <= 1.5 else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
