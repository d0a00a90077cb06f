"""CLI command ``migrate``: rewrite old text forms of values into the typed form (:mod:`kb.migrate`)."""

from __future__ import annotations

from pathlib import Path

import click

from .common import PATH, app, echo, fail, progress


@app.command()
@click.argument("paths", nargs=-1, required=True, type=PATH)
@click.option("--check", is_flag=True, help="Only list every old form (file:line, old -> new); write nothing; "
              "exit 1 if there is one.")
@click.option("--embedded", is_flag=True, help="PATHS are other files (*.py tests, *.md pages) with Turtle or YAML "
              "snippets inside: rewrite the old forms found line by line, unchecked; review the result.")
def migrate(paths: tuple[Path, ...], check: bool, embedded: bool) -> None:
    """Rewrite old text forms of values in Turtle and scene files into the typed form, in place.

    PATHS are files or folders (searched for *.ttl, *.yaml, *.yml). Only the value spans change
    (pc:size "0.14 0.055 0.20" becomes pc:size [ a pc:Extent ; pc:x 0.14 ; pc:y 0.055 ; pc:z 0.20 ],
    at: "0.6 -0.2" becomes at: {x: 0.6, y: -0.2}); comments, order and layout stay. A file is written
    (through a temporary file and a rename) only if its knowledge reads the same before and after;
    otherwise it is left as it was and the command exits 1. Running it again changes nothing.
    See docs/typed-knowledge.md.
    """
    from kb.migrate import is_yaml, migrate as run

    for p in paths:
        if not p.exists():
            raise fail(f"{p}: no such file or folder", 2)
    if embedded:
        _embedded(paths, check)
        return
    report = run(paths, check=check, progress=progress())
    if check:
        for f in report.found:
            echo(f.text(is_yaml(f.path)))
        n, files = len(report.found), len({f.path for f in report.found})
        echo(f"{n} old form{'s' if n != 1 else ''} in {files} file{'s' if files != 1 else ''}"
             if n else "no old forms")
        if n:
            raise click.exceptions.Exit(1)
        return
    for path in report.written:
        echo(f"migrated {path}")
    for path, why in report.skipped:
        echo(f"skipped {path}: {why}", err=True)
    for f in report.left:
        echo(f"left {f.text(is_yaml(f.path))}", err=True)
    for e in report.refused:
        echo(f"error: {e}", err=True)
    echo(f"{len(report.written)} file(s) migrated, {len(report.refused)} refused, "
         f"{len(report.left)} old form(s) left")
    if report.refused or report.left:
        raise click.exceptions.Exit(1)


def _embedded(paths: tuple[Path, ...], check: bool) -> None:
    from kb.migrate import migrate_embedded, write_atomic

    files = [f for p in paths for f in (sorted(p.rglob("*")) if p.is_dir() else [p])
             if f.is_file() and f.suffix in (".py", ".md")]
    left = listed = 0
    for f in files:
        text = f.read_text(encoding="utf-8")
        new, found = migrate_embedded(f, text)
        for item in found:
            echo(("left " if not item.new else "") + item.text(item.term in ("pose", "at", "robot_pose")))
        left += sum(1 for item in found if not item.new)
        listed += len(found)
        if new != text and not check:
            write_atomic(f, new)
    echo(f"{listed} old form(s) in snippets, {left} left" if listed else "no old forms")
    if left or (check and listed):
        raise click.exceptions.Exit(1)
