"""A sweep's progress: a line per finished run where stderr is no terminal (CI logs), a drawn bar with the
counts on a terminal; the counts as the engine's callback gives them (runs done, failed, remaining)."""

from __future__ import annotations

import io
from dataclasses import replace

from reasoner.sweep import RunSpec
from reasoner.sweep.progress import SweepProgress
from reasoner.sweep.task import Outcome, error_row

SPECS = [RunSpec("packed", "packed.yaml", "pr2", seed, {}) for seed in range(3)]


def outcomes() -> list[Outcome]:
    """Three finished runs: seeds 0 and 2 solved, seed 1 raised."""
    ok = [replace(error_row(s, RuntimeError("-")), success=True, ending="solved", why="", error_kind="", error="",
                  wall=2.5) for s in SPECS]
    return [Outcome(SPECS[0].key, ok[0], None), Outcome(SPECS[1].key, error_row(SPECS[1], ValueError("bad scene")),
                                                        None), Outcome(SPECS[2].key, ok[2], None)]


def feed(shown: SweepProgress) -> None:
    failed = 0
    for n, o in enumerate(outcomes(), start=1):
        failed += not o.row.success
        shown(o, n, failed, 3 - n)
    shown.close()


def test_a_line_per_run_when_the_stream_is_no_terminal() -> None:
    stream = io.StringIO()
    shown = SweepProgress(3, stream=stream)
    assert shown.bar is None
    feed(shown)
    assert stream.getvalue().splitlines() == [
        "[1/3] 1 done, 0 failed, 2 remaining: packed (pr2) seed 0: ok 2.5 s",
        "[2/3] 2 done, 1 failed, 1 remaining: packed (pr2) seed 1: FAILED error: bad scene 0.0 s",
        "[3/3] 3 done, 1 failed, 0 remaining: packed (pr2) seed 2: ok 2.5 s"]


class Terminal(io.StringIO):
    """A text stream that says it is a terminal (what stderr says in an interactive shell)."""

    def isatty(self) -> bool:
        return True


def test_a_drawn_bar_with_the_counts_on_a_terminal() -> None:
    stream = Terminal()
    shown = SweepProgress(3, stream=stream)
    assert shown.bar is not None
    feed(shown)
    frames = [f for f in stream.getvalue().replace("\r", "\n").splitlines() if f.strip()]
    assert "0/3" in frames[0] and "0 done, 0 failed, 3 remaining" in frames[0]
    assert "100%" in frames[-1] and "3/3" in frames[-1] and "3 done, 1 failed, 0 remaining" in frames[-1]
    # only the failed run gets a line of its own, above the bar
    assert [f for f in frames if f.startswith("[")] == [
        "[2/3] 2 done, 1 failed, 1 remaining: packed (pr2) seed 1: FAILED error: bad scene 0.0 s"]
