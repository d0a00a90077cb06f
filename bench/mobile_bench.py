"""Benchmark of the mobile problems (docs/mobile.md): PDDLStream's ``packed`` and ``blocked`` in their own layout,
the kitchen on three counters and the fetch across two rooms, on the mobile PR2 and the mobile justin.

Per problem and robot, seeds 0 .. N-1 (5 by default), each run as ``pragmata run`` does it (plan, ground with
backtracking and replanning, execute in SAPIEN's physics) through the public ``run_task``, one run after the
other in this process, with the budgets of :class:`grounding.simstate.Settings` (work, never the clock).
Printed as a Markdown table: successes, median and max run time, and the medians of its parts:

- planning: the symbolic planner;
- base placement: sampling base poses around a target and checking the robot there for collision
  (:func:`grounding.base.simulate`, inclusive of those checks);
- base motion: planning the base's paths (RRT-Connect in x, y, yaw, shortcut and post-checked);
- IK and arm motion: the arms' inverse kinematics and motion plans, wherever the base stood;
- execution: the physics.

Collision checks outside IK and motion planning (the filter-first goal checks, and base placement's checks
again) are the run's remainder. PDDLStream's numbers on the same problems (``DESIGN``: its mobile PR2,
kinematic replay only, no physics; docs/benchmarks.md) are printed beside.

Run: ``python bench/mobile_bench.py [--seeds 5] [--only packed blocked] [--robots pr2_mobile justin_mobile]``
(long: about a minute per run; run it in the background with output to a file).
"""

from __future__ import annotations

import argparse
import logging
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

#: label -> (scene file, settings): the problems, each run as its scene says
PROBLEMS: dict[str, tuple[str, dict[str, object]]] = {
    "packed": ("scenes/packed_mobile.yaml", {"placement": "packing"}),
    "blocked": ("scenes/blocked_mobile.yaml", {}),
    "blocked-spare": ("scenes/blocked_mobile_spare.yaml", {}),
    "kitchen": ("scenes/kitchen_mobile.yaml", {}),
    "two-rooms": ("scenes/two_rooms.yaml", {}),
}
ROBOTS = ("pr2_mobile", "justin_mobile")
#: PDDLStream (adaptive, its mobile PR2, kinematic replay, no physics) on this machine kind, one process at a time,
#: seeds 0-4: (successes, median process wall s, median planning s, plan length); docs/benchmarks.md
PDDLSTREAM = {
    "packed": ("5/5", 36.5, 34.1, "20 (10 base motions)"),
    "blocked": ("5/5", 20.4, 18.0, "8"),
}
PARTS = ("planning", "base placement", "base motion", "IK", "arm motion", "execution")
HEAD = ("problem", "robot", "success", "run median", "run max", *PARTS, "attempts", "replans", "base moves",
        "plan length")


@dataclass(frozen=True)
class Run:
    """One run's numbers (seconds)."""

    problem: str
    robot: str
    seed: int
    success: bool
    why: str
    wall: float
    parts: dict[str, float]
    attempts: int
    replans: int
    drives: int
    length: int


def run_one(problem: str, robot: str, seed: int) -> Run:
    """Load the problem's scene for ``robot`` at ``seed`` and run it, physics included."""
    from kb import load_kb, load_scene
    from reasoner.run import run_task

    scene, settings = PROBLEMS[problem]
    kb = load_kb(use_env=False)
    sc = load_scene(kb, ROOT / scene, robot=robot, seed=seed)
    t0 = time.perf_counter()
    res = run_task(kb, sc.goal or "", robot=robot, seed=seed, settings=dict(settings), scene=sc.name)
    wall = time.perf_counter() - t0
    data = res.trace.to_json()
    t = data["times"]
    work = res.stats.work if res.stats is not None else []
    seconds = res.stats.seconds if res.stats is not None else {}
    parts = {"planning": t["planning"],
             "base placement": sum(w.seconds for w in work if w.kind == "base_placement"),
             "base motion": float(seconds.get("base_motion", 0.0)),
             "IK": t["ik"], "arm motion": t["motion"], "execution": t["execution"]}
    drives = sum(1 for s in data["motion"]["segments"] if s["op"] == "move_base") if res.success else 0
    return Run(problem, robot, seed, res.success, "" if res.success else res.message.splitlines()[0][:300], wall,
               parts, len(res.trace.attempts), res.trace.replans, drives, len(res.steps))


def row(runs: list[Run]) -> list[str]:
    """The table's cells for one problem and robot."""
    med = statistics.median
    ok = [r for r in runs if r.success]
    lengths = sorted({r.length for r in ok})
    return [runs[0].problem, runs[0].robot, f"{len(ok)}/{len(runs)}", f"{med(r.wall for r in runs):.1f}",
            f"{max(r.wall for r in runs):.1f}", *(f"{med(r.parts[k] for r in runs):.2f}" for k in PARTS),
            f"{med(r.attempts for r in runs):g}", f"{med(r.replans for r in runs):g}",
            f"{med(r.drives for r in ok):g}" if ok else "-",
            "-".join(str(n) for n in sorted({lengths[0], lengths[-1]})) if lengths else "-"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=5, help="seeds 0 .. N-1 per problem and robot")
    ap.add_argument("--only", nargs="*", choices=list(PROBLEMS), help="only these problems")
    ap.add_argument("--robots", nargs="*", default=list(ROBOTS), help="robots (default: " + " ".join(ROBOTS) + ")")
    args = ap.parse_args(argv)
    logging.disable(logging.WARNING)
    print("| " + " | ".join(HEAD) + " |\n|" + "---|" * len(HEAD), flush=True)
    failed: list[Run] = []
    for problem in args.only or list(PROBLEMS):
        for robot in args.robots:
            runs = []
            for seed in range(args.seeds):
                r = run_one(problem, robot, seed)
                runs.append(r)
                print(f"  {problem} ({robot}) seed {seed}: {'ok' if r.success else 'FAILED ' + r.why} {r.wall:.1f} s, "
                      f"{r.attempts} attempts, {r.replans} replans, {r.drives} base moves, plan {r.length}; "
                      + ", ".join(f"{k} {v:.2f}" for k, v in r.parts.items()), file=sys.stderr, flush=True)
            failed += [r for r in runs if not r.success]
            print("| " + " | ".join(row(runs)) + " |", flush=True)
    print("\nPDDLStream on the same problems (its mobile PR2, kinematic replay only, no physics):\n")
    for k, (ok, wall, planning, length) in PDDLSTREAM.items():
        print(f"- {k}: {ok}, median process wall {wall} s, median planning {planning} s, plan length {length}")
    if failed:
        print("\nFailed runs:\n")
        for r in failed:
            print(f"- {r.problem} ({r.robot}) seed {r.seed}: {r.why}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
