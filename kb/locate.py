"""Find the line of a statement in a Turtle file.

RDF parsers do not keep positions, but people need ``file:line`` in messages.
This scans the file's text: the line where a subject (``p:_object.pick``) is
described, then the first line after it that mentions a predicate
(``pc:header``). It is exact for the hand-written layout of the ontology files
(one subject block, ``prefix:local`` names) and falls back to the subject line.
Each file is indexed once (per modification time), so lookups stay cheap for
large generated files.
"""

from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path

__all__ = ["statement_line", "subject_line", "term_line", "text_line"]


@lru_cache(maxsize=256)
def _read(path: str, mtime: float) -> tuple[tuple[str, ...], dict[str, int]]:
    try:
        lines = tuple(Path(path).read_text(encoding="utf-8").splitlines())
    except (OSError, UnicodeDecodeError):
        return (), {}
    index: dict[str, int] = {}
    for i, line in enumerate(lines, 1):
        parts = line.split(None, 1)
        if not parts or parts[0].startswith("#"):
            continue
        tok = parts[0].rstrip(";,")
        if tok.endswith(".") and len(parts) == 1:
            tok = tok[:-1]
        index.setdefault(tok, i)
    return lines, index


def _file(path: str | Path) -> tuple[tuple[str, ...], dict[str, int]]:
    p = Path(path)
    try:
        return _read(str(p), p.stat().st_mtime)
    except OSError:
        return (), {}


def _token(name: str) -> re.Pattern[str]:
    return re.compile(r"(?<![\w.:])" + re.escape(name) + r"(?![\w.:-])")


def subject_line(path: str | Path, subject: str) -> int | None:
    """1-based line where ``subject`` (a prefixed name) starts a description, or ``None``."""
    return _file(path)[1].get(subject)


def statement_line(path: str | Path, subject: str, predicate: str | None = None) -> int | None:
    """1-based line of ``subject predicate ...`` (the subject's line if the predicate is not found)."""
    start = subject_line(path, subject)
    if start is None or predicate is None:
        return start
    lines = _file(path)[0]
    pat = _token(predicate)
    for i in range(start - 1, len(lines)):
        if i > start - 1 and lines[i].strip() and not lines[i][0].isspace():
            break  # the next subject block starts
        if pat.search(lines[i]):
            return i + 1
    return start


def text_line(path: str | Path, needle: str, after: int = 0) -> int | None:
    """1-based line of the first occurrence of ``needle`` at or after line ``after``."""
    lines = _file(path)[0]
    for i in range(max(after, 1) - 1, len(lines)):  # from ``after`` on: robots ask once per statement
        if needle in lines[i]:
            return i + 1
    return None


def term_line(path: str | Path, term: str, contains: str | None = None) -> int | None:
    """1-based line of the first occurrence of the name ``term`` as a whole token (``pc:mas``, not inside
    ``pc:mass``), on a line that also contains ``contains`` when given (else the first with the token)."""
    pat = _token(term)
    first = None
    for i, line in enumerate(_file(path)[0], 1):
        if pat.search(line):
            if contains is None or contains in line:
                return i
            first = first or i
    return first
