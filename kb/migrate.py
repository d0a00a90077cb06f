"""``pragmata migrate``: rewrite the old text forms of values in Turtle and scene files into the typed form.

:func:`find_old_forms` lists every old form of a file with its line and new form
(:mod:`kb.typedform` computes it); :func:`migrate` rewrites files in place. Only
the value spans change: comments, order and layout stay as they were. A file
is written only when its knowledge reads the same before and after
(:mod:`kb.migrate_check`: the graph is the old one with each value replaced by
its node, and every class's effective properties, every robot description and
a scene's loaded world are equal), through a temporary file renamed over the
old one, so an interrupted or refused migration leaves the file untouched.
Running it again finds nothing to do.

Statements about world instances (``w:cup pc:position ...`` in a saved world
or an instance file) are not migrated here: what a world graph holds is the
world's own format.
"""

from __future__ import annotations

import os
import re
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

import yaml

from .errors import PragmataError
from .namespaces import CORE, OBJ, WORLD
from .typedform import (BODY, REFERENCES, SCENE_KEYS, TERMS, CannotConvert, TypedValue, convert, scene_value,
                        turtle_text, yaml_text)

__all__ = ["Found", "MigrateError", "MigrationReport", "find_old_forms", "migrate", "migration_files"]


class MigrateError(PragmataError):
    """A file ``pragmata migrate`` refuses to write (its knowledge would change, or it cannot be read).

    :param path: the file; ``kind``: ``changed`` (the knowledge would read differently), ``unreadable``.
    """

    def __init__(self, message: str, *, path: str | Path, kind: str) -> None:
        super().__init__(f"{path}: {message}")
        self.path = str(path)
        self.kind = kind
        self.message = message


@dataclass(frozen=True)
class Found:
    """One old text form in a file.

    :param path: the file; ``line``: its 1-based line.
    :param term: the ``pc:`` term or scene key; ``old``: the old value's text.
    :param new: the new form to write, or ``""`` when it cannot be computed (``reason`` says why).
    :param start: offset of the value span in the file's text; ``end``: its end.
    """

    path: Path
    line: int
    term: str
    old: str
    new: str
    start: int
    end: int
    reason: str = ""

    def text(self, yaml_file: bool) -> str:
        """``file:line: pc:size "0.1 0.2 0.3" -> [ a pc:Extent ; ... ]`` for ``--check``."""
        old = f'{self.term}: "{self.old}"' if yaml_file else f'pc:{self.term} "{self.old}"'
        new = self.new if self.new else f"cannot convert: {self.reason}"
        return f"{self.path}:{self.line}: {old} -> {' '.join(new.split())}"


@dataclass
class MigrationReport:
    """What :func:`migrate` did: files rewritten, old forms found (all, or those left), files refused."""

    found: list[Found] = field(default_factory=list)
    written: list[Path] = field(default_factory=list)
    refused: list[MigrateError] = field(default_factory=list)
    skipped: list[tuple[Path, str]] = field(default_factory=list)

    @property
    def left(self) -> list[Found]:
        """Old forms that could not be converted."""
        return [f for f in self.found if not f.new]


# --- finding files ---------------------------------------------------------------------
def migration_files(paths: Iterable[str | Path]) -> list[Path]:
    """The ``.ttl`` and ``.yaml``/``.yml`` files of ``paths`` (files, or folders searched recursively), sorted."""
    out: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            out += sorted(f for f in p.rglob("*") if f.is_file() and f.suffix in (".ttl", ".yaml", ".yml"))
        else:
            out.append(p)
    seen: set[Path] = set()
    return [f for f in out if not (f.resolve() in seen or seen.add(f.resolve()))]  # type: ignore[func-returns-value]


# --- Turtle ------------------------------------------------------------------------------
_TOKEN = re.compile(r'''
  (?P<comment>\#[^\n]*)
| (?P<long>"""(?:[^"\\]|\\.|"(?!""))*"""|\'\'\'(?:[^'\\]|\\.|'(?!''))*\'\'\')
| (?P<string>"(?:[^"\\\n]|\\.)*"|'(?:[^'\\\n]|\\.)*')
| (?P<iri><[^<>"{}|^`\\\s]*>)
| (?P<punct>[\[\](),;])
| (?P<word>[^\s\[\](),;"'<\#]+)
| (?P<space>\s+)
''', re.X)


