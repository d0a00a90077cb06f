"""CLI command ``sweep``: problems × robots × seeds × settings as tasks on Dask distributed (:mod:`reasoner.sweep`)."""

from __future__ import annotations

from pathlib import Path
import click

from kb import extras

from .common import COUNT, PATH, app, apply_assignments, echo, fail, handle_errors

__all__ = ["sweep"]


@app.command()
@click.argument("sweep_file", type=PATH, required=False)
@click.option("--scene", "-s", "scenes", type=PATH, multiple=True, help="A scene file to run (repeatable); its "
              "label in the table is its file name without .yaml.")
@click.option("--robot", "-r", "robots", multiple=True, help="A robot to run each scene with (repeatable; default: "
              "each scene's own).")
@click.option("--seeds", help="Seeds of every problem and robot: 0-4, 1,5,9 or 3 (0 .. 2) [default: the file's, or 0].")
@click.option("--set", "assignments", multiple=True, metavar="NAME=VALUE", help="A grounding or body setting for "
              "every run (repeatable), as 'pragmata run --set'.")
@click.option("--no-execute", is_flag=True, help="Ground only; do not execute in the physics scene.")
@click.option("--max-replans", type=COUNT, help="Replans per run [default: the file's, or 3].")
@click.option("--planner", "-p", help="The planner of every run [default: the file's, or pyperplan].")
@click.option("--workers", "-w", type=click.IntRange(min=1), default=2, show_default=True,
              help="Worker processes of the local Dask cluster.")
@click.option("--scheduler", metavar="ADDRESS", help="A running Dask scheduler (tcp://host:8786) instead of a "
              "local cluster, e.g. one dask-jobqueue started on SLURM (docs/sweeps.md).")
@click.option("--retries", type=COUNT, default=1, show_default=True, help="How often the engine runs a task "
              "again that raised (a worker that died is retried by the scheduler).")
@click.option("--experience/--no-experience", default=None, help="Every run learns from the runs before it: the "
              "runs of one problem, robot and settings form a chain in seed order, each starting from the scene with "
              "the failure facts and experience the run before it ended with; learned.nq merges what every chain "
              "learned [default: the file's 'experience', or off].")
@click.option("--experience-from", type=PATH, help="A saved world, e.g. an earlier sweep's learned.nq: the first run "
              "of every chain (without --experience: every run) starts with its failure facts and experience "
              "[default: the file's 'experience_from'].")
@click.option("--out", "-o", type=PATH, default=Path("sweep"), show_default=True, help="Folder for results.csv, "
              "results.parquet, summary.md, traces/ and the plots.")
def sweep(sweep_file: Path | None, scenes: tuple[Path, ...], robots: tuple[str, ...], seeds: str | None,
          assignments: tuple[str, ...], no_execute: bool, max_replans: int | None, planner: str | None, workers: int,
          scheduler: str | None, retries: int, experience: bool | None, experience_from: Path | None,
          out: Path) -> None:
    """Run scenes x robots x seeds x settings on Dask (a local cluster, or --scheduler); write the table and traces.

    SWEEP_FILE is a YAML file (problems or scenes, robots, seeds, settings, run); the options add to it or
    replace its robots, seeds and settings. A run that fails or raises is a failed row, not a failed sweep;
    the exit code is 0 when every run was recorded.
    """
    extras.require("distributed", "tqdm", what="pragmata sweep")
    from ..sweep import Problem, Sweep, SweepError, parse_seeds, run_sweep, summary_table, sweep_from_yaml
    from ..sweep.progress import SweepProgress
    from ..sweep.results import write_results
    from .common import progress

    settings = apply_assignments({"execute": False} if no_execute else {}, assignments)
    with handle_errors():
        base = sweep_from_yaml(sweep_file) if sweep_file is not None else None
        if base is None and not scenes:
            raise fail("give a sweep file or at least one --scene", 2)
        problems = (base.problems if base else ()) + tuple(Problem(p.stem, str(p.absolute())) for p in scenes)
        for p in problems:
            if not Path(p.scene).is_file():
                raise SweepError(f"scene file {p.scene} not found")
        variants = tuple({**v, **settings} for v in base.variants) if base else (settings,)
        spec = Sweep(problems, tuple(robots) or (base.robots if base else (None,)),
                     parse_seeds(seeds) if seeds is not None else (base.seeds if base else (0,)), variants,
                     max_replans=max_replans if max_replans is not None else (base.max_replans if base else 3),
                     planner=planner or (base.planner if base else "pyperplan"),
                     experience=experience if experience is not None else bool(base and base.experience),
                     experience_from=str(experience_from.absolute()) if experience_from is not None
                     else (base.experience_from if base else None))
        if spec.experience_from is not None:
            if not Path(spec.experience_from).is_file():
                raise SweepError(f"experience file {spec.experience_from} not found")
            from kb import load_kb

            # read as every run will (a saved world, its errors at file:line) before any cluster starts
            load_kb(use_env=False).world.load(spec.experience_from)
        chains = spec.chains()
        shown = SweepProgress(sum(len(c) for c in chains)) if progress() is not None else None
        try:
            outcomes = run_sweep(chains, workers=workers, scheduler=scheduler, retries=retries, done=shown)
        finally:
            if shown is not None:
                shown.close()
        written = write_results(outcomes, out, chains)
        rows = [o.row for o in outcomes]
        from ..sweep.plots import write_pages

        pages, why = write_pages(rows, out)
        written += pages
        if why:
            echo(f"no plots: {why}", err=True)
        if out / "results.parquet" not in written:
            echo("no results.parquet: it needs pyarrow (pip install 'pragmata[sweep]')", err=True)
    echo(summary_table(rows))
    echo(f"{len(outcomes)} runs, {sum(not o.row.success for o in outcomes)} failed; written to {out}/ "
         f"({', '.join(p.name for p in written if p.parent == out)}, traces/)", err=True)
