"""``make demo``: the paper's experiments, one after the other.

For each scene: load the knowledge base and the scene, solve the goal (plan,
ground with backtracking, execute in physics), print the plan, the attempt
tree, backtracks and replans, and the final facts; write pictures of the
initial and final state, a 2 × 3 contact sheet of the executed motion
(``<scene>_motion.png``) and the attempt tree to ``out/`` (or ``--pictures``),
and per experiment the trace (``<scene>_trace.json``, validated against its
schema), a film of the executed motion rendered from the trace
(``<scene>.gif``), one self-contained HTML page (``<scene>.html``: plan,
attempt tree, pictures, film, timings) and an interactive 3D view that plays
the motion (``<scene>_3d.html``, three.js). Then the single-arm cases: the same
ontology, a robot with one arm.

Run: ``python scenes/demo.py [--seed N] [--pictures DIR] [--only NAME ...] [--frames N]``
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from kb import load_kb, load_scene  # noqa: E402
from reasoner import plan_goal  # noqa: E402
from reasoner.progress import quiet_from_env  # noqa: E402
from reasoner.run import report, run_task  # noqa: E402

EXPERIMENTS = [
    ("pick_and_place", "pick and place with backtracking (paper Fig. 4/5)"),
    ("pick_and_place_unreachable", "the right arm cannot reach: a failure fact and a replan"),
    ("serve_ketchup_bottle", "serve ketchup with a squeeze bottle (one hand)"),
    ("serve_ketchup_dispenser", "serve ketchup with a dispenser (two hands, backtracking into the bowl's pick)"),
    ("cut_ribbon", "cut a ribbon with a hedge shear (two hands, articulated tool)"),
    ("pick_and_place_panda", "the same objects, a real robot: the Franka Panda (example-robot-data)"),
    ("cut_ribbon_pr2", "the same shear, a real dual-arm robot: the PR2 (example-robot-data)"),
]
SINGLE_ARM = [
    ("serve_ketchup_both", "bottle and dispenser, one arm: must use the bottle"),
    ("serve_ketchup_dispenser", "dispenser only, one arm"),
    ("cut_ribbon", "hedge shear, one arm"),
]


def banner(text: str) -> None:
    print(f"\n{'=' * 78}\n{text}\n{'=' * 78}", flush=True)


def film_and_report(kb, name: str, result, outdir: Path, pictures: list[Path], frames: int) -> None:  # noqa: ANN001
    """The run's trace (validated), its animation and its HTML page in ``outdir``."""
    import json

    from grounding.animate import animate
    from grounding.report import write_report
    from grounding.trace import validate
    from grounding.view3d import write_view

    data = result.trace.to_json()
    trace = outdir / f"{name}_trace.json"
    validate(data, source=str(trace))
    trace.write_text(json.dumps(data, indent=1) + "\n")
    film = view = None
    if data["motion"]:
        film = animate(kb, data, outdir / f"{name}.gif", max_frames=frames, size=(400, 300))
        view = write_view(kb, data, outdir / f"{name}_3d.html")
    page = write_report(trace, outdir / f"{name}.html", images=[p for p in pictures if p.exists()], animation=film)
    print(f"trace {trace.name}, " + (f"film {film.name}, 3D view {view.name}, " if film and view else "")
          + f"report {page.name}")


def run_experiment(name: str, what: str, seed: int, outdir: Path, frames: int = 60) -> bool:
    from grounding.run_pictures import run_pictures

    banner(f"{name}: {what}")
    kb = load_kb()
    scene = load_scene(kb, ROOT / "scenes" / f"{name}.yaml")
    print(f"goal: {scene.goal}    robot: {scene.robot}    seed: {seed}")
    t0 = time.perf_counter()
    result = run_task(kb, scene.goal or "", seed=seed, scene=name, scene_file=scene.path,
                      progress=None if quiet_from_env() else lambda line: print(f"  | {line}", flush=True))
    dt = time.perf_counter() - t0
    print()
    print(report(result, kb))
    print(f"{'solved' if result.success else 'FAILED'} in {dt:.1f} s")
    shots = run_pictures(kb, result.trace.to_json(), outdir, name=name)  # what `pragmata report` draws
    film_and_report(kb, name, result, outdir, shots, frames)
    return result.success


def single_arm(name: str, what: str) -> None:
    kb = load_kb()
    scene = load_scene(kb, ROOT / "scenes" / f"{name}.yaml", robot="single_arm")
    outcome = plan_goal(kb, scene.goal or "")
    print(f"\n{name} with single_arm ({what}):")
    if outcome.solved:
        for step in outcome.steps:
            print(f"  {step}")
    else:
        print("  " + outcome.message.replace("\n", "\n  "))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--pictures", type=Path, default=ROOT / "out")
    ap.add_argument("--only", nargs="*", help="run only these experiments")
    ap.add_argument("--frames", type=int, default=60, help="at most this many frames per film")
    args = ap.parse_args(argv)
    args.pictures.mkdir(parents=True, exist_ok=True)

    from reasoner.cli import main as pragmata

    banner("the knowledge base: pragmata classes")
    pragmata(["classes"])
    print("\n$ pragmata query 'SELECT ?c WHERE { ?c rdfs:subClassOf+ p:_container } ORDER BY ?c'")
    pragmata(["query", "SELECT ?c WHERE { ?c rdfs:subClassOf+ p:_container } ORDER BY ?c"])

    ok = True
    t0 = time.perf_counter()
    for name, what in EXPERIMENTS:
        if args.only and name not in args.only:
            continue
        ok = run_experiment(name, what, args.seed, args.pictures, args.frames) and ok
    banner("a robot with one arm: same objects, same knowledge")
    for name, what in SINGLE_ARM:
        if not args.only or name in args.only:
            single_arm(name, what)
    print(f"\npictures in {args.pictures}; total {time.perf_counter() - t0:.0f} s")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
