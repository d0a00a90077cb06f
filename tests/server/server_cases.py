"""Helpers of the shared-world tests: a failure fact as the run loop writes it."""

from __future__ import annotations

from kb.records import FailureReason, FailureRecord


def unreachable(obj: str = "small_bottle", manip: str = "right_arm", why: str = "test") -> FailureRecord:
    """``(unreachable obj manip)`` with the reason text ``why`` (kind ``no_alternative``)."""
    return FailureRecord("unreachable", (obj, manip), FailureReason("no_alternative", text=why), depends_on=(obj,))
