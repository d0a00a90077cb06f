"""Benchmark sweeps on Dask distributed: problems × robots × seeds × settings as tasks (docs/sweeps.md).

:class:`Sweep` says what to run (:func:`sweep_from_yaml` reads it from a
file), :func:`run_sweep` runs it on a local cluster or a scheduler (with
experience, its chains: :meth:`Sweep.chains`), and :func:`write_results`
writes the table, the traces, the summary and what the chains learned
(:func:`merge_learned`).
"""

from .engine import run_sweep as run_sweep
from .grid import Problem as Problem
from .grid import RunSpec as RunSpec
from .grid import Sweep as Sweep
from .grid import SweepError as SweepError
from .grid import parse_seeds as parse_seeds
from .grid import sweep_from_yaml as sweep_from_yaml
from .results import merge_learned as merge_learned
from .results import summary_table as summary_table
from .results import write_results as write_results
from .task import COLUMNS as COLUMNS
from .task import Outcome as Outcome
from .task import Row as Row
from .task import run_one as run_one
