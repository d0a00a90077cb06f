"""Motion queries with and without checking only what the arm moves, on a run's own queries.

A run (``run_task`` on a scene, robot and seed, without execution) is grounded
as usual; every motion query it makes (``MotionPlanner.plan``: RRT-Connect,
shortcutting and the post-check; ``MotionPlanner.follow``: straight-line moves
and their path check) is answered twice in a row on the same world: once as
the code does it (only
the pairs with a body the moving arm carries are checked once the start is
free: :meth:`grounding.sim.collision.CollisionWorld.only_moving`) and once with
every pair checked, alternating which goes first. Per kind of query: how many,
whether every answer was the same (it must be: the narrowed pairs cannot
change along the path), and the CPU seconds of each with their ratio.

Run: ``python bench/narrowing_bench.py [scene:robot:seed ...]`` (default: ``blocked:justin:0 blocked:pr2:0``).
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import sys
import time
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import grounding.sim.motion as motion  # noqa: E402
from grounding.sim.collision import CollisionWorld  # noqa: E402
from kb import load_kb, load_scene  # noqa: E402
from reasoner.run import run_task  # noqa: E402
from reasoner.sweep import sweep_from_yaml  # noqa: E402

DEFAULT = ["blocked:justin:0", "blocked:pr2:0"]


@contextlib.contextmanager
def _every_pair(self: CollisionWorld, arms: Any) -> Iterator[bool]:
    yield False


def _same(a: Any, b: Any) -> bool:
    """Two motion results alike: status, reason, colliding pairs, RRT work and every path row."""
    return (a.status, a.reason, a.collision, a.checks) == (b.status, b.reason, b.collision, b.checks) and \
        a.paths.keys() == b.paths.keys() and all(np.array_equal(a.paths[k], b.paths[k]) for k in a.paths)


def measure(spec: str) -> dict[str, list[float]]:
    """Ground one run, answering each query both ways; per kind: [count, same, narrowed CPU s, every pair CPU s]."""
    scene, robot, seed = spec.split(":")
    narrowed = CollisionWorld.only_moving
    got: dict[str, list[float]] = {}
    flip = [False]

    def twice(kind: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        def run(*args: Any, **kw: Any) -> Any:
            answers: dict[bool, Any] = {}
            spent: dict[bool, float] = {}
            flip[0] = not flip[0]
            for narrow in ((True, False) if flip[0] else (False, True)):
                CollisionWorld.only_moving = narrowed if narrow else _every_pair  # type: ignore[method-assign]
                t0 = time.process_time()
                answers[narrow] = fn(*args, **kw)
                spent[narrow] = time.process_time() - t0
            CollisionWorld.only_moving = narrowed  # type: ignore[method-assign]
            row = got.setdefault(kind, [0, 0, 0.0, 0.0])
            row[0] += 1
            row[1] += _same(answers[True], answers[False])
            row[2] += spent[True]
            row[3] += spent[False]
            return answers[True]
        return run

    plan, follow = motion.MotionPlanner.plan, motion.MotionPlanner.follow
    motion.MotionPlanner.plan = twice("RRT-Connect, shortcut and post-check", plan)  # type: ignore[method-assign]
    motion.MotionPlanner.follow = twice("straight-line moves", follow)  # type: ignore[method-assign]
    try:
        kb = load_kb(use_env=False)
        sc = load_scene(kb, ROOT / "scenes" / f"{scene}.yaml", robot=robot or None, seed=int(seed))
        settings = next((dict(p.settings) for p in sweep_from_yaml(ROOT / "bench" / "tamp.yaml").problems
                         if p.label == scene), {})  # packed: the lattice, as its task script
        run_task(kb, sc.goal or "", robot=robot or None, seed=int(seed), scene=sc.name,
                 settings={**settings, "execute": False})
    finally:
        motion.MotionPlanner.plan = plan  # type: ignore[method-assign]
        motion.MotionPlanner.follow = follow  # type: ignore[method-assign]
    return got


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="*", default=DEFAULT, help="scene:robot:seed")
    args = ap.parse_args(argv)
    logging.disable(logging.WARNING)
    print("| run | queries | count | same answers | CPU s, only what moves | CPU s, every pair | ratio |")
    print("|---|---|---|---|---|---|---|")
    for spec in args.runs:
        for kind, (n, same, narrow, every) in measure(spec).items():
            print(f"| {spec} | {kind} | {n:.0f} | {same:.0f}/{n:.0f} | {narrow:.2f} | {every:.2f} | "
                  f"{narrow / every if every else 0.0:.2f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
