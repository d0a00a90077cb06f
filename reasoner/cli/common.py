"""Shared pieces of the CLI: the typer app, consoles, common options, error handling, tables."""

from __future__ import annotations

import contextlib
import csv
import io
import logging
import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Callable, Iterator, Optional, Sequence

import typer

from kb import KnowledgeBase, load_kb, load_scene
from kb.errors import PragmataError, SceneError

from .shared_kb import attach, set_url, url as shared_url

__all__ = ["OntologyOpt", "SceneOpt", "app", "check_output_path", "console", "console_err", "csv_text", "fail",
           "handle_errors", "open_kb", "progress", "table_text"]

app = typer.Typer(
    name="pragmata",
    help="Solve manipulation tasks by asking the objects how they are handled.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
if TYPE_CHECKING:
    from rich.console import Console

    console: Console
    console_err: Console

_CONSOLES: dict[str, Any] = {}


def __getattr__(name: str) -> Any:
    """``console`` and ``console_err`` (rich consoles) are made on first use: importing rich costs start-up time."""
    if name in ("console", "console_err"):
        if name not in _CONSOLES:
            from rich.console import Console

            _CONSOLES[name] = Console(stderr=name == "console_err", highlight=False)
        return _CONSOLES[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


_STATE = {"quiet": False}


@app.callback()
def _options(quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress lines on stderr (also: "
                                                 "PRAGMATA_QUIET=1).")] = False,
             kb: Annotated[Optional[str], typer.Option(
                 "--kb", envvar="PRAGMATA_KB", show_default=False,
                 help="Work on the shared world of this SPARQL server (http://HOST:PORT, see 'pragmata serve') "
                      "instead of an embedded store.")] = None) -> None:
    """Solve manipulation tasks by asking the objects how they are handled."""
    _STATE["quiet"] = quiet
    set_url(kb)


def progress() -> Callable[[str], None] | None:
    """The progress callback of this command line: lines on stderr, or ``None`` with ``-q``/``PRAGMATA_QUIET``."""
    from ..progress import to_stderr

    return to_stderr(_STATE["quiet"])


OntologyOpt = Annotated[
    Optional[list[Path]],
    typer.Option("--ontology", "-O", help="Extra ontology folder (repeatable); loads after the packaged one "
                 "and the folders in PRAGMATA_ONTOLOGY_PATH.", show_default=False),
]
SceneOpt = Annotated[
    Optional[Path],
    typer.Option("--scene", "-s", help="Scene file (YAML) whose world is loaded first.", show_default=False),
]


class _Warnings(logging.Handler):
    """The knowledge base's warnings (``logging`` in the library) as ``warning: ...`` lines on stderr."""

    def emit(self, record: logging.LogRecord) -> None:
        typer.echo(f"warning: {record.getMessage()}", err=True)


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


def open_kb(ontology: list[Path] | None, scene: Path | None = None) -> KnowledgeBase:
    """Load the knowledge base with the extra folders given on the command line (and a scene's world)."""
    kb = attach(load_kb(ontology or []))
    if scene is not None:
        if shared_url() is not None:
            raise SceneError("--scene loads a world, but with --kb the world is the server's "
                             f"({shared_url()}); load scenes there with 'pragmata serve --scene'", path=scene)
        load_scene(kb, scene)
    return kb


def fail(message: str, code: int = 1) -> typer.Exit:
    """Print ``error: message`` on stderr and return the exit to raise."""
    typer.echo(f"error: {message}", err=True)
    return typer.Exit(code)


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
