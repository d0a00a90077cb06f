"""A sweep's results: the table of rows as CSV (and Parquet with pyarrow), per-run traces, a summary per problem and robot.

The summary has the TAMP benchmark's columns (``bench/tamp_bench.py``):
success rate, wall median and max, the medians of the parts of a run's time
(planning, IK, collision checks, arm motion, a mobile base's placement and
motion, execution), of attempts, backtracks, replans, failure and obstacle
facts and base moves, and the plan lengths of the successful runs.

With experience, ``learned.nq`` merges what every chain learned: the failure
and experience graphs of each chain's last run (which started from those of
the runs before it), as one set of quads, sorted: the same file whatever the
number of workers and the order the chains finished in (node names come from
the runs' keys; only the facts' ``pc:recordedAt`` times differ). It loads into
a world like a saved one (:meth:`kb.World.load`).
"""

from __future__ import annotations

import csv
import io
import json
import statistics
from pathlib import Path
from typing import Iterable, Sequence

from .grid import RunSpec
from .task import COLUMNS, Outcome, Row, row_dict

__all__ = ["PARTS", "SUMMARY_HEAD", "csv_text", "groups", "merge_learned", "summary_rows", "summary_table",
           "write_results"]

#: the parts of a run's time, as the rows name them (``motion``: the arms'; a mobile base's placement and motion
#: are 0 for a robot that stands still; base placement's collision checks are also in ``collision``)
PARTS = ("planning", "ik", "collision", "motion", "base_placement", "base_motion", "execution")
SUMMARY_HEAD = ("problem", "robot", "success", "wall median", "wall max", "planning", "ik", "collision",
                "arm motion", "base placement", "base motion", "execution", "attempts", "backtracks",
                "replans", "unreachable facts", "obstacle facts", "base moves", "plan length")


def _median(values: Iterable[float]) -> float:
    values = list(values)
    return statistics.median(values) if values else 0.0


def groups(rows: Sequence[Row]) -> dict[tuple[str, str], list[Row]]:
    """Rows by (problem, robot), in the order they first appear."""
    out: dict[tuple[str, str], list[Row]] = {}
    for r in rows:
        out.setdefault((r.problem, r.robot), []).append(r)
    return out


def summary_rows(rows: Sequence[Row]) -> list[list[str]]:
    """One line per problem and robot, the cells of :data:`SUMMARY_HEAD`."""
    out = []
    for (problem, robot), rs in groups(rows).items():
        lengths = sorted({r.plan_length for r in rs if r.success})
        out.append([problem, robot, f"{sum(r.success for r in rs)}/{len(rs)}", f"{_median(r.wall for r in rs):.1f}",
                    f"{max(r.wall for r in rs):.1f}",
                    *(f"{_median(getattr(r, k) for r in rs):.2f}" for k in PARTS),
                    *(f"{_median(float(getattr(r, k)) for r in rs):g}"
                      for k in ("attempts", "backtracks", "replans", "unreachable", "obstacles", "base_moves")),
                    ("-".join(str(n) for n in sorted({lengths[0], lengths[-1]})) if lengths else "-")])
    return out


def summary_table(rows: Sequence[Row]) -> str:
    """The summary as a Markdown table."""
    lines = ["| " + " | ".join(SUMMARY_HEAD) + " |", "|" + "---|" * len(SUMMARY_HEAD)]
    lines += ["| " + " | ".join(cells) + " |" for cells in summary_rows(rows)]
    return "\n".join(lines)


def csv_text(rows: Sequence[Row]) -> str:
    """Every row as CSV, with a header of :data:`~.task.COLUMNS`."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow(row_dict(r))
    return buf.getvalue()


def _write(path: Path, text: str) -> None:
    """Write through a temporary file beside ``path``, so that a failure never leaves half a file."""
    tmp = path.with_name(path.name + ".part")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)


def write_parquet(rows: Sequence[Row], path: Path) -> bool:
    """The rows as Parquet if pyarrow is installed; whether it was written."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ModuleNotFoundError:
        return False
    table = pa.Table.from_pylist([row_dict(r) for r in rows])
    tmp = path.with_name(path.name + ".part")
    pq.write_table(table, tmp)
    tmp.replace(path)
    return True


def merge_learned(outcomes: Sequence[Outcome], chains: Sequence[Sequence[RunSpec]]) -> str | None:
    """What the chains learned, merged (see the module docstring) as N-Quads; ``None`` without chains.

    Each chain gives the graphs of its last run that has them (a run the engine gave up on has none).
    """
    import pyoxigraph as ox

    by_key = {o.key: o for o in outcomes}
    texts: list[str] = []
    for chain in chains:
        found = [t for s in chain if s.key in by_key and (t := by_key[s.key].learned) is not None]
        texts += found[-1:]
    if not texts:
        return None
    quads = {q for t in texts for q in ox.parse(t.encode(), format=ox.RdfFormat.N_QUADS)}
    return (ox.serialize(sorted(quads, key=str), format=ox.RdfFormat.N_QUADS) or b"").decode()


def write_results(outcomes: Sequence[Outcome], folder: Path,
                  chains: Sequence[Sequence[RunSpec]] = ()) -> list[Path]:
    """``results.csv`` (and ``results.parquet``), ``summary.md``, ``traces/KEY.json`` and, for a sweep with
    experience (``chains`` given), ``learned.nq`` in ``folder``; the files."""
    folder.mkdir(parents=True, exist_ok=True)
    rows = [o.row for o in outcomes]
    written = [folder / "results.csv", folder / "summary.md"]
    _write(written[0], csv_text(rows))
    _write(written[1], summary_table(rows) + "\n")
    if write_parquet(rows, folder / "results.parquet"):
        written.append(folder / "results.parquet")
    else:  # never leave an earlier sweep's table beside this one's
        (folder / "results.parquet").unlink(missing_ok=True)
    learned = merge_learned(outcomes, chains)
    if learned is not None:
        written.append(folder / "learned.nq")
        _write(written[-1], learned)
    else:  # never leave an earlier sweep's learning beside this one's
        (folder / "learned.nq").unlink(missing_ok=True)
    traces = folder / "traces"
    traces.mkdir(exist_ok=True)
    for o in outcomes:
        if o.trace is not None:
            p = traces / f"{o.key}.json"
            _write(p, json.dumps(o.trace, indent=2))
            written.append(p)
    return written
