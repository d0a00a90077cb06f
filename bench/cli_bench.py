"""Benchmark: start-to-exit time of ``pragmata query`` against loading the kb, in the same run.

Times fresh interpreters (subprocesses), interleaved so that machine load hits
both alike (each round in a rotated order, so that no command always runs
first or after the heaviest one), and prints the median of several runs of
each:

- ``kb``: ``python -c "import kb; kb.load_kb()"`` — the floor: importing the
  knowledge base and loading the packaged ontology;
- ``pragmata query``: the console script answering a subclass query on the
  packaged ontology (``pragmata query 'SELECT ...'``);
- ``pragmata query -s``: the same with a scene's world loaded;
- ``pragmata plan``: the pick-and-place plan with pyperplan (no simulator);
- ``python`` and ``click``: the interpreter alone, and importing click, which
  parses the command line (a floor under any command).

Both wall-clock and CPU (user + system) time of each child are shown: on a
loaded machine the CPU time is the steadier measure. The ratio columns divide
by the ``kb`` row; the target for ``pragmata query`` is at most 1.5. Progress
goes to stderr (``--quiet`` turns it off).

Every child runs with a bytecode cache (a fresh ``PYTHONPYCACHEPREFIX`` folder,
filled by one untimed warm-up run of each command), as an installed program
does: with ``PYTHONDONTWRITEBYTECODE`` set (as on the build machine) every start
would compile the project's sources again, a cost that grows with the number
of modules rather than with what starting up needs. ``--compile-each-run``
measures that state instead.

Run: ``python bench/cli_bench.py [--runs 7] [--compile-each-run]``.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Callable

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from reasoner.progress import to_stderr  # noqa: E402
QUERY = "SELECT ?c WHERE { ?c rdfs:subClassOf* p:_container }"
PNP = str(ROOT / "scenes" / "pick_and_place.yaml")


def _pragmata() -> list[str]:
    """The console script next to this interpreter, else ``python -m reasoner.cli``."""
    script = Path(sys.executable).parent / "pragmata"
    if script.is_file():
        return [str(script)]
    found = shutil.which("pragmata")
    return [found] if found else [sys.executable, "-m", "reasoner.cli"]


def _cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _time(cmd: list[str], env: dict[str, str]) -> tuple[float, float]:
    """Wall-clock and CPU (user + system) seconds of one run of ``cmd``."""
    cpu0, start = _cpu(), time.perf_counter()
    proc = subprocess.run(cmd, env=env, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, check=False)
    elapsed, cpu = time.perf_counter() - start, _cpu() - cpu0
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode}): {proc.stderr.decode()}")
    return elapsed, cpu


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--runs", type=int, default=7, help="runs of each command (median reported)")
    ap.add_argument("--quiet", "-q", action="store_true", help="no progress lines on stderr")
    ap.add_argument("--compile-each-run", action="store_true",
                    help="no bytecode cache: every child compiles the project's sources again")
    args = ap.parse_args(argv)
    say = to_stderr(args.quiet) or (lambda text: None)
    env = {k: v for k, v in os.environ.items() if k != "PRAGMATA_ONTOLOGY_PATH"}
    env["PYTHONPATH"] = str(ROOT) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    with tempfile.TemporaryDirectory(prefix="cli_bench_pyc.") as cache:
        if args.compile_each_run:
            env["PYTHONDONTWRITEBYTECODE"] = "1"
        else:
            env.pop("PYTHONDONTWRITEBYTECODE", None)
            env["PYTHONPYCACHEPREFIX"] = cache
        return _bench(args.runs, env, say, "compiled every run" if args.compile_each_run else "bytecode cached")


def _bench(runs: int, env: dict[str, str], say: Callable[[str], None], cache: str) -> int:
    """Time every command ``runs`` times (after one warm-up each) and print the table."""
    cli = _pragmata()
    commands = {
        "kb": [sys.executable, "-c", "import kb; kb.load_kb()"],
        "python": [sys.executable, "-c", "pass"],
        "click": [sys.executable, "-c", "import click"],
        "pragmata query": cli + ["query", QUERY],
        "pragmata query -s": cli + ["query", QUERY, "-s", PNP],
        "pragmata plan": cli + ["plan", PNP],
    }
    wall: dict[str, list[float]] = {k: [] for k in commands}
    cpu: dict[str, list[float]] = {k: [] for k in commands}
    for name, cmd in commands.items():  # warm the file and bytecode caches once, not timed
        _time(cmd, env)
    names = list(commands)
    for i in range(runs):
        for name in names[i % len(names):] + names[:i % len(names)]:  # rotated: no command always runs first
            w, c = _time(commands[name], env)
            wall[name].append(w)
            cpu[name].append(c)
        say(f"run {i + 1}/{runs} done")
    base_w, base_c = statistics.median(wall["kb"]), statistics.median(cpu["kb"])
    print(f"start-to-exit, median of {runs} runs (fresh interpreter each, {cache}); ratios against the kb row")
    print(f"{'command':<20} {'wall s':>7} {'ratio':>6} {'cpu s':>7} {'ratio':>6}")
    print(f"{'-' * 20} {'-' * 7} {'-' * 6} {'-' * 7} {'-' * 6}")
    for name in commands:
        w, c = statistics.median(wall[name]), statistics.median(cpu[name])
        print(f"{name:<20} {w:7.3f} {w / base_w:6.2f} {c:7.3f} {c / base_c:6.2f}")
    rw = statistics.median(wall["pragmata query"]) / base_w
    rc = statistics.median(cpu["pragmata query"]) / base_c
    verdict = "met" if max(rw, rc) <= 1.5 else "NOT met"
    print(f"\npragmata query / kb: wall {rw:.2f}, cpu {rc:.2f} (target <= 1.5): {verdict}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
