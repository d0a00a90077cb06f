"""PDDL names as pragmata uses them, and their reversible mapping to strict PDDL.

The paper names types and actions after functional object classes: ``_object``,
``_squeeze_bottle``, ``_object.pick``. Fast Downward and pyperplan accept such
names, but the PDDL grammar (``[a-zA-Z][a-zA-Z0-9_-]*``) does not, and the PyPI
``pddl`` parser follows the grammar. Before parsing, every name that the grammar
would reject is *encoded* into a strict name; after parsing it is decoded.

Encoding: a name that already is a strict PDDL name stays as it is. Any other
name ``n`` becomes ``x--`` followed by ``n`` with ``_`` written ``_u`` and ``.``
written ``_d``; ``_object.pick`` becomes ``x--_uobject_dpick``. The mapping is
injective because pragmata names never contain ``--`` (:data:`NAME_RE`), so no
unencoded name can look like an encoded one.

:func:`map_text` encodes every name in a PDDL text and returns a
:class:`TextMap` that maps positions in the encoded text back to the original,
so that parser errors report the line and column the author wrote.
"""

from __future__ import annotations

import bisect
import re
from dataclasses import dataclass

from kb.object_names import KEYWORDS as KEYWORDS  # the rule for names is the kb's: a scene checks it too
from kb.object_names import NAME_RE as NAME_RE
from kb.object_names import VAR_RE as VAR_RE
from kb.object_names import name_problem as name_problem

_STRICT_RE = re.compile(r"[a-zA-Z][a-zA-Z0-9_\-]*\Z")
_PREFIX = "x--"
# a name-like token in PDDL text (not preceded by a name character), or a comment
_TOKEN_RE = re.compile(r";[^\n]*|(?<![A-Za-z0-9_.\-])[A-Za-z_][A-Za-z0-9_.\-]*")
_ENCODED_RE = re.compile(r"x--[A-Za-z0-9_\-]*")


def is_strict(name: str) -> bool:
    """Whether ``name`` is a name by the PDDL grammar (needs no encoding)."""
    return bool(_STRICT_RE.match(name))


def encode_name(name: str) -> str:
    """Encode a pragmata name into a strict PDDL name (identity for strict names)."""
    if is_strict(name):
        return name
    return _PREFIX + name.replace("_", "_u").replace(".", "_d")


def decode_name(name: str) -> str:
    """Invert :func:`encode_name`.

    :raises ValueError: if ``name`` carries the encoding prefix but is not an encoding
    """
    if not name.startswith(_PREFIX):
        return name
    body = name[len(_PREFIX):]
    out: list[str] = []
    i = 0
    while i < len(body):
        ch = body[i]
        if ch != "_":
            out.append(ch)
            i += 1
            continue
        code = body[i + 1: i + 2]
        if code == "u":
            out.append("_")
        elif code == "d":
            out.append(".")
        else:
            raise ValueError(f"{name!r} is not an encoded name")
        i += 2
    return "".join(out)


def decode_in(message: str) -> str:
    """Decode every encoded name that occurs in a message (e.g. a parser error)."""

    def repl(match: re.Match[str]) -> str:
        try:
            return decode_name(match.group(0))
        except ValueError:
            return match.group(0)

    return _ENCODED_RE.sub(repl, message)


@dataclass(frozen=True)
class TextMap:
    """Maps offsets in an encoded text back to the original text.

    :param original: the text before encoding
    :param encoded: the text after encoding
    :param spans: for each encoded token, ``(encoded_start, encoded_end, original_start, original_end)``
    """

    original: str
    encoded: str
    spans: tuple[tuple[int, int, int, int], ...]

    def original_offset(self, offset: int) -> int:
        """The offset in the original text for ``offset`` in the encoded text."""
        starts = [s[0] for s in self.spans]
        k = bisect.bisect_right(starts, offset) - 1
        if k < 0:
            return offset
        enc_start, enc_end, orig_start, orig_end = self.spans[k]
        if offset < enc_end:
            return orig_start + min(offset - enc_start, orig_end - orig_start)
        return orig_end + (offset - enc_end)

    def encoded_offset(self, line: int, column: int) -> int:
        """The offset in the encoded text of a 1-based ``line`` and ``column``."""
        return _offset_of(self.encoded, line, column)

    def original_position(self, line: int, column: int) -> tuple[int, int]:
        """Map a 1-based (line, column) in the encoded text to the original text."""
        return position_of(self.original, self.original_offset(self.encoded_offset(line, column)))


def _offset_of(text: str, line: int, column: int) -> int:
    offset = 0
    for _ in range(line - 1):
        nl = text.find("\n", offset)
        if nl < 0:
            return len(text)
        offset = nl + 1
    return min(offset + max(column, 1) - 1, len(text))


def position_of(text: str, offset: int) -> tuple[int, int]:
    """The 1-based (line, column) of ``offset`` in ``text``."""
    offset = max(0, min(offset, len(text)))
    line = text.count("\n", 0, offset) + 1
    column = offset - (text.rfind("\n", 0, offset) + 1) + 1
    return line, column


def map_text(text: str) -> TextMap:
    """Encode every name in a PDDL text (comments are left alone).

    Newlines are kept, so line numbers agree; columns are mapped by the result.
    """
    pieces: list[str] = []
    spans: list[tuple[int, int, int, int]] = []
    last = 0
    enc_len = 0
    for match in _TOKEN_RE.finditer(text):
        token = match.group(0)
        if token.startswith(";"):
            continue
        encoded = encode_name(token)
        if encoded == token:
            continue
        gap = text[last: match.start()]
        pieces.append(gap)
        enc_len += len(gap)
        spans.append((enc_len, enc_len + len(encoded), match.start(), match.end()))
        pieces.append(encoded)
        enc_len += len(encoded)
        last = match.end()
    pieces.append(text[last:])
    return TextMap(text, "".join(pieces), tuple(spans))


def find_token(text: str, token: str, *, start: int = 0) -> int | None:
    """Offset of the first whole-token occurrence of ``token`` in ``text`` at or after ``start``."""
    pattern = re.compile(r"(?<![A-Za-z0-9_.\-?])" + re.escape(token) + r"(?![A-Za-z0-9_.\-])")
    if token.startswith("?"):
        pattern = re.compile(re.escape(token) + r"(?![A-Za-z0-9_.\-])")
    match = pattern.search(text, start)
    return None if match is None else match.start()
