"""Shared pieces of the CLI: the click group, common options, error handling, tables.

Commands are plain :mod:`click` commands on :data:`app` (a :class:`Group`).
The group imports a command's module only when that command runs
(:data:`COMMANDS`), and its help page lists the commands by topic, each with
the whole first sentence of its help (click would cut it at one line).
"""

from __future__ import annotations

import contextlib
import csv
import importlib
import io
import logging
import os
import tempfile
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence, TypeVar

import click

from kb import KnowledgeBase, load_kb, load_scene
from kb.errors import PragmataError, SceneError

from .shared_kb import attach, set_url, url as shared_url

__all__ = ["COMMANDS", "COUNT", "PATH", "Command", "Group", "app", "check_output_path", "csv_text",
           "echo", "fail", "handle_errors", "ontology_option", "open_kb", "progress", "scene_option", "table_text"]

F = TypeVar("F", bound=Callable[..., Any])
echo = click.echo

#: a file or folder name as a :class:`~pathlib.Path` (read permission checked if it exists, nothing else)
PATH = click.Path(path_type=Path)


class _Count(click.IntRange):
    """A whole number >= 0 (``--seed``, ``--max-replans``, ...); shown as ``INTEGER RANGE [x>=0]``."""

    def __init__(self) -> None:
        super().__init__(min=0)

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        number = click.INT.convert(value, param, ctx)
        if number < 0:
            self.fail(f"Input should be greater than or equal to 0, got {number}", param, ctx)
        return number


COUNT = _Count()


class Command(click.Command):
    """A click command whose line in ``pragmata --help`` is its help's whole first sentence (wrapped, not cut)."""

    def get_short_help_str(self, limit: int = 45) -> str:
        if self.short_help or not self.help:
            return super().get_short_help_str(limit)
        first = " ".join(self.help.split("\n\n")[0].split())
        end = first.find(". ")
        return first if end < 0 else first[:end + 1]


#: every command in the order ``pragmata --help`` lists them (by topic), and the module of this package that
#: defines it: a module is imported when one of its commands runs (``query`` loads no planner or simulator code)
COMMANDS: dict[str, str] = {
    "query": "kb_cmds", "classes": "kb_cmds", "show": "kb_cmds", "check": "kb_cmds",
    "domain": "plan_cmds", "problem": "plan_cmds", "plan": "plan_cmds", "lint": "plan_cmds",
    "run": "run_cmds", "sweep": "sweep_cmds", "replay": "trace_cmds", "report": "trace_cmds", "view": "trace_cmds",
    "export-bag": "trace_cmds",
    "serve": "server_cmds", "why": "why_cmds", "migrate": "migrate_cmds",
}


class Group(click.Group):
    """The ``pragmata`` group: commands are :class:`Command`, imported on first use from :data:`COMMANDS`."""

    command_class = Command

    def list_commands(self, ctx: click.Context) -> list[str]:
        return list(COMMANDS)

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name not in self.commands and cmd_name in COMMANDS:
            importlib.import_module(f"{__package__}.{COMMANDS[cmd_name]}")  # registers its commands on app
        return super().get_command(ctx, cmd_name)


_STATE = {"quiet": False}


def _print_version(ctx: click.Context, param: click.Parameter, value: bool) -> None:
    """``pragmata --version``: the installed distribution's version (:mod:`importlib.metadata`)."""
    if not value or ctx.resilient_parsing:
        return
    from importlib.metadata import PackageNotFoundError, version

    try:
        text = version("pragmata")
    except PackageNotFoundError:  # run from a source tree that was never installed
        text = "unknown (not installed)"
    click.echo(f"pragmata {text}")
    ctx.exit()


@click.group("pragmata", cls=Group, no_args_is_help=True, context_settings={"show_default": True})
@click.option("--version", is_flag=True, expose_value=False, is_eager=True, callback=_print_version,
              help="Show pragmata's version and exit.")
@click.option("--quiet", "-q", is_flag=True, help="No progress lines on stderr (also: PRAGMATA_QUIET=1).")
@click.option("--kb", envvar="PRAGMATA_KB", show_envvar=True, show_default=False,
              help="Work on the shared world of this SPARQL server (http://HOST:PORT, see 'pragmata serve') "
                   "instead of an embedded store.")
def app(quiet: bool, kb: str | None) -> None:
    """Solve manipulation tasks by asking the objects how they are handled."""
    _STATE["quiet"] = quiet
    set_url(kb)


def progress() -> Callable[[str], None] | None:
    """The progress callback of this command line: lines on stderr, or ``None`` with ``-q``/``PRAGMATA_QUIET``."""
    from ..progress import to_stderr

    return to_stderr(_STATE["quiet"])


