"""Collision-world work per run: syncs, objects rebuilt, motion plans, RRT attempts, post-check failures.

Runs each scene in this process (``run_task``, as its task script does) and
counts, by wrapping the methods for the run's duration (nothing else changes):
the alternatives simulated (attempts), collision-world syncs
(:meth:`grounding.sim.CollisionWorld.sync`) and the objects they rebuilt,
against the objects a sync that rebuilds everything would have built (the
behaviour before objects that did not move were kept), and the seconds spent
in syncs; motion plans (:meth:`grounding.sim.MotionPlanner.plan`), their
RRT-Connect attempts, collision checks and the post-checks that failed
(:attr:`grounding.sim.MotionResult.checks` is the RRT's work).

Run: ``python bench/collision_bench.py [scene:robot:seed ...]`` (default packed and blocked on justin, seed 0).
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from pathlib import Path
from typing import Any, Callable

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from grounding.sim import collision, motion  # noqa: E402
from kb import load_kb, load_scene  # noqa: E402
from reasoner.run import run_task  # noqa: E402
from reasoner.sweep import sweep_from_yaml  # noqa: E402


def counted(run: Callable[[], Any]) -> tuple[Any, dict[str, float]]:
    """Run ``run()`` with the counting wrappers in place; its result and the counts."""
    n: dict[str, float] = dict.fromkeys(("syncs", "rebuilt", "full_rebuild", "sync_s", "plans", "rrt_attempts",
                                         "rrt_checks", "postcheck_failed", "postcheck_s"), 0)
    keep_sync, keep_rrt, keep_check = collision.CollisionWorld.sync, motion.rrt_connect, \
        motion.MotionPlanner.check_path
    keep_plan = motion.MotionPlanner.plan

    def sync(self: collision.CollisionWorld, scene: Any, **kw: Any) -> None:
        before, t0 = self.rebuilt, time.perf_counter()
        keep_sync(self, scene, **kw)
        n["sync_s"] += time.perf_counter() - t0
        n["syncs"] += 1
        n["rebuilt"] += self.rebuilt - before
        n["full_rebuild"] += len(scene.objects)

    def rrt_connect(*a: Any, **kw: Any) -> Any:
        res = keep_rrt(*a, **kw)
        n["rrt_attempts"] += 1
        n["rrt_checks"] += res.checks
        return res

    in_plan = [False]

    def check_path(self: motion.MotionPlanner, paths: Any, **kw: Any) -> Any:
        t0 = time.perf_counter()
        res = keep_check(self, paths, **kw)
        if in_plan[0] and kw.get("world") is None:  # the exact post-check of a planned path
            n["postcheck_s"] += time.perf_counter() - t0
            n["postcheck_failed"] += res is not None
        return res

    def plan(self: motion.MotionPlanner, *a: Any, **kw: Any) -> Any:
        n["plans"] += 1
        in_plan[0] = True
        try:
            return keep_plan(self, *a, **kw)
        finally:
            in_plan[0] = False

    collision.CollisionWorld.sync = sync  # type: ignore[method-assign]
    motion.rrt_connect = rrt_connect  # type: ignore[assignment]
    motion.MotionPlanner.check_path = check_path  # type: ignore[method-assign]
    motion.MotionPlanner.plan = plan  # type: ignore[method-assign]
    try:
        return run(), n
    finally:
        collision.CollisionWorld.sync = keep_sync  # type: ignore[method-assign]
        motion.rrt_connect = keep_rrt
        motion.MotionPlanner.check_path = keep_check  # type: ignore[method-assign]
        motion.MotionPlanner.plan = keep_plan  # type: ignore[method-assign]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="*", default=["packed:justin:0", "blocked:justin:0"])
    args = ap.parse_args(argv)
    logging.disable(logging.WARNING)
    problems = {p.label: dict(p.settings) for p in sweep_from_yaml(ROOT / "bench" / "tamp.yaml").problems}
    print("| run | success | attempts | syncs | objects rebuilt | full rebuilds would build | sync s | motion plans "
          "| RRT attempts | RRT checks | post-checks failed | post-check s |")
    print("|" + "---|" * 12)
    for spec in args.runs:
        scene, robot, seed = spec.split(":")
        kb = load_kb(use_env=False)
        sc = load_scene(kb, ROOT / "scenes" / f"{scene}.yaml", robot=robot or None)
        res, n = counted(lambda: run_task(kb, sc.goal or "", robot=robot or None, seed=int(seed),
                                          settings=problems.get(scene, {}), scene=sc.name))
        print(f"| {spec} | {res.success} | {len(res.trace.attempts)} | {n['syncs']:.0f} | {n['rebuilt']:.0f} | "
              f"{n['full_rebuild']:.0f} | {n['sync_s']:.2f} | {n['plans']:.0f} | {n['rrt_attempts']:.0f} | "
              f"{n['rrt_checks']:.0f} | {n['postcheck_failed']:.0f} | {n['postcheck_s']:.2f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
