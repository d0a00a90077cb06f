"""Benchmark of the symbolic layer: domain generation and planning in cluttered worlds.

Worlds of 10, 100 and 1000 objects are built through the public kb API
(``load_kb``, ``kb.world.set_robot/add_instance/assert_fact``): a table, one
tray per ten objects, and bottles, bowls, ketchup bottles and dispensers
(filled), posts, shears and ribbons spread over trays and table, with the
dual-arm robot. Goals move 1 or 5 objects onto other trays
(``(on small_bottle_0 tray_1)``, ...). Every cell times ``build_task`` and the
planner (pyperplan, fd) with and without goal-relevance pruning, as the median
of a few repetitions; each plan is validated outside the timing.

Each planner call is capped (``--cap`` seconds; pyperplan runs in a forked
child so that it can be stopped, fd gets ``FastDownwardPlanner(timeout_s=...)``).
After a timeout, the same (goal, planner, pruning) is not run at larger sizes:
its cells read ``> N s (not run)``.

Usage::

    python bench/plan_bench.py                  # the full table, about 1-2 minutes
    python bench/plan_bench.py --sizes 10 100 --reps 5
    python bench/plan_bench.py --profile        # cProfile of build_task at the largest size
"""

from __future__ import annotations

import argparse
import cProfile
import io
import multiprocessing as mp
import pstats
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from kb import KnowledgeBase, load_kb  # noqa: E402
from reasoner.domain import Task, build_task  # noqa: E402
from reasoner.pddl import (FastDownwardPlanner, PlanResult, PlanStatus, PyperplanPlanner,  # noqa: E402
                           validate_plan)

#: physical classes of the clutter, in the order objects are made (movable first)
KINDS = ("small_bottle", "bowl", "big_bottle", "ketchup_bottle", "ketchup_dispenser", "post", "hedge_shear",
         "ribbon")
FILLED = {"ketchup_bottle", "ketchup_dispenser"}
PLANNER_NAMES = ("pyperplan", "fd")


def build_world(n: int) -> tuple[KnowledgeBase, list[str], list[str]]:
    """A world of ``n`` objects (the robot's arms not counted); returns the kb, the movable objects and the trays.

    Object ``i`` of the clutter stands on tray ``i % trays`` when ``i`` is odd and on the table otherwise.
    """
    kb = load_kb(use_env=False)
    w = kb.world
    w.set_robot("justin")
    w.add_instance("table", "table")
    w.add_instance("ketchup", "ketchup")
    n_trays = max(2, n // 10)
    trays = [f"tray_{j}" for j in range(n_trays)]
    for t in trays:
        w.add_instance(t, "tray")
        w.assert_fact("on", t, "table")
    movable = []
    for i in range(n - 2 - n_trays):
        kind = KINDS[i % len(KINDS)]
        name = f"{kind}_{i}"
        w.add_instance(name, kind)
        if kind != "ribbon":
            w.assert_fact("on", name, trays[i % n_trays] if i % 2 else "table")
            movable.append(name)
        if kind in FILLED:
            w.assert_fact("filled", name, "ketchup")
    return kb, movable, trays


def make_goal(kb: KnowledgeBase, movable: list[str], trays: list[str], k: int) -> str:
    """Move the first ``k`` movable objects each onto a tray it is not on."""
    atoms = []
    for i, obj in enumerate(movable[:k]):
        target = trays[(i + 1) % len(trays)]
        if kb.world.holds("on", obj, target):
            target = trays[(i + 2) % len(trays)]
        atoms.append(f"(on {obj} {target})")
    return atoms[0] if k == 1 else "(and " + " ".join(atoms) + ")"


def _child(conn: Any, task: Task) -> None:
    start = time.perf_counter()
    result = PyperplanPlanner().solve(task.domain, task.problem)
    conn.send((result, time.perf_counter() - start))
    conn.close()


def solve_capped(planner: str, task: Task, cap: float) -> tuple[PlanResult | None, float]:
    """One planner call within ``cap`` seconds: (result, seconds), or (None, cap) on timeout."""
    if planner == "fd":
        start = time.perf_counter()
        result = FastDownwardPlanner(timeout_s=cap).solve(task.domain, task.problem)
        elapsed = time.perf_counter() - start
        if result.status is PlanStatus.ERROR and "no answer within" in result.reason:
            return None, cap
        return result, elapsed
    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(child, task), daemon=True)
    proc.start()
    child.close()
    if parent.poll(cap):
        result, elapsed = parent.recv()
        proc.join()
        return result, elapsed
    proc.kill()
    proc.join()
    return None, cap


