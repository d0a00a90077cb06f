"""Benchmark of grounding on the pick-and-place scene: where the time goes, and filter-first or not.

For each seed the whole run (:func:`reasoner.run.run_task`: plan, ground with
backtracking, apply effects) is done twice, once with ``filter_first`` (the
goal configurations of an alternative's operations — IK + collision check —
are checked before any motion planning, and only collision-free IK solutions
reach the planner) and once without (each operation plans as it comes; the
planner rejects goals in collision), interleaved so that both see the same
machine. Execution in the physics is timed in one extra run (it does not
depend on the variant).

Printed: per query kind (IK call, collision check, motion plan — RRTConnect or
a straight line — and execution) the count, the time per call and the share of
the whole run; then both variants side by side with their ratio, and which is
faster (``grounding.simstate.Settings.filter_first`` should name that one).

Then the cost of failed against successful motion plans. RRT-Connect is
bounded by a budget of collision checks (``Settings.motion_budget``), so a
failed plan costs that budget, never a time limit. Measured on random queries
in a narrow scene (the first arm, fingers closed, from home to collision-free
goal configurations close beside a bottle, drawn with a fixed seed; some are
not solved within the budget) and on the RRT plans of the runs above: work (collision checks) and seconds, median and max,
each against the successful plans of the same run (the baseline), plus the
time of one collision check measured in the same run.

Usage::

    python bench/ground_bench.py               # seeds 0-4, one to two minutes
    python bench/ground_bench.py --seeds 10 --queries 40
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from grounding.simstate import Settings, Work  # noqa: E402
from kb import load_kb, load_scene  # noqa: E402
from reasoner.cli.common import table_text  # noqa: E402
from reasoner.progress import to_stderr  # noqa: E402
from reasoner.run import RunResult, run_task  # noqa: E402

SCENE = Path(__file__).resolve().parent.parent / "scenes" / "pick_and_place.yaml"
KINDS = (("ik", "IK call"), ("collision", "collision check"), ("motion", "motion plan"), ("planning", "symbolic plan"))


def one_run(seed: int, filter_first: bool, execute: bool = False) -> RunResult:
    kb = load_kb(use_env=False)
    scene = load_scene(kb, SCENE)
    assert scene.goal is not None
    return run_task(kb, scene.goal, seed=seed, settings={"filter_first": filter_first, "execute": execute},
                    scene=scene.name)


def ms(x: float) -> str:
    return f"{x * 1000:.3f}"


def per_query(results: list[RunResult], exec_run: RunResult) -> str:
    total = sum(r.trace.times["total"] for r in results)
    rows = []
    for kind, label in KINDS:
        samples = [s for r in results if r.stats for s in r.stats.samples.get(kind, [])]
        if not samples:
            continue
        spent = sum(samples)
        rows.append([label, str(len(samples)), ms(statistics.mean(samples)), ms(statistics.median(samples)),
                     ms(max(samples)), f"{spent:.3f}", f"{100 * spent / total:.1f} %"])
    other = total - sum(float(r[5]) for r in rows)
    rows.append(["other (bodies, syncing, effects)", "", "", "", "", f"{other:.3f}", f"{100 * other / total:.1f} %"])
    rows.append(["whole run", str(len(results)), ms(total / len(results)), "", "", f"{total:.3f}", "100 %"])
    ex = exec_run.trace.times["execution"]
    rows.append(["execution (one extra run)", "1", ms(ex), "", "", f"{ex:.3f}",
                 f"{100 * ex / exec_run.trace.times['total']:.1f} % of that run"])
    return table_text(["query", "calls", "mean ms", "median ms", "max ms", "total s", "share"], rows)


def variant_row(name: str, results: list[RunResult]) -> list[str]:
    t = [r.trace.times["total"] for r in results]
    c: dict[str, int] = {k: sum(r.trace.counts.get(k, 0) for r in results) for k in ("ik", "collision", "motion")}
    motion = sum(r.trace.times["motion"] for r in results)
    return [name, f"{sum(r.success for r in results)}/{len(results)}",
            str(sum(len(r.trace.attempts) for r in results)), str(c["motion"]), f"{motion:.2f}", str(c["ik"]),
            str(c["collision"]), f"{statistics.mean(t):.3f}", f"{statistics.median(t):.3f}", f"{sum(t):.2f}"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=5, help="seeds 0 .. N-1 (default 5)")
    ap.add_argument("--queries", type=int, default=20, help="random motion queries (default 20)")
    ap.add_argument("--quiet", "-q", action="store_true", help="no progress lines on stderr (also PRAGMATA_QUIET=1)")
    args = ap.parse_args(argv)
    say = to_stderr(args.quiet) or (lambda text: None)
    say("warm-up run (imports, first SAPIEN scene)")
    one_run(0, True)  # warm-up: imports, first SAPIEN scene
    runs: dict[bool, list[RunResult]] = {True: [], False: []}
    for seed in range(args.seeds):
        for ff in (True, False):
            r = one_run(seed, ff)
            runs[ff].append(r)
            say(f"  seed {seed} {'filter-first' if ff else 'no filter'}: {'ok' if r.success else 'FAILED'} "
                f"{r.trace.times['total']:.1f} s, {len(r.trace.attempts)} attempts")
    say("one run with execution in physics")
    exec_run = one_run(0, Settings().filter_first, execute=True)
    print(f"pick and place ({SCENE.name}), seeds 0-{args.seeds - 1}, planning + grounding + effects per run\n")
    print("where the time goes (filter-first runs):")
    print(per_query(runs[True], exec_run))
    print("\nfilter-first against planning as the operations come (same seeds, interleaved):")
    header = ["variant", "success", "attempts", "motion plans", "motion s", "IK calls", "checks", "mean s", "median s",
              "total s"]
    print(table_text(header, [variant_row("filter-first", runs[True]), variant_row("no filter", runs[False])]))
    t_on = sum(r.trace.times["total"] for r in runs[True])
    t_off = sum(r.trace.times["total"] for r in runs[False])
    m_on = sum(r.trace.counts.get("motion", 0) for r in runs[True])
    m_off = sum(r.trace.counts.get("motion", 0) for r in runs[False])
    print(f"\nratio no-filter / filter-first: total time {t_off / t_on:.2f}x, motion plans {m_off / max(1, m_on):.2f}x")
    same = sum(a == b for a, b in zip(_keys(runs[True]), _keys(runs[False])))
    print(f"runs whose attempts had the same outcomes in both variants: {same}/{args.seeds}")
    faster = t_on <= t_off
    default = Settings().filter_first
    print(f"faster: {'filter-first' if faster else 'no filter'}; default Settings.filter_first = {default}"
          + ("" if faster == default else "  <-- the default is the slower variant"))
    queries, check_s = random_queries(args.queries)
    scene_work = [w for r in runs[True] + runs[False] if r.stats for w in r.stats.work]
    base = [w for w in queries if w.outcome == "ok"]
    print(f"\ncost of motion plans (RRT-Connect, budget {Settings().motion_budget} collision checks per attempt; "
          f"baseline: the successful random queries; one collision check: {check_s * 1e6:.0f} µs median):")
    header = ["plans", "outcome", "n", "checks med", "checks max", "s med", "s max", "checks / base", "s / base"]
    print(table_text(header, cost_rows(f"random queries ({args.queries})", queries, base)
                     + cost_rows("the runs above", scene_work, base)))
    return 0


TABLE_TOP = 0.75


def narrow_scene(model: Any) -> Any:
    """A table on one leg, a bottle and a wall (as in ``tests/grounding/test_engine_robot.py``)."""
    from grounding.sim import ObjectSpec, SimScene
    from kb.pose import Pose
    from kb.values import Geometry, Shape

    table = Geometry((Shape("box", Pose((0, 0, TABLE_TOP - 0.025)), size=(0.6, 1.2, 0.05)),
                      Shape("box", Pose((0, 0, (TABLE_TOP - 0.05) / 2)), size=(0.08, 0.08, TABLE_TOP - 0.05))))
    bottle = Geometry((Shape("cylinder", Pose((0, 0, 0.1)), radius=0.03, height=0.2),))
    wall = Geometry((Shape("box", Pose((0, 0, 0.175)), size=(0.3, 0.03, 0.35)),))
    return SimScene(model, [ObjectSpec("table", table, Pose((0.8, 0, 0)), static=True),
                            ObjectSpec("bottle", bottle, Pose((0.62, -0.25, TABLE_TOP)), mass=0.3),
                            ObjectSpec("wall", wall, Pose((0.65, 0.1, TABLE_TOP)), static=True)])


def random_queries(n: int) -> tuple[list[Work], float]:
    """``n`` motion plans of the first arm, fingers closed, from home to goals drawn with a fixed
    seed close beside a bottle (side approaches 4-6 cm from its axis, 6-14 cm above the table: the
    hard query of ``test_engine_robot``, varied; some are not solved within the budget), and the
    median seconds of one collision check, all measured in this run."""
    import numpy as np

    from grounding.sim import CollisionWorld, MotionPlanner, RobotModel
    from kb.pose import Pose

    model = RobotModel("justin")
    sim = narrow_scene(model)
    arm = model.arms[0]
    sim.set_opening(arm, 0.0)
    world = CollisionWorld(model)
    world.sync(sim)
    rng = np.random.default_rng(0)
    goals: list[np.ndarray] = []
    check_s: list[float] = []

    def free(q: np.ndarray) -> bool:
        t0 = time.perf_counter()
        ok = world.check_arm(arm, q).ok
        check_s.append(time.perf_counter() - t0)
        return ok

    while len(goals) < n:
        tool = Pose.from_xyz_rpy((0.62 + rng.uniform(-0.02, 0.02), -0.25 + rng.uniform(0.04, 0.06),
                                  TABLE_TOP + rng.uniform(0.06, 0.14)), (0, 0, 0)) * \
            Pose.from_xyz_rpy((0, 0, 0), (0, 90, 0))
        q = model.ik(arm, tool, rng=rng, attempts=40, accept=free, best_of=4)
        if q is not None:
            goals.append(q)
    planner = MotionPlanner(model, budget=Settings().motion_budget)
    out = []
    for k, goal in enumerate(goals):
        res = planner.plan(sim, arm, goal, seed=k)
        out.append(Work("motion", res.status.value, res.checks, res.seconds))
    return out, statistics.median(check_s)


def cost_rows(label: str, work: list[Work], base: list[Work]) -> list[list[str]]:
    """Per outcome: count, checks and seconds (median, max), and the ratios against ``base``."""
    rows = []
    b_units = statistics.median(w.units for w in base) if base else 0
    b_s = statistics.median(w.seconds for w in base) if base else 0.0
    for outcome in sorted({w.outcome for w in work}, key=lambda o: (o != "ok", o)):
        ws = [w for w in work if w.outcome == outcome]
        units = [w.units for w in ws]
        secs = [w.seconds for w in ws]
        med_u, med_s = statistics.median(units), statistics.median(secs)
        rows.append([label, outcome, str(len(ws)), f"{med_u:.0f}", str(max(units)), f"{med_s:.3f}", f"{max(secs):.3f}",
                     f"{med_u / b_units:.1f}x" if b_units else "-", f"{med_s / b_s:.1f}x" if b_s else "-"])
    return rows


def _keys(results: list[RunResult]) -> list[Any]:
    return [tuple((a.id, a.outcome) for a in r.trace.attempts) for r in results]


if __name__ == "__main__":
    sys.exit(main())
