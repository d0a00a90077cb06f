"""The ``pragmata`` command line: a thin layer over the library.

Commands live in modules by topic (:mod:`.kb_cmds`, :mod:`.plan_cmds`,
:mod:`.run_cmds`); each registers itself on :data:`app`. Any
:class:`~kb.errors.PragmataError` becomes ``error: <message>`` on stderr and
exit code 1; usage errors exit with 2.
"""

from __future__ import annotations

import sys

import importlib

import typer

from .common import app

for _mod in ("kb_cmds", "plan_cmds", "run_cmds", "trace_cmds", "server_cmds", "why_cmds"):  # each registers its commands on import
    try:
        importlib.import_module(f"{__name__}.{_mod}")
    except ModuleNotFoundError as _e:  # pragma: no cover - TODO: import explicitly once all exist
        if _mod not in str(_e):
            raise

from kb.errors import PragmataError

__all__ = ["app", "main"]


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``pragmata`` console script."""
    try:
        app(args=argv, prog_name="pragmata", standalone_mode=True)
    except SystemExit as e:
        code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
        if argv is None:
            sys.exit(code)
        return code
    except PragmataError as e:
        typer.echo(f"error: {e}", err=True)
        if argv is None:
            sys.exit(1)
        return 1
    return 0
