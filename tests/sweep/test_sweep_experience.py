"""Experience across the runs of a sweep: a chain of two grounding-only pick-and-place runs (seeds 0, 1) on the
session's real Dask clusters. Run 2 starts with what run 1 learned (its trace names run 1's experience and it
needs fewer attempts than the same seed alone), and the outcome, traces and merged file are the same with one
and two workers."""

from __future__ import annotations

import pyoxigraph as ox
import pytest
from distributed import Client

from kb.namespaces import EXPERIENCE_GRAPH
from reasoner.sweep import Outcome, Problem, Sweep, run_sweep
from reasoner.sweep.results import merge_learned

from sweep_data import PNP, timeless

CHAIN = Sweep((Problem("pnp", PNP, {"execute": False}),), seeds=(0, 1), experience=True)


@pytest.fixture(scope="module")
def chained(one_worker: Client) -> list[Outcome]:
    return run_sweep(CHAIN.chains(), client=one_worker)


def _experience(learned: str | None) -> set[ox.Quad]:
    assert learned is not None
    return {q for q in ox.parse(learned.encode(), format=ox.RdfFormat.N_QUADS)
            if q.graph_name == ox.NamedNode(EXPERIENCE_GRAPH)}


def test_run_two_starts_with_what_run_one_learned(chained: list[Outcome], plain: list[Outcome]) -> None:
    first, second = chained
    (chain,) = CHAIN.chains()
    assert [s.prior_runs for s in chain] == [0, 1] and [o.row.prior_runs for o in chained] == [0, 1]
    assert first.row.success and second.row.success, [o.row.why for o in chained]
    assert timeless(first.trace) == timeless(plain[0].trace)  # a chain's first run starts from the scene alone
    assert _experience(first.learned) and _experience(first.learned) <= _experience(second.learned)
    ordered_by = [a["params"]["ordered_by"] for p in second.trace["plans"] for a in p["attempts"]  # type: ignore[index]
                  if "ordered_by" in a["params"]]
    assert ordered_by and all(f"_{chain[0].run_id}:" in why for why in ordered_by), ordered_by
    assert second.row.attempts < plain[1].row.attempts  # seed 1 alone tries more
    assert timeless(second.trace) != timeless(plain[1].trace)


def test_a_chain_is_the_same_with_one_and_two_workers(chained: list[Outcome], two_workers: Client) -> None:
    two = run_sweep(CHAIN.chains(), client=two_workers)
    assert [o.key for o in two] == [o.key for o in chained]
    for a, b in zip(chained, two):
        assert timeless(a.trace) == timeless(b.trace), a.key
    merged = [merge_learned(out, CHAIN.chains()) for out in (chained, two)]
    assert merged[0] and _experience(merged[0]) == _experience(chained[-1].learned)  # one chain: its last run's
    assert _stable(merged[0]) == _stable(merged[1])


def _stable(learned: str | None) -> list[str]:
    """The quads but a failure fact's ``pc:recordedAt`` (the wall clock when it was written: provenance)."""
    assert learned is not None
    return [line for line in learned.splitlines() if "recordedAt" not in line]
