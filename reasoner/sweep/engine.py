"""Run a sweep's tasks on Dask distributed: a local cluster of worker processes, or a running scheduler.

The engine schedules, retries and reports; nothing here queues or pools work.
Each :class:`~.grid.RunSpec` is one task (:func:`.task.run_one`) under its own
key (the run's, and one of this sweep's), submitted with ``retries`` (a task that raises is run again; a run's own
failures are rows, so this covers what escapes them). A worker process that
dies mid-run (killed, out of memory) is the scheduler's business: it runs the
task again on another worker, up to Dask's ``distributed.scheduler.allowed-failures``
times (3 by default), after which the run is a failed row with ``error_kind``
``KilledWorker``. Every run gives exactly one row, whichever worker ran it and
however often.

A chain of runs (a sweep with experience, :meth:`.grid.Sweep.chains`) is a
chain of futures: run k is submitted with run k-1's future as its argument,
so the scheduler starts it only when run k-1 is done and hands it run k-1's
outcome (wherever that is held; a lost one is computed again). The engine
orders the chain; runs of different chains run side by side. A run the engine
gives up on ends its chain: the runs after it are failed rows with the same
error.

Why Dask and not Ray: docs/sweeps.md (measured on this machine kind).
"""

from __future__ import annotations

import contextlib
from typing import Any, Callable, Iterator, Sequence

from .grid import RunSpec, SweepError
from .task import Outcome, error_row, run_one

__all__ = ["Done", "local_cluster", "run_sweep"]

#: called after every finished run: (outcome, runs done, runs failed, runs remaining)
Done = Callable[[Outcome, int, int, int], None]


def local_cluster(workers: int) -> Any:
    """A Dask LocalCluster on 127.0.0.1: ``workers`` processes of one thread each, every port free and local."""
    from distributed import LocalCluster

    import logging

    return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                        dashboard_address="127.0.0.1:0", worker_dashboard_address="127.0.0.1:0",
                        silence_logs=logging.ERROR)  # their HTTP endpoints on free ports of 127.0.0.1 only


@contextlib.contextmanager
def _client(workers: int, scheduler: str | None) -> Iterator[Any]:
    from distributed import Client

    if scheduler is not None:
        with Client(scheduler) as client:
            yield client
        return
    with local_cluster(workers) as cluster, Client(cluster) as client:
        yield client


def run_sweep(runs: Sequence[RunSpec] | Sequence[Sequence[RunSpec]], *, workers: int = 1, scheduler: str | None = None,
              retries: int = 1, client: Any = None, done: Done | None = None) -> list[Outcome]:
    """Run every spec as a task; the outcomes in the order of ``runs`` (whatever order they finish in).

    :param runs: the specs, or chains of them (:meth:`.grid.Sweep.chains`): each run of a chain after the
        first starts when the run before it is done, with its outcome.
    :param workers: worker processes of the local cluster (ignored with ``scheduler`` or ``client``).
    :param scheduler: the address of a running Dask scheduler (``tcp://host:8786``) instead of a local cluster.
    :param client: a connected ``distributed.Client`` to use (tests), instead of either.
    :raises SweepError: for two runs with the same key (the same problem, robot, seed and settings).
    """
    chains = [tuple(c) if not isinstance(c, RunSpec) else (c,) for c in runs]
    keys = [s.key for c in chains for s in c]
    if len(set(keys)) != len(keys):
        dup = sorted({k for k in keys if keys.count(k) > 1})
        raise SweepError(f"runs given twice: {', '.join(dup)}")
    if workers < 1:
        raise SweepError(f"--workers must be >= 1, not {workers}")
    if client is not None:
        return _run(client, chains, retries, done)
    with _client(workers, scheduler) as c:
        return _run(c, chains, retries, done)


def _run(client: Any, chains: Sequence[tuple[RunSpec, ...]], retries: int, done: Done | None) -> list[Outcome]:
    from distributed import as_completed

    import uuid

    runs = [s for c in chains for s in c]
    # the engine's key of a task: the run's key and this sweep's, so that two sweeps on one scheduler (or one
    # client) never share a task; a run's outcome does not depend on it
    sweep = uuid.uuid4().hex[:8]
    specs = {f"{s.key}-{sweep}": s for s in runs}
    futures = []
    for chain in chains:
        before = None
        for s in chain:  # a run of a chain gets the future of the run before it: the engine waits for it
            before = client.submit(run_one, s, before, key=f"{s.key}-{sweep}", retries=retries, pure=False)
            futures.append(before)
    out: dict[str, Outcome] = {}
    failed = 0
    for fut in as_completed(futures):
        spec = specs[fut.key]
        if fut.status == "finished":
            outcome = fut.result()
        else:  # the engine gave up on it (a worker died too often, or the task raised every retry)
            outcome = Outcome(spec.key, error_row(spec, fut.exception()), None)
        if spec.key in out:  # pragma: no cover - the engine reports each key once
            raise SweepError(f"run {spec.key} reported twice")
        out[spec.key] = outcome
        failed += not outcome.row.success
        if done is not None:
            done(outcome, len(out), failed, len(runs) - len(out))
    return [out[s.key] for s in runs]