@dataclass
class Cell:
    """One measurement: medians over repetitions (``None``: timed out or not run)."""

    build_s: float
    solve_s: float | None
    kept: int
    total: int
    steps: int = 0
    note: str = ""

    @property
    def end_to_end(self) -> float | None:
        return None if self.solve_s is None else self.build_s + self.solve_s


def measure(kb: KnowledgeBase, goal: str, planner: str, prune: bool, reps: int, cap: float) -> Cell:
    """Median build_task and planner times; repetitions stop early when one run takes over ``cap / 4``."""
    builds, solves = [], []
    task = build_task(kb, goal, prune=prune)
    for _ in range(reps):
        t0 = time.perf_counter()
        task = build_task(kb, goal, prune=prune)
        builds.append(time.perf_counter() - t0)
    st = task.stats
    cell = Cell(statistics.median(builds), None, st["objects_kept"], st["objects_total"])
    for _ in range(reps):
        result, elapsed = solve_capped(planner, task, cap)
        if result is None:
            cell.note = f"> {cap:g} s"
            return cell
        if not result.solved:
            raise SystemExit(f"{planner} found no plan for {goal} ({result.status.value}): {result.reason}")
        ok, why = validate_plan(task.domain, task.problem, result.steps)
        if not ok:
            raise SystemExit(f"{planner} returned an invalid plan for {goal}: {why}")
        cell.steps = len(result.steps)
        solves.append(elapsed)
        if elapsed > cap / 4:
            break
    cell.solve_s = statistics.median(solves)
    return cell


def fmt(seconds: float | None, note: str = "") -> str:
    if seconds is None:
        return note
    return f"{seconds * 1000:.0f} ms" if seconds < 1 else f"{seconds:.2f} s"


def ratio(a: Cell, b: Cell, cap: float) -> str:
    """``a / b`` of end-to-end times; a lower bound when ``a`` timed out, ``-`` when nothing is known."""
    ea, eb = a.end_to_end, b.end_to_end
    if eb is None or eb == 0:
        return "-"
    if ea is None:
        return f"> {cap / eb:.0f}x" if a.note else "-"
    return f"{ea / eb:.1f}x"


def table(header: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    line = lambda r: "  ".join(c.rjust(w) if i > 1 else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths)))  # noqa: E731
    return "\n".join([line(header), "  ".join("-" * w for w in widths), *map(line, rows)])


