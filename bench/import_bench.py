"""What each command's process imports, before and after, in one run (``python -X importtime``).

Each command runs as ``python -X importtime -m reasoner.cli -q ...`` (or
``-c`` with the imports of ``pragmata run``, without the run) in a process of its own with ``PYTHONPATH`` at one tree or the other (the *before*
tree, ``--before``, e.g. ``git archive BASE | tar -x -C DIR``, and this
repository), alternating, ``--repeat`` times. Per command and tree: the median
seconds of all imports (the sum of the top-level imports' cumulative times, the
imports a command makes late included), the median process wall, whether the
simulator (``sapien``) and the motion stack (``mplib``'s planner: ``toppra``,
``matplotlib``) were imported, and the three costliest top-level imports of the
last repeat; then the ratio after/before.

Run: ``python bench/import_bench.py --before /tmp/base [--repeat 3]``
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

PNP = "scenes/pick_and_place.yaml"
#: what runs after ``python -X importtime``: commands of the CLI, and what ``pragmata run`` imports before and
#: while it works (the run itself, SAPIEN's URDF loader that its first scene imports), without the run
COMMANDS = {
    "query": ["-m", "reasoner.cli", "-q", "query", "SELECT ?c WHERE { ?c rdfs:subClassOf* p:_container }"],
    "plan": ["-m", "reasoner.cli", "-q", "plan", PNP],
    "lint": ["-m", "reasoner.cli", "-q", "lint"],
    "run's imports": ["-c", "import reasoner.cli, reasoner.run, grounding.session, grounding.sim;"
                            "import sapien.wrapper.urdf_loader"],
    # what a run imports up to its first robot: the kb, the run, and loading the robot (SAPIEN's URDF loader)
    "run's imports and robot": ["-c", "import reasoner.cli, reasoner.run, grounding.session, grounding.sim;"
                                      "from kb import load_kb; from grounding.world_scene import load_robot;"
                                      "load_robot(load_kb(use_env=False), 'justin')"],
}
WATCH = ("sapien", "mplib.planner", "toppra", "matplotlib", "scipy", "trimesh")
_LINE = re.compile(r"^import time:\s+(\d+) \|\s+(\d+) \|( *)(\S+)$")


def imports(tree: Path, args: list[str]) -> dict[str, object]:
    """One process of ``tree`` running ``args``: import seconds, wall, watched modules, costliest imports."""
    env = {**os.environ, "PYTHONPATH": str(tree), "PRAGMATA_QUIET": "1"}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-X", "importtime", *args], cwd=tree, env=env, capture_output=True,
                          text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    top: dict[str, float] = {}
    seen: set[str] = set()
    for line in done.stderr.splitlines():
        m = _LINE.match(line)
        if m:
            seen.add(m.group(4))
            if not m.group(3).strip(" ") and len(m.group(3)) == 1:  # a top-level import: one space of indent
                top[m.group(4)] = top.get(m.group(4), 0.0) + int(m.group(2)) / 1e6
    return {"rc": done.returncode, "seconds": sum(top.values()), "wall": wall, "cpu": cpu,
            "watched": sorted(w for w in WATCH if w in seen),
            "costliest": sorted(top.items(), key=lambda kv: -kv[1])[:3]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--before", type=Path, required=True)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", nargs="*", default=list(COMMANDS))
    args = ap.parse_args(argv)
    trees = {"before": args.before.resolve(), "after": ROOT}
    print("| command | tree | imports s | process wall s | process CPU s | imported | costliest top-level imports |")
    print("|---|---|---|---|---|---|---|")
    for name in args.only:
        got: dict[str, list[dict[str, object]]] = {t: [] for t in trees}
        for k in range(args.repeat):
            for t in (("before", "after") if k % 2 == 0 else ("after", "before")):
                got[t].append(imports(trees[t], COMMANDS[name]))
        med = {t: tuple(statistics.median(float(r[k]) for r in rs)  # type: ignore[arg-type]
                        for k in ("seconds", "wall", "cpu")) for t, rs in got.items()}
        for t, rs in got.items():
            last = rs[-1]
            costly = ", ".join(f"{m} {s:.2f}" for m, s in last["costliest"])  # type: ignore[attr-defined]
            bad = "" if all(r["rc"] == 0 for r in rs) else " (exit code " + str(rs[-1]["rc"]) + ")"
            print(f"| {name}{bad} | {t} | {med[t][0]:.2f} | {med[t][1]:.2f} | {med[t][2]:.2f} | "
                  f"{', '.join(last['watched']) or '-'} | {costly} |")  # type: ignore[arg-type]
        print(f"| {name} | after/before | {med['after'][0] / med['before'][0]:.2f} | "
              f"{med['after'][1] / med['before'][1]:.2f} | {med['after'][2] / med['before'][2]:.2f} | | |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
