"""Sweeps on a real Dask LocalCluster (127.0.0.1): traces independent of the number of workers, a killed
worker's run retried by the engine and recorded once, a run that raises recorded as a failed row.

Bounded: two grounding-only runs (``execute`` off) of the pick-and-place scene per sweep.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path

from distributed import Client  # the 'sweep' extra, which make test installs: no skip if missing

from reasoner.sweep import Outcome, Problem, RunSpec, Sweep, run_sweep
from reasoner.sweep.engine import local_cluster

from sweep_data import PNP, SWEEP, timeless

#: polls of a file the test waits for (50 ms apart); a bound, never a verdict
POLLS = 6000


def test_traces_are_the_same_with_one_and_two_workers(plain: list[Outcome], two_workers: Client) -> None:
    one_worker = plain
    finished: list[str] = []
    two = run_sweep(list(SWEEP.runs()), client=two_workers, done=lambda o, n, f, r: finished.append(o.key))
    assert [o.key for o in two] == [o.key for o in one_worker] == [s.key for s in SWEEP.runs()]  # the runs' order
    assert sorted(finished) == sorted(o.key for o in two)  # each reported once, in whatever order they finished
    assert all(o.row.success for o in one_worker), [o.row.why for o in one_worker]
    for a, b in zip(one_worker, two):
        assert timeless(a.trace) == timeless(b.trace), a.key
    assert timeless(two[0].trace) != timeless(two[1].trace)  # the seed matters: the comparison can fail


def _wait_for(path: Path) -> list[int]:
    for _ in range(POLLS):
        if path.exists() and path.read_text().endswith("\n"):
            return [int(x) for x in path.read_text().split()]
        time.sleep(0.05)
    raise AssertionError(f"{path} did not appear")


def test_a_killed_worker_is_retried_and_its_run_recorded_once(plain: list[Outcome], two_workers: Client,
                                                              tmp_path: Path) -> None:
    one_worker = plain
    hold = str(tmp_path / "hold")
    runs = list(SWEEP.runs())
    runs[0] = RunSpec(**{**runs[0].__dict__, "hold": hold})
    reported: list[str] = []
    result: list[list[Outcome]] = []
    sweeper = threading.Thread(target=lambda: result.append(
        run_sweep(runs, client=two_workers, done=lambda o, n, f, r: reported.append(o.key))))
    sweeper.start()
    first = _wait_for(Path(hold + ".started"))
    pids = two_workers.run(os.getpid)  # the worker processes, through the engine
    assert first[0] in pids.values()
    os.kill(first[0], signal.SIGKILL)  # mid-run: it waits for the release
    Path(hold + ".release").write_text("go")
    sweeper.join()
    started = Path(hold + ".started").read_text().split()
    assert len(started) == 2 and started[0] != started[1]  # run again, by another worker process
    (out,) = result
    assert sorted(reported) == sorted(s.key for s in runs)  # no run lost, none counted twice
    assert [o.key for o in out] == [o.key for o in one_worker]
    for a, b in zip(one_worker, out):
        assert b.row.success and timeless(a.trace) == timeless(b.trace), b.key


def test_a_run_that_raises_is_a_failed_row_not_a_failed_sweep(two_workers: Client) -> None:
    bad = Sweep((Problem("pnp", PNP, {"execute": False}),),
                robots=("no_such_robot",), seeds=(0,))
    (out,) = run_sweep(list(bad.runs()), client=two_workers)
    assert not out.row.success and out.row.ending == "error" and out.trace is None
    assert out.row.error_kind and "no_such_robot" in out.row.error


def test_a_run_whose_worker_dies_past_the_allowed_failures_is_a_failed_row(tmp_path: Path) -> None:
    """Also in a chain (a sweep with experience): the engine gave up on run 1, so run 2, which needs its outcome,
    never starts and is a failed row with the same error."""
    import dask

    hold = str(tmp_path / "hold")
    first, second = Sweep(SWEEP.problems, seeds=SWEEP.seeds, experience=True).chains()[0]
    chain = (RunSpec(**{**first.__dict__, "hold": hold}), second)
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}), local_cluster(1) as cluster, \
            Client(cluster) as client:
        result: list[list[Outcome]] = []
        sweeper = threading.Thread(target=lambda: result.append(run_sweep([chain], client=client)))
        sweeper.start()
        (pid,) = _wait_for(Path(hold + ".started"))
        assert pid in client.run(os.getpid).values()
        os.kill(pid, signal.SIGKILL)  # the run is killed before it loads anything: no retry allowed
        sweeper.join()
    assert [o.key for o in result[0]] == [s.key for s in chain]
    for out in result[0]:
        assert not out.row.success and out.row.ending == "error", out.key
        assert out.row.error_kind == "KilledWorker" and out.trace is None and out.learned is None, out.key
