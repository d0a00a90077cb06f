"""Progress of long steps: library code reports, the caller decides what to show.

Library functions that take long (:func:`reasoner.run.run_task`, the grounder,
:func:`grounding.playback.execute_plan`) take a ``progress`` callback, called
with one line of text per step; without one, :func:`reasoner.run.run_task`
logs each line at INFO to the :data:`LOGGER` logger (``pragmata.progress``),
which shows nothing unless the program configures logging.

Programs choose: :func:`to_stderr` gives the callback the CLI, the task
scripts and the benchmarks use — lines on stderr, flushed — or ``None`` when
quiet (``--quiet``/``-q``, or the environment variable ``PRAGMATA_QUIET=1``).
"""

from __future__ import annotations

import logging
import os
import sys
from typing import Callable

__all__ = ["ENV_QUIET", "LOGGER", "Progress", "log_progress", "quiet_from_env", "to_stderr"]

#: a progress callback: called with one line of text
Progress = Callable[[str], None]
#: set to 1 (or true, yes) to turn progress lines off everywhere
ENV_QUIET = "PRAGMATA_QUIET"
#: the logger library code reports progress to when it got no callback
LOGGER = logging.getLogger("pragmata.progress")


def quiet_from_env() -> bool:
    """Whether ``PRAGMATA_QUIET`` asks for no progress lines."""
    return os.environ.get(ENV_QUIET, "").strip().lower() in ("1", "true", "yes", "on")


def log_progress(text: str) -> None:
    """The default progress callback of library code: an INFO record on :data:`LOGGER`."""
    LOGGER.info(text)


def to_stderr(quiet: bool = False) -> Progress | None:
    """A callback that writes each line to stderr at once, or ``None`` if ``quiet`` or ``PRAGMATA_QUIET`` is set."""
    if quiet or quiet_from_env():
        return None

    def say(text: str) -> None:
        print(text, file=sys.stderr, flush=True)

    return say