def _tokens(text: str) -> list[tuple[str, str, int, int]]:
    out = []
    pos = 0
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None:  # a stray character: one token of its own (the parser will say what is wrong)
            out.append(("word", text[pos], pos, pos + 1))
            pos += 1
            continue
        kind = m.lastgroup or "word"
        if kind not in ("space", "comment"):
            out.append((kind, m.group(), m.start(), m.end()))
        pos = m.end()
    return out


def _prefixes(tokens: list[tuple[str, str, int, int]]) -> dict[str, str]:
    found: dict[str, str] = {}
    for i, (kind, value, _, _) in enumerate(tokens[:-2]):
        if kind == "word" and value.lower() in ("@prefix", "prefix") and tokens[i + 2][0] == "iri":
            found[tokens[i + 1][1].rstrip(":")] = tokens[i + 2][1][1:-1]
    return found


def _iri(token: tuple[str, str, int, int], prefixes: dict[str, str]) -> str | None:
    kind, value = token[0], token[1]
    if kind == "iri":
        return value[1:-1]
    if kind == "word" and ":" in value:
        head, _, rest = value.partition(":")
        if head in prefixes:
            return prefixes[head] + rest
    return None


def _unquote(raw: str) -> str:
    return re.sub(r"\\(.)", lambda m: {"n": "\n", "t": "\t"}.get(m.group(1), m.group(1)), raw[1:-1])


#: the joint names of a manipulator's chain given the text before the home value (``None``: unknown)
Chains = Callable[[str, int], Sequence[str] | None]


def _turtle_found(path: Path, text: str, chains: Chains | None, iri_of: Callable[[str, str], str]) -> list[Found]:
    tokens = _tokens(text)
    prefixes = _prefixes(tokens)
    out = []
    depth = 0
    subject: str | None = None  # the statement's subject IRI (a world instance's statements are not ours)
    at_start = True
    i = 0
    while i < len(tokens):
        kind, value = tokens[i][0], tokens[i][1]
        if at_start and depth == 0 and not (kind == "word" and value.startswith("@")):
            subject, at_start = _iri(tokens[i], prefixes), False
        if kind == "punct":
            depth += {"[": 1, "(": 1, "]": -1, ")": -1}.get(value, 0)
        elif kind == "word" and depth == 0 and value.endswith(".") and not re.fullmatch(r"[-+]?[0-9.eE+-]*", value[:-1] or "x"):
            at_start = True
        elif kind == "word" and value == "." and depth == 0:
            at_start = True
        iri = _iri(tokens[i], prefixes)
        term = iri[len(CORE):] if iri is not None and iri.startswith(CORE) else None
        if term is None or (term not in TERMS and term not in REFERENCES) or \
                (subject is not None and subject.startswith(WORLD)):
            i += 1
            continue
        j = i + 1
        while j < len(tokens) and tokens[j][0] == "string":
            si = j
            start, end = tokens[j][2], tokens[j][3]
            if j + 1 < len(tokens) and tokens[j + 1][0] == "word" and tokens[j + 1][1][:1] in "^@":
                j += 1
                end = tokens[j][3]
            old = _unquote(tokens[si][1])
            line = text.count("\n", 0, start) + 1
            try:
                new = _new_turtle(term, old, text, start, prefixes, chains, iri_of)
                out.append(Found(path, line, term, old, new, start, end))
            except CannotConvert as e:
                out.append(Found(path, line, term, old, "", start, end, str(e)))
            if j + 2 < len(tokens) and tokens[j + 1][1] == "," and tokens[j + 2][0] == "string":
                j += 2
            else:
                break
        i = j
    return out


def _new_turtle(term: str, old: str, text: str, start: int, prefixes: dict[str, str], chains: Chains | None,
                iri_of: Callable[[str, str], str]) -> str:
    if term in REFERENCES:
        name = old.strip()
        if not name or any(c.isspace() or c in '<>"{}|^`\\' for c in name):
            raise CannotConvert(f"pc:{term} {old!r} is not a name")
        return turtle_text(TypedValue("IRI", iri=iri_of(term, name)), prefixes)
    joints = chains(text, start) if term == "home" and chains is not None else None
    values = convert(term, old, joints)
    if len(values) == 1:
        return turtle_text(values[0], prefixes)
    column = start - (text.rfind("\n", 0, start) + 1)
    return (" ,\n" + " " * column).join(turtle_text(v, prefixes) for v in values)


