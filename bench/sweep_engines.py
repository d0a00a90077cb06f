"""Measure the two candidate engines for ``pragmata sweep`` (docs/sweeps.md) on this machine.

Per engine, with 2 local worker processes: the start-up time of the local
cluster, the per-task overhead (median round trip of ``N`` empty tasks
submitted one after another, and the time for ``N`` empty tasks submitted at
once; for Dask also a chain of ``N`` tasks each given the future of the one
before, handing on 100 kB as a sweep with experience does), and the resident memory of each worker process (idle, after the
empty tasks). Run: ``python bench/sweep_engines.py [dask|ray] [--tasks 200]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import psutil


def noop(x: int) -> int:
    """An empty task."""
    return x


def link(before: str, i: int) -> str:
    """A task of a chain: hands on what the task before it returned."""
    return before


def rss_mb(pids: list[int]) -> list[float]:
    """Resident memory of the processes, MB."""
    return [psutil.Process(p).memory_info().rss / 2**20 for p in pids]


def dask(n: int) -> dict[str, object]:
    from distributed import Client, LocalCluster

    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address="127.0.0.1:0", worker_dashboard_address="127.0.0.1:0")
    client = Client(cluster)
    start = time.perf_counter() - t0
    trips = []
    for i in range(n):
        t = time.perf_counter()
        client.submit(noop, i, pure=False).result()
        trips.append(time.perf_counter() - t)
    t = time.perf_counter()
    client.gather(client.map(noop, range(n), pure=False))
    batch = time.perf_counter() - t
    t = time.perf_counter()
    fut = client.submit(noop, "x" * 100_000, pure=False)
    for i in range(n):  # each task starts when the one before is done, with its result
        fut = client.submit(link, fut, i, pure=False)
    fut.result()
    chain = time.perf_counter() - t
    pids = list(client.run(lambda: __import__("os").getpid()).values())
    mem = rss_mb(pids)
    client.close()
    cluster.close()
    return {"start": start, "trip_median_ms": 1000 * statistics.median(trips), "batch_per_task_ms": 1000 * batch / n,
            "chain_per_task_ms": 1000 * chain / n, "worker_rss_mb": mem}


def ray(n: int) -> dict[str, object]:
    import ray as r

    t0 = time.perf_counter()
    r.init(num_cpus=2, include_dashboard=False, logging_level="ERROR")
    f = r.remote(noop)
    r.get(f.remote(0))  # the first task starts a worker
    start = time.perf_counter() - t0
    trips = []
    for i in range(n):
        t = time.perf_counter()
        r.get(f.remote(i))
        trips.append(time.perf_counter() - t)
    t = time.perf_counter()
    r.get([f.remote(i) for i in range(n)])
    batch = time.perf_counter() - t
    pids = sorted({p.pid for p in psutil.process_iter(["cmdline"])
                   if any("default_worker.py" in c for c in (p.info["cmdline"] or []))})
    mem = rss_mb(pids)
    others = [p for p in psutil.process_iter(["cmdline", "memory_info"])
              if any(k in " ".join(p.info["cmdline"] or []) for k in ("gcs_server", "raylet", "ray/dashboard",
                                                                       "log_monitor", "monitor.py"))]
    daemons = sum(p.info["memory_info"].rss for p in others) / 2**20
    r.shutdown()
    return {"start": start, "trip_median_ms": 1000 * statistics.median(trips), "batch_per_task_ms": 1000 * batch / n,
            "worker_rss_mb": mem, "daemons_rss_mb": daemons}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("engine", choices=("dask", "ray"))
    ap.add_argument("--tasks", type=int, default=200)
    a = ap.parse_args()
    print(a.engine, {"dask": dask, "ray": ray}[a.engine](a.tasks))
