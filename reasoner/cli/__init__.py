"""The ``pragmata`` command line: a thin layer over the library.

Commands live in modules by topic (:mod:`.kb_cmds`, :mod:`.plan_cmds`,
:mod:`.run_cmds`, ...); each registers itself on :data:`app` when the group
first needs it (:data:`.common.COMMANDS`). Any
:class:`~kb.errors.PragmataError` becomes ``error: <message>`` on stderr and
exit code 1, and so does a missing optional part (a module of a pip extra,
:mod:`kb.extras`: the message says which extra to install); usage errors exit
with 2.

Why :mod:`click` (and not typer or argparse): the CLI must start in about
the time loading the knowledge base takes (``bench/cli_bench.py``). typer
(0.29) coerces every parameter through pydantic and imports rich: 0.12-0.17 s
of CPU before any command runs, as much again as the whole kb import. click
costs ~0.03 s to import and parse, is what typer is built on (the same
options, usage errors with exit code 2, ``CliRunner`` for tests, shell
completion through ``_PRAGMATA_COMPLETE``), and gives help pages and usage
errors that argparse would need code for; argparse would save only a few
milliseconds more (measured with ``python -X importtime``).
"""

from __future__ import annotations

import sys

import click

from kb import extras
from kb.errors import PragmataError

from .common import app  # the commands' modules are imported when a command runs (common.COMMANDS)

__all__ = ["app", "main"]


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``pragmata`` console script."""
    try:
        app.main(args=argv, prog_name="pragmata", standalone_mode=True)
    except SystemExit as e:
        code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
        if argv is None:
            sys.exit(code)
        return code
    except (PragmataError, ModuleNotFoundError) as e:
        if isinstance(e, ModuleNotFoundError):  # an optional part (a pip extra) not installed: say which
            error = extras.from_import_error(e)
            if error is None:
                raise
            e = error
        click.echo(f"error: {e}", err=True)
        if argv is None:
            sys.exit(1)
        return 1
    return 0
