"""``pragmata why``: why a saved world's failure facts are there, or how one attempt of a trace went."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from reasoner.why import explain_attempt, explain_world

from .common import app, fail, handle_errors, open_kb

WhatArg = Annotated[Path, typer.Argument(help="A saved world (.trig, .nq; from --save-world) or a trace (.json).",
                                         metavar="WORLD|TRACE")]
FactArg = Annotated[Optional[str], typer.Argument(help="Only this failure fact, e.g. '(unreachable small_bottle "
                                                  "right_arm)' (a prefix of it is enough).", show_default=False)]
AttemptOpt = Annotated[Optional[str], typer.Option("--attempt", help="For a trace: the attempt to explain "
                                                   "(place_4).", show_default=False)]


@app.command()
def why(what: WhatArg, fact: FactArg = None, attempt: AttemptOpt = None) -> None:
    """Why each failure fact of a saved world is there, whether it still holds and which plan it changed;
    or, for a trace, how one attempt went (--attempt)."""
    if what.suffix.lower() == ".json":
        if not attempt:
            raise fail("a trace needs --attempt ID (e.g. --attempt place_4)", 2)
        with handle_errors():
            typer.echo(explain_attempt(what, attempt), nl=False)
        return
    if attempt:
        raise fail("--attempt is for a trace (.json); for a saved world name a fact", 2)
    with handle_errors():
        kb = open_kb(None, what)
        typer.echo(explain_world(kb, fact), nl=False)
