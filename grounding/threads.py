"""One BLAS thread while grounding: its matrices are small, and threads only wait for each other.

Grounding's linear algebra is on 6 × 6 and 7 × 7 matrices (the damped
least-squares steps of :meth:`grounding.sim.RobotModel.track`, thousands per
run). With OpenBLAS's default of one thread per core, each such call hands
work to the other threads and waits for them: on a loaded 2-core machine a
6 × 6 ``numpy.linalg.inv`` took about 3 ms instead of 20 µs, and a reach check
86 s instead of 26 s (docs/benchmarks.md). :func:`one_blas_thread` limits
every BLAS library the process has loaded to one thread for the duration of a
``with`` block, through threadpoolctl (which knows OpenBLAS, MKL and BLIS and
restores the previous limits on leaving), so it holds wherever the block
runs: the CLI, a sweep's Dask worker, a library caller of
:func:`reasoner.run.run_task`; a caller's own setting is back afterwards.
"""

from __future__ import annotations

from threadpoolctl import threadpool_limits

__all__ = ["one_blas_thread"]


def one_blas_thread() -> threadpool_limits:
    """A context manager: every loaded BLAS library at one thread inside, the previous limits after."""
    return threadpool_limits(limits=1, user_api="blas")
