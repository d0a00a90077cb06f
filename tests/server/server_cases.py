"""Helpers of the shared-world tests: clients with the test server's token, a failure fact, stopping a child."""

from __future__ import annotations

import signal
import subprocess
import time
from dataclasses import replace

from kb.pose import Pose
from kb.records import FailureReason, FailureRecord
from kb.remote import SparqlClient

#: the token of every server a test started, by URL (the test's clients use it)
TOKENS: dict[str, str] = {}


def client(url: str, *, timeout: float = 30.0, token: bool = True) -> SparqlClient:
    """A client of the test's server at ``url`` (with its token unless ``token`` is false)."""
    return SparqlClient(url, timeout=timeout, token=TOKENS.get(url) if token else None)


def unreachable(obj: str = "small_bottle", manip: str = "right_arm", why: str = "test") -> FailureRecord:
    """``(unreachable obj manip)`` with the reason text ``why`` (kind ``no_alternative``)."""
    return FailureRecord("unreachable", (obj, manip), FailureReason("no_alternative", text=why), depends_on=(obj,))


def shifted(pose: Pose, dx: float) -> Pose:
    """``pose`` moved by ``dx`` metres along x."""
    return replace(pose, p=(pose.p[0] + dx, pose.p[1], pose.p[2]))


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


def reason_texts(kb) -> list[str]:  # noqa: ANN001
    """The reason text of every failure node (each run's evidence of a fact has its own), sorted."""
    res = kb.query("SELECT ?t WHERE { GRAPH w:failures { ?f a pc:Failure ; pc:reason/pc:text ?t } }")
    return sorted(res.column("t"))
