"""A sweep's progress on stderr: a drawn bar (tqdm) on a terminal, a line per finished run otherwise.

On a terminal the bar counts the runs done (failed ones included) of all, with
``N done, F failed, R remaining`` beside it; a failed run's line is written
above the bar. Anywhere else (a CI log, a file) each finished run is one line::

    [7/40] 7 done, 1 failed, 33 remaining: packed (pr2) seed 6: ok 41.2 s
"""

from __future__ import annotations

import sys
from typing import Any, TextIO

from .task import Outcome

__all__ = ["SweepProgress", "run_line"]


def run_line(outcome: Outcome, n: int, total: int, failed: int, remaining: int) -> str:
    """The line of one finished run: the counts, the run, how it ended and its wall time."""
    r = outcome.row
    what = "ok" if r.success else f"FAILED {r.why}"
    return (f"[{n}/{total}] {n} done, {failed} failed, {remaining} remaining: {r.problem} ({r.robot}) seed {r.seed}: "
            f"{what} {r.wall:.1f} s")


class SweepProgress:
    """The ``done`` callback of :func:`.engine.run_sweep` that shows progress on ``stream`` (default stderr).

    :param bar: draw a bar; default: whether ``stream`` is a terminal.
    """

    def __init__(self, total: int, *, stream: TextIO | None = None, bar: bool | None = None) -> None:
        self.total = total
        self.stream = stream if stream is not None else sys.stderr
        self.bar: Any = None
        if bar if bar is not None else self.stream.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, file=self.stream, unit="run", desc="sweep", dynamic_ncols=True,
                            postfix=self._counts(0, 0, total))

    @staticmethod
    def _counts(n: int, failed: int, remaining: int) -> str:
        return f"{n} done, {failed} failed, {remaining} remaining"

    def __call__(self, outcome: Outcome, n: int, failed: int, remaining: int) -> None:
        if self.bar is None:
            print(run_line(outcome, n, self.total, failed, remaining), file=self.stream, flush=True)
            return
        if not outcome.row.success:
            self.bar.write(run_line(outcome, n, self.total, failed, remaining), file=self.stream)
        self.bar.update(1)
        self.bar.set_postfix_str(self._counts(n, failed, remaining), refresh=True)

    def close(self) -> None:
        """Draw the bar's last state and leave the line (nothing to do without a bar)."""
        if self.bar is not None:
            self.bar.close()