def ontology_option(f: F) -> F:
    """``--ontology/-O DIR`` (repeatable): the parameter ``ontology``, a tuple of paths."""
    return click.option("--ontology", "-O", type=PATH, multiple=True,
                        help="Extra ontology folder (repeatable); loads after the packaged one "
                             "and the folders in PRAGMATA_ONTOLOGY_PATH.")(f)


def tolerance_option(f: F) -> F:
    """``--contact-tolerance METRES``: the parameter ``contact_tolerance`` of a scene's physical checks."""
    from kb.physical import CONTACT_TOLERANCE, TOLERANCE_RANGE

    def check(ctx: click.Context, param: click.Parameter, value: float) -> float:
        from kb.physical import contact_tolerance

        try:
            return contact_tolerance(value)
        except ValueError as e:
            raise click.BadParameter(str(e)) from None

    return click.option("--contact-tolerance", type=float, default=CONTACT_TOLERANCE, show_default=True,
                        callback=check, metavar="METRES",
                        help="Gaps and overlaps up to this count as contact when the scene is checked for being "
                             f"physically possible ({TOLERANCE_RANGE[3]}; docs/physical-checks.md).")(f)


def scene_option(f: F) -> F:
    """``--scene/-s FILE``: the parameter ``scene``, a scene whose world is loaded first."""
    return click.option("--scene", "-s", type=PATH, help="Scene file (YAML) whose world is loaded first.")(f)


class _Warnings(logging.Handler):
    """The knowledge base's warnings (``logging`` in the library) as ``warning: ...`` lines on stderr."""

    def emit(self, record: logging.LogRecord) -> None:
        click.echo(f"warning: {record.getMessage()}", err=True)


_kb_log = logging.getLogger("kb")
if not any(isinstance(h, _Warnings) for h in _kb_log.handlers):
    _kb_log.addHandler(_Warnings(logging.WARNING))
    _kb_log.propagate = False


def check_output_path(path: Path, option: str) -> None:
    """Refuse an output file before any work: a folder, a missing or read-only folder to write it in.

    Raises the usage error (exit 2) naming the option, so a run never works for a minute to fail at the end.
    """
    if path.is_dir():
        raise fail(f"{option} {path}: is a folder; give a file name", 2)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise fail(f"{option} {path}: folder {folder} does not exist" if not folder.exists()
                   else f"{option} {path}: {folder} is not a folder", 2)
    try:  # a real probe (permissions, read-only file systems): what writing the file will need
        fd, probe = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".probe", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as e:
        raise fail(f"{option} {path}: cannot write in folder {folder}: {e.strerror or e}", 2) from None


def open_kb(ontology: Sequence[Path] | None, scene: Path | None = None, *,
            contact_tolerance: float | None = None) -> KnowledgeBase:
    """Load the knowledge base with the extra folders given on the command line (and a scene's world,
    checked with ``contact_tolerance``, by default :data:`kb.physical.CONTACT_TOLERANCE`)."""
    kb = attach(load_kb(list(ontology or ())))
    if scene is not None:
        if shared_url() is not None:
            raise SceneError("--scene loads a world, but with --kb the world is the server's "
                             f"({shared_url()}); load scenes there with 'pragmata serve --scene'", path=scene)
        if contact_tolerance is None:
            load_scene(kb, scene)
        else:
            load_scene(kb, scene, contact_tolerance=contact_tolerance)
    return kb


def apply_assignments(settings: dict[str, Any], assignments: Sequence[str]) -> dict[str, Any]:
    """``settings`` with each ``--set NAME=VALUE`` parsed in (they win over the options); a bad one exits 2."""
    from grounding.bodies.registry import parse_setting

    for text in assignments:
        try:
            name, value = parse_setting(text)
        except ValueError as e:
            raise fail(f"--set {text}: {e}", 2) from None
        settings[name] = value
    return settings


def fail(message: str, code: int = 1) -> click.exceptions.Exit:
    """Print ``error: message`` on stderr and return the exit to raise."""
    click.echo(f"error: {message}", err=True)
    return click.exceptions.Exit(code)


@contextlib.contextmanager
def handle_errors() -> Iterator[None]:
    """Turn a :class:`PragmataError` into ``error: <message>`` on stderr and exit code 1."""
    try:
        yield
    except PragmataError as e:
        raise fail(str(e)) from None


def table_text(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """An aligned plain-text table: header, a rule, rows (no wrapping, whatever the terminal width)."""
    cols = len(header)
    widths = [len(h) for h in header]
    for row in rows:
        for i in range(cols):
            widths[i] = max(widths[i], len(row[i]))
    lines = ["  ".join(h.ljust(w) for h, w in zip(header, widths)).rstrip(),
             "  ".join("-" * w for w in widths)]
    lines += ["  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip() for row in rows]
    return "\n".join(lines)


def csv_text(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """CSV with a header row."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue().rstrip("\n")
