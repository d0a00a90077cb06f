"""Runs against a shared world on a SPARQL server: read, run, commit; re-read and re-plan on a conflict.

:func:`run_shared` wraps :func:`reasoner.run.run_task` in
:meth:`kb.remote.SharedWorld.transact`: the world is read into the local
replica in one query, the run plans, grounds and executes on the replica, and
everything it changed — the plan's effects after a success, the failure facts
of a failed run, the experience records — goes to the server as one commit,
which the server applies as a compare-and-set on the versions of the objects
the run changed (:mod:`kb.commits`). If another robot changed one of those
objects in between, nothing is written and the run starts again from the new
world (which may hold that robot's failure facts and experience, and so give
another plan), at most ``attempts`` times.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from kb import KnowledgeBase
from kb.errors import ConflictError
from kb.remote import Commit, SharedWorld

from .run import RunResult, run_task

__all__ = ["SharedRun", "run_shared"]


@dataclass(frozen=True, eq=False)
class SharedRun:
    """A run on a shared world: its result, the commit (``None`` if it changed nothing), the attempts made."""

    result: RunResult
    commit: Commit | None
    attempts: int
    #: the world version each attempt was read at
    versions: tuple[int, ...]


def run_shared(shared: SharedWorld, goal: str, *, attempts: int = 3, robot: str | None = None,
               before: Callable[[KnowledgeBase], None] | None = None,
               progress: Callable[[str], None] | None = None, **run_args: Any) -> SharedRun:
    """Run ``goal`` on the shared world (see the module docstring).

    :param attempts: how many times to read and run before giving up on conflicts.
    :param robot: the robot acting (default: the world's).
    :param before: called on the freshly read replica before each attempt (e.g. to set the robot).
    :param run_args: passed to :func:`~reasoner.run.run_task` (``seed``, ``planner``, ``settings``, ...).
    :raises ConflictError: after ``attempts`` conflicts; :class:`~kb.errors.RemoteError` for a server
        that fails (nothing half-written: a commit is one update).
    """
    say = progress or (lambda text: None)
    versions: list[int] = []

    def work(kb: KnowledgeBase) -> RunResult:
        assert shared.version is not None
        versions.append(shared.version)
        if before is not None:
            before(kb)
        return run_task(kb, goal, robot=robot, progress=progress, **run_args)

    def conflict(e: ConflictError) -> None:
        names = ", ".join(k.rsplit("/", 1)[-1].rsplit("#", 1)[-1] for k, _, _ in e.conflicts)
        say(f"the shared world changed while this run worked ({names or 'version ' + str(e.found)}): "
            f"reading it again and planning anew")

    result, commit = shared.transact(work, attempts=attempts, on_conflict=conflict)
    if commit is not None:
        say(f"committed to {shared.client.url}: version {commit.version}, +{len(commit.added)} "
            f"-{len(commit.removed)} statements (transaction {commit.tx})")
    return SharedRun(result, commit, len(versions), tuple(versions))
