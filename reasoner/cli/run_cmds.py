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
import secrets
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from kb import extras
from kb.errors import GroundingError, PragmataError, where
from kb.physical import CONTACT_TOLERANCE

from .common import (COUNT, PATH, app, apply_assignments, check_output_path, echo, fail, handle_errors,
                     ontology_option, open_kb, progress, table_text)
from .plan_cmds import goal_option, open_scene, planner_option, robot_option, scene_argument, scene_goal
from .shared_kb import shared_world

if TYPE_CHECKING:  # the simulator is imported only when ``run`` runs (an instant CLI for the other commands)
    from ..run import RunResult

__all__ = ["run", "summary"]

def _write_json(path: Path, data: Any) -> None:
    """Write JSON atomically (temp file in the same folder, then rename).

    The file gets the permissions a saved world gets: an existing file's, else
    ``0o666`` less the umask (the temp file is created with that mode, so the
    kernel applies the umask; ``mkstemp`` would make it ``0o600``).
    """
    folder = path.parent if str(path.parent) else Path(".")
    tmp = str(folder / f".{path.name}.{secrets.token_hex(6)}.tmp")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    except OSError as e:
        raise PragmataError(f"cannot write the trace to {where(path)}: {e.strerror or e}") from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            json.dump(data, f, indent=2)
            f.write("\n")
        if path.exists():
            os.chmod(tmp, path.stat().st_mode & 0o7777)
        os.replace(tmp, path)
    except OSError as e:
        Path(tmp).unlink(missing_ok=True)
        raise PragmataError(f"cannot write the trace to {where(path)}: {e.strerror or e}") from None


def check_outputs(outputs: dict[str, Path | None]) -> None:
    """Check the output files before the run starts (20-80 s of work must not end in 'cannot write')."""
    given = {opt: p for opt, p in outputs.items() if p is not None}
    for opt, p in given.items():
        check_output_path(p, opt)
    paths = [p.resolve() for p in given.values()]
    if len(set(paths)) < len(paths):
        raise fail(f"{' and '.join(given)} name the same file; give each its own", 2)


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
@scene_argument
@goal_option
@robot_option
@click.option("--seed", type=COUNT, default=0, help="Seeds every sampler: the same scene, goal and seed give the same "
              "attempts.")
@planner_option
@click.option("--trace", type=PATH, help="Write the trace (every attempt) as JSON here.")
@click.option("--save-world", type=PATH, help="Save the world after the run: .trig or .nq keep every graph (world, "
              "failure facts, experience), .ttl the world graph only. Refused if another run changed the file "
              "meanwhile.")
@click.option("--save-on-failure", is_flag=True, help="Save the world (--save-world) after a failed run too: its "
              "failure facts and experience. Without it a failed run leaves the saved world as it was.")
@click.option("--max-replans", type=COUNT, default=3, help="How often to plan again after a geometric failure.")
@click.option("--no-execute", is_flag=True, help="Ground only; do not execute in the physics scene.")
@click.option("--no-filter-first", is_flag=True, help="Plan motions without checking the goal configurations "
              "(IK + collision) first.")
@click.option("--faults", type=float, default=0.0, help="Seeded execution faults: with this probability a grasp "
              "slips during transport, and an object is displaced before a step; execution is then monitored step "
              "by step and recovers.")
@click.option("--max-recoveries", type=COUNT, default=3, help="How often to recover from a deviation seen in "
              "execution.")
@click.option("--animate", type=PATH, help="Write the executed motion as a film (.gif or .mp4), the attempt being "
              "executed named on each frame.")
@click.option("--from-plan", type=PATH, help="Ground and execute this plan, written by another planner for the "
              "portable task ('pragmata plan --portable'; pragmata's own names are accepted too), instead of "
              "planning first; a geometric failure writes its fact and replans with --planner.")
@click.option("--set", "assignments", multiple=True, metavar="NAME=VALUE", help="A grounding or body setting, "
              "e.g. --set placement=packing or --set motion_budget=20000 (repeatable; it wins over the options "
              "above). An unknown name is refused with the list of settings.")
@ontology_option
def run(scene: Path, goal: str | None, robot: str | None, seed: int, planner: str, trace: Path | None,
        save_world: Path | None, save_on_failure: bool, max_replans: int, no_execute: bool, no_filter_first: bool,
        faults: float, max_recoveries: int, animate: Path | None, from_plan: Path | None, assignments: tuple[str, ...],
        ontology: tuple[Path, ...]) -> None:
    """Plan the goal, ground it in simulation with backtracking, replan on failure, execute; print the trace."""
    from ..pddl.planners import PLANNERS

    if planner not in PLANNERS:
        raise fail(f"unknown planner {planner!r}; valid planners: {', '.join(sorted(PLANNERS))}", 2)
    check_outputs({"--trace": trace, "--save-world": save_world, "--animate": animate})
    if animate is not None and animate.suffix.lower() not in (".gif", ".mp4"):
        raise fail(f"--animate {animate}: the file must end in .gif or .mp4", 2)
    if animate is not None:  # a film needs the 'films' extra: refused before the run, not after it
        extras.require("imageio", *(("imageio_ffmpeg",) if animate.suffix.lower() == ".mp4" else ()),
                       what=f"--animate {animate.name}")
    settings: dict[str, Any] = {"execute": not no_execute, "filter_first": not no_filter_first,
                                "faults": faults, "max_recoveries": max_recoveries}
    from ..run import run_task  # imports SAPIEN and mplib: only here

    apply_assignments(settings, assignments)
    from grounding.simstate import Settings

    try:
        Settings.from_dict(settings)  # every option and --set checked before any work: a usage error
    except GroundingError as e:
        raise fail(str(e), 2) from None
    with handle_errors():
        kb = open_kb(ontology)
        sc = open_scene(kb, scene, robot, contact_tolerance=settings.get("contact_tolerance", CONTACT_TOLERANCE),
                        seed=seed)
        if save_world is not None:  # its format now, and what it holds: a save refuses if another run changed it
            kb.world.expect_file(save_world)
        args = dict(seed=seed, planner=planner, max_replans=max_replans, settings=settings, scene=sc.name,
                    scene_file=scene, progress=progress(), plan_file=from_plan)
        shared = shared_world()
        if shared is not None:  # read, run, commit; re-read and re-plan if another robot committed first
            from ..shared import run_shared

            result = run_shared(shared, scene_goal(sc, goal), robot=robot, **args).result  # type: ignore[arg-type]
        else:
            result = run_task(kb, scene_goal(sc, goal), robot=robot, **args)  # type: ignore[arg-type]
        data = result.trace.to_json()
        if trace is not None:
            from grounding.trace import validate

            validate(data, source=str(trace))
            _write_json(trace, data)
        filmed = False
        if animate is not None and data["motion"]:
            from grounding.animate import animate as film

            film(kb, data, animate)
            filmed = True
        saved = save_world is not None and (result.success or save_on_failure)
        if saved:  # a failed run changes a saved world only when asked to
            kb.world.save(save_world)  # type: ignore[arg-type]
    echo(summary(result))
    if trace is not None:
        echo(f"trace written to {where(trace)}", err=True)
    if save_world is not None:
        echo(f"world written to {where(save_world)}" if saved else
             f"world not written to {where(save_world)}: the run failed, and a failed run leaves a saved world as "
             "it was (--save-on-failure keeps its failure facts)", err=True)
    if animate is not None:
        echo(f"animation written to {where(animate)}" if filmed else
                   f"no animation written to {where(animate)}: no plan was grounded, so there is no motion", err=True)
    if not result.success:
        raise fail(result.message or "the run failed")
