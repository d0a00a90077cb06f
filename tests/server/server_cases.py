"""Helpers of the shared-world tests: a failure fact as the run loop writes it, stopping a child process."""

from __future__ import annotations

import signal
import subprocess
import time

from kb.records import FailureReason, FailureRecord


def unreachable(obj: str = "small_bottle", manip: str = "right_arm", why: str = "test") -> FailureRecord:
    """``(unreachable obj manip)`` with the reason text ``why`` (kind ``no_alternative``)."""
    return FailureRecord("unreachable", (obj, manip), FailureReason("no_alternative", text=why), depends_on=(obj,))


def stop(proc: subprocess.Popen[str], *, polls: int = 600) -> tuple[str, str]:
    """SIGTERM ``proc``, poll (a bounded count) for it to end, kill it if it does not; its ``(stdout, stderr)``."""
    proc.send_signal(signal.SIGTERM)
    for _ in range(polls):
        if proc.poll() is not None:
            break
        time.sleep(0.05)
    else:
        proc.kill()
    return proc.communicate()
