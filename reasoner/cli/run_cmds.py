"""CLI command ``run``: plan, ground with backtracking, replan on failure, execute (:func:`reasoner.run.run_task`).

Progress (which step, which attempt, what failed) goes to stderr while the run
works; the summary — the plan, the attempt tree in the style of the paper's
Fig. 5, attempts per step, backtracks, replans and where the time went — to
stdout. A failed run prints its summary, then ``error: <why>`` on stderr and
exits with 1.

``--save-world`` keeps every graph in TriG or N-Quads (``.trig``, ``.nq``) or
exports the world graph alone (``.ttl``); if another run saved the same file
while this one worked, the save is refused (exit 1) and that file is kept.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Annotated, Any, Optional

import typer

from kb.errors import PragmataError, where

from ..pddl import PLANNERS
from ..run import RunResult, run_task
from .common import OntologyOpt, app, fail, handle_errors, open_kb, table_text
from .plan_cmds import GoalOpt, PlannerOpt, RobotOpt, SceneArg, open_scene, scene_goal

__all__ = ["run", "summary"]

SeedOpt = Annotated[int, typer.Option("--seed", help="Seeds every sampler: the same scene, goal and seed give the "
                                      "same attempts.")]
TraceOpt = Annotated[Optional[Path], typer.Option("--trace", help="Write the trace (every attempt) as JSON here.",
                                                  show_default=False)]
SaveOpt = Annotated[Optional[Path], typer.Option("--save-world", help="Save the world after the run: .trig or .nq "
                                                 "keep every graph (world, failure facts, experience), .ttl the "
                                                 "world graph only. Refused if another run changed the file "
                                                 "meanwhile.", show_default=False)]
ReplansOpt = Annotated[int, typer.Option("--max-replans", help="How often to plan again after a geometric failure.")]
NoExecOpt = Annotated[bool, typer.Option("--no-execute", help="Ground only; do not execute in the physics scene.")]
FaultsOpt = Annotated[float, typer.Option("--faults", help="Seeded execution faults: with this probability a "
                                          "grasp slips during transport, and an object is displaced before a "
                                          "step; execution is then monitored step by step and recovers.")]
RecoveriesOpt = Annotated[int, typer.Option("--max-recoveries", help="How often to recover from a deviation seen "
                                            "in execution.")]
NoFilterOpt = Annotated[bool, typer.Option("--no-filter-first", help="Plan motions without checking the goal "
                                           "configurations (IK + collision) first.")]


def _write_json(path: Path, data: Any) -> None:
    """Write JSON atomically (temp file in the same folder, then rename)."""
    folder = path.parent if str(path.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    except OSError as e:
        raise PragmataError(f"cannot write the trace to {where(path)}: {e.strerror or e}") from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            json.dump(data, f, indent=2)
            f.write("\n")
        os.replace(tmp, path)
    except OSError as e:
        Path(tmp).unlink(missing_ok=True)
        raise PragmataError(f"cannot write the trace to {where(path)}: {e.strerror or e}") from None


def summary(result: RunResult) -> str:
    """The end-of-run text: plan, attempt tree, attempts per step, backtracks, replans, times."""
    tr = result.trace
    lines = [f"scene {tr.scene or '-'}, goal {tr.goal}, robot {tr.robot}, seed {tr.seed}, planner {tr.planner}", ""]
    if result.steps:
        lines.append("plan:")
        lines += [f"  {i + 1}. {s}" for i, s in enumerate(result.steps)]
        lines.append("")
    lines.append("attempts:")
    lines.append(tr.tree() if tr.plans else "  (none)")
    lines.append("")
    rows = []
    for p in tr.plans:
        for i, (text, n, ok) in enumerate(p.per_step()):
            rows.append([str(p.replan), str(i + 1), text, str(n), str(ok)])
    if rows:
        lines.append(table_text(["plan", "step", "action", "attempts", "ok"], rows))
        lines.append("")
    for r in result.recoveries:
        lines.append(f"recovery {r['recovery']} (plan {r['plan']}, step {r['step']}): {r['message']}")
        lines += [f"  observed: {c['change']} {c['fact']}" for c in r["observed"]]
    if result.recoveries:
        lines.append("")
    lines.append(f"backtracks: {tr.backtracks}   replans: {tr.replans}")
    t, c = tr.times, tr.counts
    lines.append(table_text(["time", "seconds", "calls"], [
        ["planning", f"{t.get('planning', 0):.3f}", ""],
        ["IK", f"{t.get('ik', 0):.3f}", str(c.get("ik", 0))],
        ["collision checks", f"{t.get('collision', 0):.3f}", str(c.get("collision", 0))],
        ["motion planning", f"{t.get('motion', 0):.3f}", str(c.get("motion", 0))],
        ["execution", f"{t.get('execution', 0):.3f}", ""],
        ["total", f"{t.get('total', 0):.3f}", ""],
    ]))
    if result.execution is not None and result.execution.deviations:
        lines.append("")
        lines.append(table_text(["object", "executed vs simulated (mm)", "(deg)"], [
            [n, f"{d * 1000:.1f}", f"{a:.1f}"] for n, (d, a) in sorted(result.execution.deviations.items())]))
    lines.append("")
    lines.append(result.message)
    return "\n".join(lines)


@app.command()
def run(scene: SceneArg, goal: GoalOpt = None, robot: RobotOpt = None, seed: SeedOpt = 0,
        planner: PlannerOpt = "pyperplan", trace: TraceOpt = None, save_world: SaveOpt = None,
        max_replans: ReplansOpt = 3, no_execute: NoExecOpt = False, no_filter_first: NoFilterOpt = False,
        faults: FaultsOpt = 0.0, max_recoveries: RecoveriesOpt = 3, ontology: OntologyOpt = None) -> None:
    """Plan the goal, ground it in simulation with backtracking, replan on failure, execute; print the trace."""
    if planner not in PLANNERS:
        raise fail(f"unknown planner {planner!r}; valid planners: {', '.join(sorted(PLANNERS))}", 2)
    if not 0.0 <= faults <= 1.0:
        raise fail(f"--faults must be a probability in [0, 1], got {faults}", 2)
    settings: dict[str, Any] = {"execute": not no_execute, "filter_first": not no_filter_first,
                                "faults": faults, "max_recoveries": max_recoveries}
    with handle_errors():
        kb = open_kb(ontology)
        sc = open_scene(kb, scene, robot)
        if save_world is not None:  # its format now, and what it holds: a save refuses if another run changed it
            kb.world.expect_file(save_world)
        result = run_task(kb, scene_goal(sc, goal), robot=robot, seed=seed, planner=planner, max_replans=max_replans,
                          settings=settings, progress=lambda line: typer.echo(line, err=True), scene=sc.name)
        if trace is not None:
            _write_json(trace, result.trace.to_json())
        if save_world is not None:
            kb.world.save(save_world)
    typer.echo(summary(result))
    if trace is not None:
        typer.echo(f"trace written to {where(trace)}", err=True)
    if save_world is not None:
        typer.echo(f"world written to {where(save_world)}", err=True)
    if not result.success:
        raise fail(result.message or "the run failed")
