"""Find the line of a statement in a Turtle file.

RDF parsers do not keep positions, but people need ``file:line`` in messages.
This scans the file's text: the line where a subject (``p:_object.pick``) is
described, then the first line after it that mentions a predicate
(``pc:header``). It is exact for the hand-written layout of the ontology files
(one subject block, ``prefix:local`` names) and falls back to the subject line.
"""

from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path


@lru_cache(maxsize=256)
def _lines(path: str, mtime: float) -> tuple[str, ...]:
    try:
        return tuple(Path(path).read_text(encoding="utf-8").splitlines())
    except OSError:
        return ()


def _file_lines(path: str | Path) -> tuple[str, ...]:
    p = Path(path)
    try:
        return _lines(str(p), p.stat().st_mtime)
    except OSError:
        return ()


def _token(name: str) -> re.Pattern[str]:
    return re.compile(r"(?<![\w.:])" + re.escape(name) + r"(?![\w.:-])")


def subject_line(path: str | Path, subject: str) -> int | None:
    """1-based line where ``subject`` (a prefixed name) starts a description."""
    pat = _token(subject)
    for i, line in enumerate(_file_lines(path), 1):
        stripped = line.lstrip()
        if stripped.startswith("#"):
            continue
        m = pat.search(line)
        if m and line[: m.start()].strip() == "":
            return i
    return None


def statement_line(path: str | Path, subject: str, predicate: str | None = None) -> int | None:
    """1-based line of ``subject predicate ...`` (the subject's line if not found)."""
    start = subject_line(path, subject)
    if start is None or predicate is None:
        return start
    lines = _file_lines(path)
    pat = _token(predicate)
    for i in range(start - 1, len(lines)):
        if i > start - 1 and lines[i].strip() and not lines[i][0].isspace():
            break  # the next subject block starts
        if pat.search(lines[i]):
            return i + 1
    return start


def text_line(path: str | Path, needle: str, after: int = 0) -> int | None:
    """1-based line of the first occurrence of ``needle`` at or after line ``after``."""
    for i, line in enumerate(_file_lines(path), 1):
        if i >= after and needle in line:
            return i
    return None
