"""Portable PDDL: a task every PDDL tool accepts, and plans from other planners read back.

pragmata's names follow the paper (``_object``, ``_object.pick``); the PDDL
grammar allows only ``[a-zA-Z][a-zA-Z0-9_-]*``, and the ``pddl`` package holds
to it. :func:`portable_task` makes a task with legal names and without
negative preconditions (failure guards add them; pyperplan rejects them), so
that one text is accepted by the ``pddl`` package, pyperplan and Fast Downward:

- names: a name that already is legal stays as it is; otherwise a leading
  ``_`` becomes ``fc-`` (functional class) and each ``.`` becomes ``-``
  (``_object.pick`` -> ``fc-object-pick``); a clash with another name or a
  keyword gets a suffix ``-2``, ``-3``, ... The table is built per task, in
  sorted order, so it is deterministic; :class:`PortableNames` holds it both
  ways, and the printed files carry it in a comment block;
- negations: compiled into complement predicates (:mod:`.negation`).

:func:`read_plan` parses a plan as external planners write it (one
``(action arg ...)`` per line, ``;`` comments, any case), in portable or
pragmata names, and maps it back to pragmata's names; validate the steps
against the *original* domain and problem with :func:`.validate.check_plan`.

This is written here rather than taken from a library: the ``pddl`` package
formats and parses, but neither renames nor reads plan files.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from kb.errors import LocatedError

from .model import ROOT, Action, And, Atom, Domain, Literal, Not, Predicate, Problem, Type
from .names import KEYWORDS, is_strict
from .negation import compile_negations
from .text import format_domain, format_problem
from .validate import Step

__all__ = ["PlanFileError", "Portable", "PortableNames", "PlanLine", "format_portable_domain",
           "format_portable_problem", "portable_names", "portable_task", "read_plan", "read_plan_file"]

_ABSTRACT_PREFIX = "fc-"


class PlanFileError(LocatedError):
    """A plan file that cannot be read: ``kind`` is ``io``, ``syntax``, ``unknown_name`` or (a plan that does
    not reach the goal from the world, :func:`reasoner.solve.plan_from_file`) ``invalid``; ``column`` is 1-based."""

    def __init__(self, message: str, *, kind: str, path: str | Path | None = None, line: int | None = None,
                 column: int | None = None) -> None:
        self.kind = kind
        self.column = column
        super().__init__(message, path=path, line=line)


@dataclass(frozen=True)
class PortableNames:
    """The name table of one task: pragmata name <-> portable name (only the names that differ)."""

    to_portable: Mapping[str, str]

    @property
    def to_pragmata(self) -> dict[str, str]:
        """Portable name to pragmata name."""
        return {v: k for k, v in self.to_portable.items()}

    def portable(self, name: str) -> str:
        """The portable form of a pragmata name (itself when legal already)."""
        return self.to_portable.get(name, name)

    def pragmata(self, name: str) -> str:
        """The pragmata name of a portable one (itself when it is not in the table)."""
        return self.to_pragmata.get(name, name)


def _candidate(name: str) -> str:
    body = _ABSTRACT_PREFIX + name[1:] if name.startswith("_") else name
    body = re.sub(r"-{2,}", "-", body.replace(".", "-"))
    return body


def portable_names(names: Iterable[str]) -> PortableNames:
    """The name table for a set of pragmata names (deterministic: sorted order, legal names first)."""
    unique = sorted(set(names))
    taken = {n for n in unique if is_strict(n)}
    table: dict[str, str] = {}
    for name in unique:
        if is_strict(name):
            continue
        base = _candidate(name)
        cand, k = base, 1
        while cand in taken or cand in KEYWORDS or not is_strict(cand):
            k += 1
            cand = f"{base}-{k}"
        taken.add(cand)
        table[name] = cand
    return PortableNames(table)


@dataclass(frozen=True)
class Portable:
    """A task in portable form.

    :param domain: the domain with legal names and positive preconditions only
    :param problem: the matching problem
    :param names: the name table (pragmata -> portable)
    :param complements: pragmata predicate -> pragmata name of its complement (compiled negations)
    :param source: where the task came from (a scene file), for the comment block
    """

    domain: Domain
    problem: Problem
    names: PortableNames
    complements: Mapping[str, str]
    source: str = ""


def _task_names(domain: Domain, problem: Problem) -> set[str]:
    names = {domain.name, problem.name}
    names |= {t.name for t in domain.types}
    names |= {p.name for p in domain.predicates}
    names |= {a.name for a in domain.actions}
    names |= {o for o, _ in problem.objects}
    return names


def _variables(params: Iterable[tuple[str, str]]) -> dict[str, str]:
    out: dict[str, str] = {}
    for var, _ in params:
        body = var[1:]
        cand = body if is_strict(body) else _candidate(body)
        base, k = cand, 1
        while not is_strict(cand) or cand in out.values():
            k += 1
            cand = f"{base}-{k}"
        out[var] = "?" + cand
    return out


def portable_task(domain: Domain, problem: Problem, *, source: str = "") -> Portable:
    """Rename the task to legal PDDL names and compile its negative preconditions and goals away."""
    compiled = compile_negations(domain, problem)
    d, p = compiled.domain, compiled.problem
    names = portable_names(_task_names(d, p))
    n = names.portable

    def typ(t: str) -> str:
        return t if t == ROOT else n(t)

    def atom(a: Atom, var: Mapping[str, str]) -> Atom:
        return Atom(n(a.pred), tuple(var[x] if x in var else n(x) for x in a.args))

    def formula(f: And, var: Mapping[str, str]) -> And:
        parts: list[Literal] = [Not(atom(x.atom, var)) if isinstance(x, Not) else atom(x, var) for x in f.parts]
        return And(*parts)

    def params(ps: Iterable[tuple[str, str]], var: Mapping[str, str]) -> tuple[tuple[str, str], ...]:
        return tuple((var[v], typ(t)) for v, t in ps)

    types = tuple(Type(n(t.name), None if t.parent is None else n(t.parent)) for t in d.types)
    preds = []
    for pr in d.predicates:
        var = _variables(pr.params)
        preds.append(Predicate(n(pr.name), params(pr.params, var)))
    actions = []
    for a in d.actions:
        var = _variables(a.params)
        actions.append(Action(n(a.name), params(a.params, var), formula(a.precondition, var), formula(a.effect, var)))
    new_domain = Domain(n(d.name), types, tuple(preds), tuple(actions), d.requirements)
    new_problem = Problem(n(p.name), n(p.domain_name), tuple((n(o), typ(t)) for o, t in p.objects),
                          frozenset(atom(a, {}) for a in p.init), formula(p.goal, {}))
    return Portable(new_domain, new_problem, names, dict(compiled.complements), source)


def _comment_block(portable: Portable, what: str) -> str:
    lines = [f"; {what} in portable PDDL, written by pragmata" + (f" from {portable.source}" if portable.source else ""),
             "; legal names only; negative preconditions and goals compiled into complement predicates",
             "; names (portable = pragmata):"]
    table = sorted(portable.names.to_portable.items(), key=lambda kv: kv[1])
    lines += [f";   {port} = {prag}" for prag, port in table] or [";   (all names are pragmata's own)"]
    if portable.complements:
        lines.append("; complement predicates (portable = not pragmata):")
        for pred, comp in sorted(portable.complements.items()):
            lines.append(f";   {portable.names.portable(comp)} = (not ({pred} ...))")
    lines.append("; read a plan back: pragmata plan SCENE --from-plan PLANFILE")
    return "\n".join(lines) + "\n"


def format_portable_domain(portable: Portable) -> str:
    """The portable domain's text, with the name table as a leading comment block."""
    return _comment_block(portable, "domain") + format_domain(portable.domain)


