"""Shared pieces of the CLI: the typer app, consoles, common options, error handling, tables."""

from __future__ import annotations

import contextlib
import csv
import io
from pathlib import Path
from typing import Annotated, Iterator, Optional, Sequence

import typer
from rich.console import Console

from kb import KnowledgeBase, load_kb, load_scene
from kb.errors import PragmataError, SceneError

from .shared_kb import attach, url as shared_url

__all__ = ["OntologyOpt", "SceneOpt", "app", "console", "console_err", "csv_text", "fail", "handle_errors",
           "open_kb", "table_text"]

app = typer.Typer(
    name="pragmata",
    help="Solve manipulation tasks by asking the objects how they are handled.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
console = Console(highlight=False)
console_err = Console(stderr=True, highlight=False)

OntologyOpt = Annotated[
    Optional[list[Path]],
    typer.Option("--ontology", "-O", help="Extra ontology folder (repeatable); loads after the packaged one "
                 "and the folders in PRAGMATA_ONTOLOGY_PATH.", show_default=False),
]
SceneOpt = Annotated[
    Optional[Path],
    typer.Option("--scene", "-s", help="Scene file (YAML) whose world is loaded first.", show_default=False),
]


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
