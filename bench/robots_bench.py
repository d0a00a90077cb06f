"""Benchmark of the paper's scenes on every shipped robot, and of loading a robot from its description.

Part 1: each of the paper's scenes (pick and place, squeeze bottle, dispenser,
ribbon) on every robot the ontology describes (today ``justin``, ``single_arm``,
``panda``, ``pr2``), seeds 0..N-1, end to end as ``pragmata run`` does it
(plan, ground with backtracking and replanning, execute in SAPIEN). A robot's
own scene file ``scenes/<scene>_<robot>.yaml`` is used where one exists (the
objects placed for its reach), else the scene's file with the robot replaced.
Per scene and robot: success count, medians of wall time and its parts,
attempts, backtracks, replans, and the wall-time ratio to justin on the same
scene, measured in the same run. A two-handed task on a one-armed robot
ends in "no plan" (counted as such, not as a failure of grounding).

Part 2: loading each robot: reading its description from the kb, checking
and processing its URDF/SRDF with an empty cache (cold) and with the cache
filled (warm), the whole :class:`~grounding.sim.RobotModel` (cold and warm),
against SAPIEN alone loading the processed URDF into a fresh scene.

Run: ``python bench/robots_bench.py [--seeds 5] [--robots panda pr2] [--only pick_and_place]``.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from kb import load_kb  # noqa: E402
from runs import PARTS, median, parts, timed_run  # noqa: E402

SCENES = ("pick_and_place", "serve_ketchup_bottle", "serve_ketchup_dispenser", "cut_ribbon")


@dataclass(frozen=True)
class Sample:
    ok: bool
    no_plan: bool
    wall: float
    parts: dict[str, float]
    attempts: int
    backtracks: int
    replans: int


def scene_file(scene: str, robot: str) -> tuple[Path, str | None]:
    """The robot's own scene file if there is one, else the scene's file with the robot replaced."""
    own = ROOT / "scenes" / f"{scene}_{robot}.yaml"
    return (own, None) if own.is_file() else (ROOT / "scenes" / f"{scene}.yaml", robot)


def run_once(scene: str, robot: str, seed: int) -> Sample:
    path, override = scene_file(scene, robot)
    res, wall = timed_run(path, seed, robot=override)
    tr = res.trace
    return Sample(res.success, res.ending == "no_plan", wall, parts(res), len(tr.attempts), tr.backtracks, tr.replans)


def scenes_table(seeds: int, robots: list[str], only: list[str] | None) -> None:
    rows: list[tuple[str, str, list[Sample]]] = []
    for scene in SCENES:
        if only and scene not in only:
            continue
        for robot in robots:
            samples = []
            for seed in range(seeds):
                s = run_once(scene, robot, seed)
                samples.append(s)
                state = "ok" if s.ok else ("no plan" if s.no_plan else "FAILED")
                print(f"  {scene} on {robot} seed {seed}: {state} {s.wall:.1f} s, {s.attempts} attempts, "
                      f"{s.backtracks} backtracks, {s.replans} replans", file=sys.stderr, flush=True)
            rows.append((scene, robot, samples))
    base = {scene: median([s.wall for s in samples]) for scene, robot, samples in rows if robot == "justin"}
    print(f"\n{seeds} seeds per scene and robot; times are medians in seconds; 'vs justin' is the ratio of "
          "median wall times on the same scene in this run\n")
    head = ["scene", "robot", "success", "wall", "vs justin", *PARTS, "attempts", "backtracks", "replans"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for scene, robot, samples in rows:
        ok = sum(s.ok for s in samples)
        wall = median([s.wall for s in samples])
        nplan = sum(s.no_plan for s in samples)
        success = f"{ok}/{len(samples)}" + (f" (no plan: {nplan})" if nplan else "")
        ratio = f"{wall / base[scene]:.2f}" if base.get(scene) and not nplan else "-"
        cells = [scene, robot, success, f"{wall:.1f}", ratio,
                 *(f"{median([s.parts[k] for s in samples]):.2f}" for k in PARTS),
                 *(f"{median([float(getattr(s, k)) for s in samples]):g}" for k in ("attempts", "backtracks",
                                                                                     "replans"))]
        print("| " + " | ".join(cells) + " |")


def loading_table(robots: list[str], repeats: int = 3) -> None:
    import sapien

    from grounding.robots.prepare import prepare
    from grounding.sim import RobotModel

    kb = load_kb(use_env=False)
    print(f"\nLoading a robot (median of {repeats}, seconds): description = kb.robot(); prepare = check the "
          "description against the URDF and write the processed files; model = RobotModel (prepare + SAPIEN "
          "+ pinocchio); SAPIEN alone = loader.load() of the processed URDF into a fresh scene\n")
    head = ["robot", "links", "DoF", "description", "prepare cold", "prepare warm", "model cold", "model warm",
            "SAPIEN alone", "model warm / SAPIEN"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for robot in robots:
        times: dict[str, list[float]] = {k: [] for k in head[3:9]}
        model = None
        for _ in range(repeats):
            t0 = time.perf_counter()
            desc = kb.robot(robot)
            times["description"].append(time.perf_counter() - t0)
            with tempfile.TemporaryDirectory() as tmp:
                os.environ["PRAGMATA_CACHE"] = tmp
                t0 = time.perf_counter()
                prepare(desc)
                times["prepare cold"].append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                prepare(desc)
                times["prepare warm"].append(time.perf_counter() - t0)
            with tempfile.TemporaryDirectory() as tmp:
                os.environ["PRAGMATA_CACHE"] = tmp
                t0 = time.perf_counter()
                RobotModel(desc)
                times["model cold"].append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                model = RobotModel(desc)
                times["model warm"].append(time.perf_counter() - t0)
                scene = sapien.Scene([sapien.physx.PhysxCpuSystem()])
                loader = scene.create_urdf_loader()
                loader.fix_root_link = True
                t0 = time.perf_counter()
                loader.load(str(model.urdf), str(model.physics_srdf))
                times["SAPIEN alone"].append(time.perf_counter() - t0)
            os.environ.pop("PRAGMATA_CACHE", None)
        assert model is not None
        med = {k: median(v) for k, v in times.items()}
        print("| " + " | ".join([robot, str(len(model.link_names)), str(len(model.joint_names)),
                                 *(f"{med[k]:.3f}" for k in head[3:9]),
                                 f"{med['model warm'] / med['SAPIEN alone']:.2f}"]) + " |")


_FIRST = """
import os, sys, tempfile, time
sys.path.insert(0, {root!r})
import sapien
from kb import load_kb
from grounding.sim import RobotModel
desc = load_kb(use_env=False).robot({robot!r})
os.environ["PRAGMATA_CACHE"] = tempfile.mkdtemp()
if {sapien_only!r}:
    model_urdf = {urdf!r}
    scene = sapien.Scene([sapien.physx.PhysxCpuSystem()])
    loader = scene.create_urdf_loader()
    loader.fix_root_link = True
    t0 = time.perf_counter()
    loader.load(model_urdf, {srdf!r})
