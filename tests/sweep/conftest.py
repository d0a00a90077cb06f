"""The sweep tests' Dask clusters and the plain two-run sweep (:mod:`sweep_data`), shared by the engine and
experience tests.

Each cluster is started once per test session (a real LocalCluster on 127.0.0.1); the plain sweep (two
grounding-only runs of the pick-and-place scene, seeds 0 and 1) runs once, on one worker.
"""

from __future__ import annotations

from typing import Iterator

import pytest

from distributed import Client  # the 'sweep' extra, which make test installs: no skip if missing

from reasoner.sweep import Outcome, run_sweep
from reasoner.sweep.engine import local_cluster
from sweep_data import SWEEP


@pytest.fixture(scope="session")
def one_worker() -> Iterator[Client]:
    """A client of a one-worker local cluster."""
    with local_cluster(1) as cluster, Client(cluster) as client:
        yield client


@pytest.fixture(scope="session")
def two_workers() -> Iterator[Client]:
    """A client of a two-worker local cluster."""
    with local_cluster(2) as cluster, Client(cluster) as client:
        yield client


@pytest.fixture(scope="session")
def plain(one_worker: Client) -> list[Outcome]:
    """The outcomes of :data:`SWEEP` on one worker."""
    return run_sweep(list(SWEEP.runs()), client=one_worker)
