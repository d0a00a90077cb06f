"""Shared pieces of the CLI: the typer app, consoles, and common options."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.console import Console

from kb import KnowledgeBase, load_kb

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


def open_kb(ontology: list[Path] | None) -> KnowledgeBase:
    """Load the knowledge base with the extra folders given on the command line."""
    return load_kb(ontology or [])
