"""Executing the same grounded plans under each physics preset (grounding.physics.PHYSICS), interleaved.

Each scene is planned and grounded once (``run_task`` on its seed, executed as
usual); the grounded plan is then executed again and again in fresh physics
scenes, one preset after the other (``fine``, ``fast``, ``fine``, ...), so that
every preset sees the same plans and the same load of the machine. Per scene
and preset: whether every object ended where the simulation put it, the
largest deviation and joint tracking error, the problems seen, the simulated
seconds, the wall and CPU seconds of execution (medians over the repeats), the
simulated seconds per wall and per CPU second, and the ratio of the medians to
the first preset's. The outcome columns must not differ between presets.

Run: ``python bench/physics_bench.py [--repeat 3] [scene:robot:seed ...]`` (default: the paper scenes and
the TAMP problems on justin, seed 0).
"""

from __future__ import annotations

import argparse
import logging
import statistics
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import grounding.session as session  # noqa: E402
from grounding.physics import PHYSICS  # noqa: E402
from grounding.playback import execute_plan  # noqa: E402
from kb import load_kb, load_scene  # noqa: E402
from reasoner.run import run_task  # noqa: E402
from reasoner.sweep import sweep_from_yaml  # noqa: E402

DEFAULT = ["pick_and_place::0", "serve_ketchup_bottle::0", "serve_ketchup_dispenser::0", "cut_ribbon::0",
           "packed:justin:0", "blocked:justin:0", "tower:pr2:0", "kitchen:justin:0"]


def grounded(scene: str, robot: str, seed: int) -> dict[str, Any]:
    """Plan, ground and execute one scene as ``run_task`` does; what its execution was given."""
    settings = next((dict(p.settings) for p in sweep_from_yaml(ROOT / "bench" / "tamp.yaml").problems
                     if p.label == scene), {})
    got: dict[str, Any] = {}
    keep = session.Grounding.execute

    def execute(self: session.Grounding, result: Any, **kw: Any) -> Any:  # the plan this run executes
        got.update(model=self.robot.model, specs=self.specs, chosen=result.chosen, final=result.final,
                   tolerance=self.settings.deviation)
        return keep(self, result, **kw)

    session.Grounding.execute = execute  # type: ignore[method-assign]
    try:
        kb = load_kb(use_env=False)
        sc = load_scene(kb, ROOT / "scenes" / f"{scene}.yaml", robot=robot or None)
        res = run_task(kb, sc.goal or "", robot=robot or None, seed=seed, settings=settings, scene=sc.name)
    finally:
        session.Grounding.execute = keep  # type: ignore[method-assign]
    got["success"] = res.success
    return got


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="*", default=DEFAULT, help="scene:robot:seed (robot empty: the scene's)")
    ap.add_argument("--repeat", type=int, default=3, help="executions per preset and scene")
    ap.add_argument("--presets", nargs="*", default=list(PHYSICS), help="the first is the baseline")
    args = ap.parse_args(argv)
    logging.disable(logging.WARNING)
    print("| scene | physics | ok | max deviation mm | max tracking error rad | problems | simulated s | wall s "
          "| CPU s | sim s per wall s | sim s per CPU s | wall ratio | CPU ratio |")
    print("|" + "---|" * 13)
    for spec in args.runs:
        scene, robot, seed = spec.split(":")
        g = grounded(scene, robot, int(seed))
        if "chosen" not in g:
            print(f"| {spec} | - | run failed before execution | | | | | | | | | | |")
            continue
        rows: dict[str, list[tuple[Any, float, float]]] = {p: [] for p in args.presets}
        for _ in range(args.repeat):
            for p in args.presets:
                t0, c0 = time.perf_counter(), time.process_time()
                r = execute_plan(g["model"], g["specs"], g["chosen"], g["final"], tolerance=g["tolerance"],
                                 physics=PHYSICS[p])
                rows[p].append((r, time.perf_counter() - t0, time.process_time() - c0))
        base_w = statistics.median(w for _, w, _ in rows[args.presets[0]])
        base_c = statistics.median(c for _, _, c in rows[args.presets[0]])
        for p in args.presets:
            r = rows[p][0][0]
            w = statistics.median(x for _, x, _ in rows[p])
            c = statistics.median(x for _, _, x in rows[p])
            same = all((x.ok, x.deviations, x.problems) == (r.ok, r.deviations, r.problems) for x, _, _ in rows[p])
            dev = max((d for d, _ in r.deviations.values()), default=0.0) * 1000
            err = max((t.max_error for t in r.tracks), default=0.0)
            print(f"| {spec} | {p} | {r.ok}{'' if same else ' (repeats differ)'} | {dev:.2f} | {err:.4f} | "
                  f"{'; '.join(r.problems) or '-'} | {r.simulated_seconds:.1f} | {w:.2f} | {c:.2f} | "
                  f"{r.simulated_seconds / w:.1f} | {r.simulated_seconds / c:.1f} | {w / base_w:.2f} | "
                  f"{c / base_c:.2f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
