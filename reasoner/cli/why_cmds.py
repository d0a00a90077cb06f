"""``pragmata why``: why a saved world's failure facts are there, or how one attempt of a trace went."""

from __future__ import annotations

from pathlib import Path

import click

from reasoner.why import explain_attempt, explain_substitutions, explain_world

from .common import PATH, app, echo, fail, handle_errors, open_kb

@app.command()
@click.argument("what", type=PATH, metavar="WORLD|TRACE|SCENE",
          help="A saved world (.trig, .nq; from --save-world), a trace (.json) or a scene (.yaml).")
@click.argument("fact", required=False, help="Only this failure fact, e.g. '(unreachable small_bottle right_arm)' (a "
          "prefix of it is enough); for a scene, only this object.")
@click.option("--attempt", help="For a trace: the attempt to explain (place_4).")
def why(what: Path, fact: str | None, attempt: str | None) -> None:
    """Why each failure fact of a saved world is there, whether it still holds and which plan it changed;
    for a trace, how one attempt went (--attempt); for a scene, which objects stand in for a class the
    world lacks (substitution by properties) and which are refused, need by need."""
    if what.suffix.lower() in (".yaml", ".yml"):
        if attempt:
            raise fail("--attempt is for a trace (.json)", 2)
        with handle_errors():
            kb = open_kb(None, what)
            echo(explain_substitutions(kb, fact), nl=False)
        return
    if what.suffix.lower() == ".json":
        if not attempt:
            raise fail("a trace needs --attempt ID (e.g. --attempt place_4)", 2)
        with handle_errors():
            from grounding.trace import read_trace

            echo(explain_attempt(read_trace(what), attempt), nl=False)  # read safely, checked by the schema
        return
    if attempt:
        raise fail("--attempt is for a trace (.json); for a saved world name a fact", 2)
    with handle_errors():
        kb = open_kb(None, what)
        echo(explain_world(kb, fact), nl=False)