def _default_iri(prefixes: dict[str, str]) -> Callable[[str, str], str]:
    def iri_of(term: str, name: str) -> str:
        if REFERENCES[term] == BODY:
            return BODY + name
        head, dot, rest = name.partition(".")
        if dot and head in prefixes and prefixes[head] != OBJ:
            return prefixes[head] + rest
        return OBJ + name
    return iri_of


# --- YAML --------------------------------------------------------------------------------
def _yaml_found(path: Path, text: str) -> list[Found]:
    try:
        root = yaml.compose(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    except yaml.YAMLError:
        return []
    if not isinstance(root, yaml.MappingNode):
        return []
    top = {k.value: v for k, v in root.value if isinstance(k, yaml.ScalarNode)}
    if "objects" not in top and "layout" not in top:
        return []  # not a scene file
    spots: list[tuple[str, yaml.Node]] = []
    if "robot_pose" in top:
        spots.append(("robot_pose", top["robot_pose"]))
    layout = top.get("layout")
    if isinstance(layout, yaml.MappingNode):
        for k, v in layout.value:
            key = getattr(k, "value", None)
            if key in ("table", "robot") and isinstance(v, yaml.MappingNode):  # a pose per robot
                spots += [(key, t) for _, t in v.value]
    objects = top.get("objects")
    if isinstance(objects, yaml.MappingNode):
        for _, obj in objects.value:
            if isinstance(obj, yaml.MappingNode):
                spots += [(k.value, v) for k, v in obj.value if getattr(k, "value", None) in ("pose", "at")]
    out = []
    seen: set[int] = set()
    for key, node in spots:
        if not isinstance(node, yaml.ScalarNode) or node.tag != "tag:yaml.org,2002:str" or id(node) in seen:
            continue  # an alias (*p) is the anchored node itself: its one span is rewritten once
        seen.add(id(node))
        start, end = node.start_mark.index, node.end_mark.index
        props = re.match(r"(?:[&!]\S*\s+)+", text[start:end])  # an anchor (&spot) or a tag stays
        start += props.end() if props else 0
        line = node.start_mark.line + 1
        try:
            out.append(Found(path, line, key, node.value, yaml_text(scene_value(key, node.value)), start, end))
        except CannotConvert as e:
            out.append(Found(path, line, key, node.value, "", start, end, str(e)))
    return out


def is_yaml(path: Path) -> bool:
    return path.suffix in (".yaml", ".yml")


# --- the library function ------------------------------------------------------------------
def find_old_forms(path: Path, text: str | None = None, *, chains: Chains | None = None,
                   iri_of: Callable[[str, str], str] | None = None) -> list[Found]:
    """Every old text form in one file, in file order, each with its new form (or why there is none).

    :param chains: the joint names of the chain a ``pc:home`` belongs to (:func:`kb.migrate_check.chains_for`).
    :param iri_of: the IRI a reference's name stands for (default: ``p:`` names, ``prefix.local`` for a
        prefix the file declares, bodies in :data:`kb.typedform.BODY`).
    """
    text = path.read_text(encoding="utf-8") if text is None else text
    if is_yaml(path):
        return _yaml_found(path, text)
    return _turtle_found(path, text, chains, iri_of or _default_iri(_prefixes(_tokens(text))))


def rewrite(text: str, found: Sequence[Found]) -> str:
    """``text`` with each convertible old form's span replaced by its new form."""
    out = []
    pos = 0
    for f in sorted((f for f in found if f.new), key=lambda f: f.start):
        out += [text[pos:f.start], f.new]
        pos = f.end
    return "".join(out) + text[pos:]


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in its folder and a rename (keeps the mode)."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".migrate")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
            f.write(text)
        os.chmod(tmp, path.stat().st_mode & 0o7777)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def migrate(paths: Sequence[str | Path], *, check: bool = False, verify: bool = True,
            progress: Callable[[str], Any] | None = None,
            rewriter: Callable[[str, Sequence[Found]], str] | None = None) -> MigrationReport:
    """Rewrite the old text forms of the files in ``paths`` (files or folders) in place.

    Files are checked in groups that load together (:func:`kb.migrate_check.groups`); a file whose
    knowledge would read differently is refused (:class:`MigrateError` in the report) and left as it was.

    :param check: only find the old forms (nothing is written).
    :param verify: compare the knowledge before and after.
    :param rewriter: how the new text is made from the old and its old forms (:func:`rewrite`; another one
        only to check that the comparison refuses a rewrite that changes the knowledge).
    """
    from .migrate_check import Context, groups

    report = MigrationReport()
    for group in groups(migration_files(paths)):
        ctx = Context(group, verify=verify and not check)
        for path in group.files:
            try:
                text = path.read_text(encoding="utf-8")
            except UnicodeDecodeError:
                report.skipped.append((path, "not UTF-8 text"))
                continue
            except OSError as e:
                report.refused.append(MigrateError(f"cannot read: {e.strerror or e}", path=path, kind="unreadable"))
                continue
            found = find_old_forms(path, text, chains=ctx.chains(path), iri_of=ctx.iri_of(path, text))
            report.found += found
            if not check and any(f.new for f in found):
                ctx.stage(path, text, (rewriter or rewrite)(text, found), found)
        if check:
            continue
        if progress is not None and ctx.staged:
            progress(f"checking {len(ctx.staged)} file(s) with {group.label} ...")
        for path, new_text, problem in ctx.verified():
            if problem is not None:
                report.refused.append(MigrateError(problem, path=path, kind="changed"))
                continue
            write_atomic(path, new_text)
            report.written.append(path)
    return report


# --- Turtle and YAML inside other text (tests, documentation) ----------------------------------
_EMBEDDED_TTL = re.compile(r'pc:(' + "|".join(sorted((*TERMS, *REFERENCES), key=len, reverse=True))
                           + r')(\s+)(\\?")([^"\\\n{}]*)(\\?")')
_ON_PURPOSE = re.compile(r"old (text )?form", re.I)
_EMBEDDED_YAML = re.compile(r'(?<![\w-])(pose|at|robot_pose)(:\s*)(\\?["\'])([-+0-9. ,eE]+)(\3)')


def migrate_embedded(path: Path, text: str) -> tuple[str, list[Found]]:
    """Old forms written inside other text (a Turtle or YAML snippet in a Python test or a Markdown page).

    Matched line by line (``pc:size "0.1 0.2 0.3"``, ``at: "0.6 -0.2"``, quotes escaped or not); inside a
    line with ``{{`` (a Python format string) the new YAML braces are doubled. A home configuration needs
    its chain's joints and is left (reported). A line that says "old form" or "old text form" shows the old
    form on purpose and is kept. Nothing is checked: review the result.
    """
    out_lines, found = [], []
    for n, line in enumerate(text.split("\n"), 1):
        if _ON_PURPOSE.search(line):
            out_lines.append(line)
            continue
        def turtle(m: re.Match[str]) -> str:
            term, old = m.group(1), m.group(4)
            try:
                if term == "home":
                    raise CannotConvert(f"pc:home {old!r}: the joints of its chain are not known here")
                new = _new_turtle(term, old, "", 0, {"p": OBJ}, None, _default_iri({"p": OBJ}))
            except CannotConvert as e:
                found.append(Found(path, n, term, old, "", m.start(), m.end(), str(e)))
                return m.group(0)
            found.append(Found(path, n, term, old, new, m.start(), m.end()))
            return f"pc:{term}{m.group(2)}{new}"

        def scene(m: re.Match[str]) -> str:
            try:
                new = yaml_text(scene_value(m.group(1), m.group(4)))
            except CannotConvert as e:
                found.append(Found(path, n, m.group(1), m.group(4), "", m.start(), m.end(), str(e)))
                return m.group(0)
            if "{{" in line or "}}" in line:
                new = "{" + new + "}"
            found.append(Found(path, n, m.group(1), m.group(4), new, m.start(), m.end()))
            return f"{m.group(1)}{m.group(2)}{new}"

        out_lines.append(_EMBEDDED_YAML.sub(scene, _EMBEDDED_TTL.sub(turtle, line)))
    return "\n".join(out_lines), found
