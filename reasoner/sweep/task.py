"""One run of a sweep, as a task in a worker process: a fresh kb, the scene, :func:`reasoner.run.run_task`.

What ``pragmata run SCENE --robot R --seed S --set ...`` does (without a
shared world), returned as a small :class:`Row` of the benchmark's columns and
the trace JSON. A run that raises is a failed row with the error's kind and
message, never an exception out of the task: the sweep goes on.

A run of a chain (:attr:`RunSpec.learn`) starts from the scene with the
failure and experience graphs the run before it ended with
(:attr:`Outcome.learned`, N-Quads; the failure facts' status is then decided
again for this scene, :meth:`kb.World.refresh_failures`), and returns its own
graphs after the run, successful or not: the failure facts a failed run wrote
are what it learned. A run that raises learned nothing and hands on what it
was given. The first run of a chain (and, without experience, every run)
may start from a saved world instead (:attr:`RunSpec.start`, an earlier
sweep's ``learned.nq``), loaded as :meth:`kb.World.load` loads one.
"""

from __future__ import annotations

import json
import logging
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from .grid import RunSpec

__all__ = ["COLUMNS", "Outcome", "Row", "error_row", "learned_quads", "run_one"]

#: polls of a :attr:`RunSpec.hold` file before the run gives up waiting (50 ms apart)
HOLD_POLLS = 6000


@dataclass(frozen=True)
class Row:
    """One run's line of the results table (times in seconds; ``wall`` is the run alone, without loading)."""

    problem: str
    scene: str
    robot: str
    seed: int
    settings: str  # JSON, keys sorted
    prior_runs: int  # the runs of its chain before it, whose learning it started with (0 without experience)
    success: bool
    ending: str
    plan_length: int
    attempts: int
    backtracks: int
    replans: int
    unreachable: int
    obstacles: int
    wall: float
    planning: float
    ik: float
    collision: float
    motion: float  # the arms' motion plans
    grounding: float  # ik + collision + motion
    #: a mobile base's parts (0 for a robot that stands still): sampling base poses and checking the robot there,
    #: those checks included (they are also in ``collision``); planning its drives
    base_placement: float
    base_motion: float
    base_moves: int  # the drives of the executed motion
    execution: float
    total: float
    why: str
    error_kind: str
    error: str


#: the table's columns, in order
COLUMNS = tuple(Row.__dataclass_fields__)


@dataclass(frozen=True)
class Outcome:
    """What a task returns: its row, the run's trace JSON (``None`` if the run raised) and, in a chain, the
    failure and experience graphs after it as sorted N-Quads (``None`` outside a chain)."""

    key: str
    row: Row
    trace: dict[str, Any] | None
    learned: str | None = None


def _why(res: Any) -> str:
    failure = res.trace.plans[-1].failure if res.trace.plans else None
    detail = str(failure["reason"]) if failure and failure.get("reason") else (res.message.splitlines() or [""])[0]
    return f"{res.ending}: {detail}"[:200]


def _hold(path: str) -> None:
    import os

    with open(path + ".started", "a", encoding="utf-8") as f:  # one line per start: this worker process's pid
        f.write(f"{os.getpid()}\n")
    release = Path(path + ".release")
    for _ in range(HOLD_POLLS):
        if release.exists():
            return
        time.sleep(0.05)
    raise RuntimeError(f"{path}.release did not appear after {HOLD_POLLS} polls")


def error_row(spec: RunSpec, error: BaseException) -> Row:
    """The failed row of a run that raised ``error`` (or that the engine gave up on): its kind and message."""
    return Row(problem=spec.label, scene=spec.scene, robot=spec.robot or "", seed=spec.seed,
               settings=json.dumps(dict(spec.settings), sort_keys=True), prior_runs=spec.prior_runs, success=False, ending="error",
               plan_length=0, attempts=0, backtracks=0, replans=0, unreachable=0, obstacles=0, wall=0.0,
               planning=0.0, ik=0.0, collision=0.0, motion=0.0, grounding=0.0, base_placement=0.0,
               base_motion=0.0, base_moves=0, execution=0.0, total=0.0,
               why=f"error: {error}"[:200], error_kind=str(getattr(error, "kind", "") or type(error).__name__),
               error=str(error))