else:
    t0 = time.perf_counter()
    RobotModel(desc)
print(time.perf_counter() - t0)
"""


def first_load_table(robots: list[str]) -> None:
    """The first load in a fresh process (imports done, mesh files not yet read), model vs SAPIEN alone."""
    import subprocess

    from grounding.sim import RobotModel

    kb = load_kb(use_env=False)
    print("\nFirst load in a fresh process (imports excluded, empty cache; seconds): the model from the "
          "description against SAPIEN alone loading the processed URDF\n")
    print("| robot | model | SAPIEN alone | ratio |")
    print("|---|---|---|---|")
    for robot in robots:
        model = RobotModel(kb.robot(robot))
        out = []
        for sapien_only in (False, True):
            code = _FIRST.format(root=str(ROOT), robot=robot, sapien_only=sapien_only, urdf=str(model.urdf),
                                 srdf=str(model.physics_srdf))
            res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
            out.append(float(res.stdout.strip().splitlines()[-1]))
        print(f"| {robot} | {out[0]:.2f} | {out[1]:.2f} | {out[0] / out[1]:.2f} |")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=5, help="seeds 0 .. N-1 per scene and robot")
    ap.add_argument("--robots", nargs="*", help="robots (default: every robot the ontology describes; justin is "
                    "the baseline)")
    ap.add_argument("--only", nargs="*", help="only these scenes")
    ap.add_argument("--no-scenes", action="store_true", help="only the loading table")
    args = ap.parse_args(argv)
    logging.disable(logging.WARNING)
    chosen = args.robots or load_kb(use_env=False).robots()
    robots = ["justin", *(r for r in chosen if r != "justin")]
    t0 = time.perf_counter()
    if not args.no_scenes:
        scenes_table(args.seeds, robots, args.only)
    loading_table(robots)
    first_load_table(robots)
    print(f"\ntotal {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