def run(sizes: list[int], goals: list[int], reps: int, cap: float, log: Callable[[str], None]) -> None:
    results: dict[tuple[int, int, str, bool], Cell] = {}
    gave_up: set[tuple[int, str, bool]] = set()
    world_s: dict[int, float] = {}
    kb0, movable0, trays0 = build_world(10)
    t0 = time.perf_counter()
    build_task(kb0, make_goal(kb0, movable0, trays0, 1))
    cold_s = time.perf_counter() - t0
    for n in sizes:
        t0 = time.perf_counter()
        kb, movable, trays = build_world(n)
        world_s[n] = time.perf_counter() - t0
        for k in goals:
            goal = make_goal(kb, movable, trays, k)
            for prune in (True, False):
                for planner in PLANNER_NAMES:
                    if (k, planner, prune) in gave_up:
                        results[(n, k, planner, prune)] = Cell(0.0, None, 0, 0, note=f"> {cap:g} s (not run)")
                        continue
                    cell = measure(kb, goal, planner, prune, reps, cap)
                    results[(n, k, planner, prune)] = cell
                    if cell.solve_s is None:
                        gave_up.add((k, planner, prune))
                    log(f"  {n:>5} objects, {k}-object goal, {'pruned' if prune else 'full':>6}, {planner:>9}: "
                        f"build {fmt(cell.build_s)}, plan {fmt(cell.solve_s, cell.note)}")

    header = ["objects", "goal", "pruning", "kept", "build_task", "pyperplan", "fd", "best end-to-end"]
    rows = []
    for n in sizes:
        for k in goals:
            for prune in (True, False):
                py, fd = results[(n, k, "pyperplan", prune)], results[(n, k, "fd", prune)]
                ran = py if py.total else fd
                ends = [(c.end_to_end, name) for c, name in ((py, "pyperplan"), (fd, "fd")) if c.end_to_end is not None]
                best = min(ends) if ends else None
                rows.append([str(n), f"{k} obj", "pruned" if prune else "off",
                             f"{ran.kept}/{ran.total}" if ran.total else "-",
                             fmt(ran.build_s) if ran.total else "-", fmt(py.solve_s, py.note), fmt(fd.solve_s, fd.note),
                             f"{fmt(best[0])} ({best[1]})" if best else "-"])
    print(table(header, rows))
    print()
    header2 = ["objects", "goal", "pyperplan full/pruned", "fd full/pruned", "pruned: pyperplan/fd", "full: pyperplan/fd"]
    rows2 = []
    for n in sizes:
        for k in goals:
            c = {(p, pr): results[(n, k, p, pr)] for p in PLANNER_NAMES for pr in (True, False)}
            rows2.append([str(n), f"{k} obj", ratio(c[("pyperplan", False)], c[("pyperplan", True)], cap),
                          ratio(c[("fd", False)], c[("fd", True)], cap),
                          ratio(c[("pyperplan", True)], c[("fd", True)], cap),
                          ratio(c[("pyperplan", False)], c[("fd", False)], cap)])
    print("ratios of end-to-end times (build_task + planner); '> Nx': the numerator hit the cap")
    print(table(header2, rows2))
    print()
    print(f"first build_task of a process (PDDL grammar, parsing the templates): {fmt(cold_s)}; "
          "the cells above are warm")
    print("world built through the kb API in " + ", ".join(f"{fmt(s)} ({n} objects)" for n, s in world_s.items()))
    largest, k = max(sizes), max(goals)
    target = [results[(largest, k, p, True)].end_to_end for p in PLANNER_NAMES]
    fastest = min((t for t in target if t is not None), default=None)
    verdict = "met" if fastest is not None and fastest < 1.0 else "NOT met"
    print(f"target: {largest} objects, {k}-object goal under 1 s end to end with the best backend: "
          f"{fmt(fastest, 'no result')} -> {verdict}")


def profile(n: int, k: int) -> None:
    """cProfile of 20 ``build_task`` calls (pruned) at ``n`` objects."""
    kb, movable, trays = build_world(n)
    goal = make_goal(kb, movable, trays, k)
    build_task(kb, goal)  # the first call parses the templates and builds the grammar
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(20):
        build_task(kb, goal)
    prof.disable()
    out = io.StringIO()
    pstats.Stats(prof, stream=out).sort_stats("tottime").print_stats(15)
    print(out.getvalue())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[10, 100, 1000])
    ap.add_argument("--goals", type=int, nargs="+", default=[1, 5], help="objects the goal touches")
    ap.add_argument("--reps", type=int, default=3, help="repetitions per cell (median)")
    ap.add_argument("--cap", type=float, default=15.0, help="seconds per planner call before giving up")
    ap.add_argument("--profile", action="store_true", help="profile build_task at the largest size instead")
    ap.add_argument("--quiet", action="store_true", help="print the tables only")
    args = ap.parse_args(argv)
    if args.profile:
        profile(max(args.sizes), max(args.goals))
        return 0
    start = time.perf_counter()
    log = (lambda s: None) if args.quiet else (lambda s: print(s, file=sys.stderr, flush=True))
    run(args.sizes, args.goals, args.reps, args.cap, log)
    print(f"benchmark took {time.perf_counter() - start:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