def learned_quads(kb: Any) -> str:
    """``kb``'s failure and experience graphs as N-Quads, one quad a line, sorted, with the saved-world format
    statement (``learned.nq`` loads as a saved world)."""
    import pyoxigraph as ox

    from kb.namespaces import EXPERIENCE_GRAPH, FAILURES_GRAPH
    from kb.worldfile import format_quad

    quads = sorted((*(q for g in (FAILURES_GRAPH, EXPERIENCE_GRAPH)
                      for q in kb.store.quads(None, None, None, ox.NamedNode(g))), format_quad()), key=str)
    return (ox.serialize(quads, format=ox.RdfFormat.N_QUADS) or b"").decode()


def _start_from(kb: Any, learned: str) -> None:
    """Add the failure and experience graphs of the run before (N-Quads) and decide the facts' status here."""
    import pyoxigraph as ox

    from kb.worldfile import without_format

    kb.store.add(without_format(list(ox.parse(learned.encode(), format=ox.RdfFormat.N_QUADS)), "the run before"))
    kb.world.refresh_failures()


def run_one(spec: RunSpec, before: Outcome | None = None) -> Outcome:
    """Run ``spec`` in this process; never raises for a failing run (see the module docstring).

    :param before: the outcome of the run before it in its chain (Dask hands it over once that run is done).
    """
    settings = json.dumps(dict(spec.settings), sort_keys=True)
    base: dict[str, Any] = dict(problem=spec.label, scene=spec.scene, robot=spec.robot or "", seed=spec.seed,
                                settings=settings, prior_runs=spec.prior_runs)
    given = before.learned if before is not None else None
    handed = (given or "") if spec.learn else None
    try:
        if spec.hold:
            _hold(spec.hold)
        logging.disable(logging.WARNING)
        from kb import load_kb, load_scene
        from reasoner.run import run_task

        kb = load_kb(use_env=False)
        sc = load_scene(kb, Path(spec.scene), robot=spec.robot, seed=spec.seed)
        if given:
            _start_from(kb, given)
        elif spec.start:
            kb.world.load(spec.start)
        t0 = time.perf_counter()
        res = run_task(kb, sc.goal or "", robot=spec.robot, seed=spec.seed, planner=spec.planner,
                       max_replans=spec.max_replans, settings=dict(spec.settings), scene=sc.name, progress=None,
                       run_id=spec.run_id, scene_file=spec.scene)
        wall = time.perf_counter() - t0
    except Exception as e:  # a run that raises is a failed row, with the error as data
        return Outcome(spec.key, error_row(spec, e), None, handed)
    data = res.trace.to_json()
    t = data["times"]
    kinds = [f[0] for f in res.failures]
    stats = res.stats
    placement = sum(w.seconds for w in stats.work if w.kind == "base_placement") if stats is not None else 0.0
    driving = float(stats.seconds.get("base_motion", 0.0)) if stats is not None else 0.0
    drives = sum(1 for s in (data.get("motion") or {}).get("segments", ()) if s.get("op") == "move_base")
    row = Row(**{**base, "robot": data["robot"]}, success=res.success, ending=res.ending, plan_length=len(res.steps),
              attempts=len(res.trace.attempts), backtracks=res.trace.backtracks, replans=res.trace.replans,
              unreachable=kinds.count("unreachable"), obstacles=kinds.count("obstructs"), wall=round(wall, 6),
              planning=t["planning"], ik=t["ik"], collision=t["collision"], motion=t["motion"],
              grounding=round(t["ik"] + t["collision"] + t["motion"], 6), base_placement=round(placement, 6),
              base_motion=round(driving, 6), base_moves=drives, execution=t["execution"], total=t["total"],
              why="" if res.success else _why(res), error_kind="", error="")
    return Outcome(spec.key, row, data, learned_quads(kb) if spec.learn else None)


def row_dict(row: Row) -> dict[str, Any]:
    """The row as a dict in :data:`COLUMNS` order."""
    return asdict(row)