def format_portable_problem(portable: Portable) -> str:
    """The portable problem's text, with the name table as a leading comment block."""
    return _comment_block(portable, "problem") + format_problem(portable.problem)


@dataclass(frozen=True)
class PlanLine:
    """One step read from a plan file: the step in pragmata's names and the line it was on (1-based)."""

    step: Step
    line: int
    text: str


_STEP_RE = re.compile(r"\(\s*([^()\s]+)((?:\s+[^()\s]+)*)\s*\)\s*\Z")


def read_plan(text: str, *, names: PortableNames, known: Iterable[str] = (),
              path: str | Path | None = None) -> list[PlanLine]:
    """Parse a plan file's text into steps in pragmata's names.

    Each non-blank line (after removing a ``;`` comment) must be one step
    ``(action arg ...)``; an optional ``N:`` step number in front (as some
    planners write it) is allowed. Names are case-insensitive and may be
    portable or pragmata names.

    :param names: the task's name table (:attr:`Portable.names`)
    :param known: the pragmata names of the task; a name that is neither in
        ``known`` nor a portable name raises ``unknown_name`` (empty: not checked)
    :raises PlanFileError: with the line (and column) of the first bad line
    """
    back = names.to_pragmata
    known_set = set(known)
    out: list[PlanLine] = []
    for no, raw in enumerate(text.splitlines(), start=1):
        body = raw.split(";", 1)[0].strip()
        if not body:
            continue
        body = re.sub(r"^\d+\s*:\s*", "", body)
        match = _STEP_RE.match(body)
        if match is None:
            col = raw.find(body) + 1 if body in raw else 1
            raise PlanFileError(f"expected one step '(action arg ...)', got {body!r}", kind="syntax", path=path,
                                line=no, column=col)
        tokens = [match.group(1), *match.group(2).split()]
        mapped = []
        for tok in tokens:
            low = tok.lower()
            name = back.get(low, low)
            if known_set and name not in known_set:
                col = raw.lower().find(low) + 1
                raise PlanFileError(f"unknown name {tok!r} (neither a name of this task nor its portable form)",
                                    kind="unknown_name", path=path, line=no, column=col)
            mapped.append(name)
        out.append(PlanLine((mapped[0], tuple(mapped[1:])), no, body))
    return out


def read_plan_file(path: Path, *, names: PortableNames, known: Iterable[str] = ()) -> list[PlanLine]:
    """:func:`read_plan` on a file.

    :raises PlanFileError: when the file cannot be read (``kind="io"``) or a line is bad
    """
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise PlanFileError(f"cannot read the plan file: {reason}", kind="io", path=path) from None
    return read_plan(text, names=names, known=known, path=path)
