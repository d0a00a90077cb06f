"""Parse PDDL text into the model with a real PDDL parser: the PyPI ``pddl`` package.

Why this parser and not Fast Downward's translator parser: ``pddl`` is a Lark
LALR parser over the published PDDL grammar, so a syntax error comes with the
line and column and the tokens it expected, and its transformer checks the type
hierarchy. Fast Downward's Lisp reader reports neither line nor column, exits
the process on some errors, and normalizes the task (adds ``=``, compiles
types into predicates) before one could convert it back.

How it is wired (:mod:`reasoner.pddl.bridge`): the text is name-mapped (:func:`reasoner.pddl.names.map_text`,
because ``pddl`` rejects ``_object`` and ``_object.pick``), parsed with the
``pddl`` grammar into a Lark tree with positions, checked for the subset
pragmata supports (conjunctions of atoms and negated atoms, ``:strips``,
``:typing``, ``:negative-preconditions``; everything else is rejected at its
position), transformed with ``pddl``'s own transformers, and converted to the
model with names decoded. Every position is mapped back to the text the
caller gave. A header or a goal is parsed inside a generated domain or problem
that declares the given types, predicates and objects; its positions are
reported relative to the header or goal text.

Errors are :class:`DomainTextError` (a :class:`kb.errors.DomainError`) for
domains, problems and goals and :class:`HeaderError` (a
:class:`kb.errors.TemplateError`) for action headers. Both carry
``text_line`` / ``text_column`` (1-based, within the given text, ``None`` if
unknown) and ``detail`` (what the parser said) so that a caller can add the
offset of the text in its file.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from functools import lru_cache
from typing import Any

from kb.errors import DomainError, TemplateError

from .bridge import Located, conjunction, first_quoted_offset, params, parse_tree, to_domain, to_problem
from .checks import ground_atom_issues
from .model import SUPPORTED_REQUIREMENTS, Action, And, Atom, Domain, Predicate, Problem, Type, TypeHierarchy, action_issues
from .names import find_token, name_problem, position_of
from .text import format_domain, format_problem


class DomainTextError(DomainError):
    """A domain, problem or goal text that does not parse or does not fit.

    :param message: the full message (position, detail and the offending line)
    :param text_line: 1-based line within the parsed text, or ``None``
    :param text_column: 1-based column within the parsed text, or ``None``
    :param detail: what the parser or checker said
    """

    def __init__(self, message: str, *, text_line: int | None, text_column: int | None, detail: str) -> None:
        super().__init__(message)
        self.text_line = text_line
        self.text_column = text_column
        self.detail = detail


class HeaderError(TemplateError):
    """An action template header that does not parse or does not fit.

    ``path``/``line`` are unset (the header text has no file); the caller adds
    them: ``TemplateError(e.message, path=f, line=start + e.text_line - 1)``.
    """

    def __init__(self, message: str, *, text_line: int | None, text_column: int | None, detail: str) -> None:
        super().__init__(message)
        self.text_line = text_line
        self.text_column = text_column
        self.detail = detail


# --------------------------------------------------------------------------- errors

def _message(what: str, text: str, offset: int | None, detail: str) -> tuple[str, int | None, int | None]:
    """The message (position, detail, the offending line with a caret), line and column."""
    if offset is None:
        return f"{what}: {detail}", None, None
    line, column = position_of(text, offset)
    source = text.splitlines()[line - 1] if text.splitlines()[line - 1: line] else ""
    caret = " " * (column - 1) + "^"
    return (
        f"{what}: line {line}, column {column}: {detail}\n    {source}\n    {caret}",
        line,
        column,
    )


def _domain_error(what: str, text: str, offset: int | None, detail: str) -> DomainTextError:
    msg, line, col = _message(what, text, offset, detail)
    return DomainTextError(msg, text_line=line, text_column=col, detail=detail)


def _atom_offset(text: str, atom: Atom, *, start: int = 0) -> int | None:
    parts = [re.escape(atom.pred), *(re.escape(a) + r"(?![A-Za-z0-9_.\-])" for a in atom.args)]
    pattern = r"\(\s*" + r"\s+".join(parts) + r"\s*\)"
    match = re.compile(pattern).search(text, start)
    return None if match is None else match.start()


def _convert(what: str, text: str, build: Any, value: Any) -> Any:
    try:
        return build(value)
    except DomainError as exc:
        detail = str(exc)
        if "requirements" in detail and ":requirements" in text:
            offset: int | None = text.index(":requirements")
        else:
            offset = _mentioned_offset(detail, text)
        raise _domain_error(what, text, offset, detail) from exc


# --------------------------------------------------------------------------- public

def parse_domain(text: str) -> Domain:
    """Parse a PDDL domain.

    :raises DomainTextError: on a syntax error, an unsupported construct, or a
        domain the model rejects (undeclared predicate, wrong arity, ...)
    """
    try:
        parsed, _ = parse_tree(text, "domain")
    except Located as exc:
        raise _domain_error("PDDL domain", text, exc.offset, exc.detail) from exc
    domain: Domain = _convert("PDDL domain", text, to_domain, parsed)
    return domain


def parse_problem(text: str, *, domain: Domain | None = None) -> Problem:
    """Parse a PDDL problem; with ``domain``, also check it against the domain.

    :raises DomainTextError: on a syntax error, an unsupported construct, or
        (with ``domain``) undeclared predicates, objects or types that do not fit
    """
    try:
        parsed, _ = parse_tree(text, "problem")
    except Located as exc:
        raise _domain_error("PDDL problem", text, exc.offset, exc.detail) from exc
    problem: Problem = _convert("PDDL problem", text, to_problem, parsed)
    if domain is not None:
        if problem.domain_name != domain.name:
            detail = f"problem is for domain {problem.domain_name!r}, not {domain.name!r}"
            raise _domain_error("PDDL problem", text, find_token(text, problem.domain_name), detail)
        for obj, typ in problem.objects:
            if not domain.hierarchy.known(typ):
                raise _domain_error("PDDL problem", text, find_token(text, typ), f"object {obj!r} has unknown type {typ!r}")
        goal_start = text.find(":goal")
        for section, atoms, start in (
            ("init", sorted(problem.init, key=str), 0),
            ("goal", problem.goal.atoms(), max(goal_start, 0)),
        ):
            for atom in atoms:
                issues = ground_atom_issues(atom, domain.predicate_map, problem.object_types, domain.hierarchy, where=section)
                if issues:
                    raise _domain_error("PDDL problem", text, _atom_offset(text, atom, start=start), "; ".join(issues))
    return problem


def _check_balance(text: str) -> tuple[str, int] | None:
    """Unbalanced parentheses, at the stray ``)`` or the first ``(`` never closed."""
    opened: list[int] = []
    in_comment = False
    for i, ch in enumerate(text):
        if in_comment:
            in_comment = ch != "\n"
        elif ch == ";":
            in_comment = True
        elif ch == "(":
            opened.append(i)
        elif ch == ")":
            if not opened:
                return "unbalanced ')': it has no matching '('", i
            opened.pop()
    if opened:
        return f"'(' is never closed ({len(opened)} unclosed)", opened[0]
    return None


def _parse_embedded(prefix: str, text: str, start: str, fail: Any) -> Any:
    """Parse ``text`` placed after ``prefix`` inside a generated domain or problem.

    Errors are raised through ``fail(detail, offset)`` with the offset mapped
    back into ``text`` (the end of ``text`` when the parser only noticed later,
    ``None`` when the error lies in the generated part).
    """
    try:
        parsed, _ = parse_tree(prefix + text + "\n  )\n)\n", start)
    except Located as exc:
        offset = None if exc.offset is None else exc.offset - len(prefix)
        if offset is not None and not 0 <= offset <= len(text):
            offset = len(text) if offset > len(text) else None
        raise fail(exc.detail, offset) from exc
    return parsed


def parse_action_header(
    name: str,
    header_text: str,
    *,
    types: Iterable[Type],
    predicates: Iterable[Predicate],
    check: bool = True,
) -> Action:
    """Parse the header of an action template (``:parameters ... :precondition ... :effect ...``).

    :param name: the action's name, e.g. ``_object.pick``
    :param header_text: the header as stored in the ontology
    :param types: the declared types (their hierarchy)
    :param predicates: the declared predicates
    :param check: also report what :func:`~reasoner.pddl.model.check_action` finds
    :raises HeaderError: with ``text_line``/``text_column`` within ``header_text``

    A header parses to the same action whenever its text, types and predicates are the same (the models
    are frozen), so the result is kept once per process: every knowledge base loaded in one process (a
    server, a sweep, tests) parses each unchanged header once. Errors are not kept.
    """
    return _parse_action_header(name, header_text, tuple(types), tuple(predicates), check)


@lru_cache(maxsize=1024)
def _parse_action_header(name: str, header_text: str, types: tuple[Type, ...], predicates: tuple[Predicate, ...],
                         check: bool) -> Action:
    """:func:`parse_action_header` with its declarations as tuples (the cache's key)."""
    what = f"action template {name}"

    def fail(detail: str, offset: int | None) -> HeaderError:
        msg, line, col = _message(what, header_text, offset, detail)
        return HeaderError(msg, text_line=line, text_column=col, detail=detail)

    unbalanced = _check_balance(header_text)
    if unbalanced is not None:
        raise fail(*unbalanced)
    try:
        # The parser needs the type names only; the hierarchy is checked below (action_issues). Flat, the
        # ``pddl`` package's type-cycle check (quadratic per walk up a chain) stays linear for deep hierarchies.
        flat = tuple(Type(t.name, None) for t in types)
        context = Domain("header", flat, predicates, (), frozenset(SUPPORTED_REQUIREMENTS))
    except DomainError as exc:
        raise HeaderError(f"{what}: the declared types or predicates are inconsistent: {exc}",
                          text_line=None, text_column=None, detail=str(exc)) from exc
    prefix = format_domain(context).rstrip()
    assert prefix.endswith(")")
    prefix = prefix[:-1] + f"  (:action {name}\n"
    parsed = _parse_embedded(prefix, header_text, "domain", fail)
    actions = list(parsed.actions)
    if len(actions) != 1:
        raise fail(f"expected one action, got {len(actions)}", None)
    a = actions[0]
    try:
        action = Action(name, params(a.parameters), conjunction(a.precondition), conjunction(a.effect))
    except DomainError as exc:
        raise fail(str(exc), _mentioned_offset(str(exc), header_text)) from exc
    if check:
        issues = action_issues(action, TypeHierarchy(types), {p.name: p for p in predicates})
        if issues:
            _, token = issues[0]
            own = f"action {name}: "
            detail = "; ".join(m[len(own):] if m.startswith(own) else m for m, _ in issues)
            raise fail(detail, _locate_issue(header_text, token))
    return action


def _mentioned_offset(message: str, text: str) -> int | None:
    """Where the first atom ``(p a ...)`` or quoted name of a message occurs in ``text``."""
    for written in re.findall(r"\(([^()]+)\)", message):
        words = written.split()
        if words and all(name_problem(w, variable=w.startswith("?")) is None for w in words):
            start = max(text.find(":effect") if "effect" in message else 0, 0)
            offset = _atom_offset(text, Atom(words[0], tuple(words[1:])), start=start)
            if offset is not None:
                return offset
    return first_quoted_offset(message, text)


def _locate_issue(text: str, token: str | Atom) -> int | None:
    if isinstance(token, Atom):
        start = max(text.find(":precondition"), 0)
        offset = _atom_offset(text, token, start=start)
        return offset if offset is not None else _atom_offset(text, token)
    return find_token(text, token)


def parse_goal(
    text: str,
    *,
    objects: Iterable[tuple[str, str]],
    predicates: Iterable[Predicate],
    types: Iterable[Type] | None = None,
) -> And:
    """Parse a goal such as ``(on small_bottle tray)`` or ``(and (on a t) (not (bound a m)))``.

    :param objects: the objects present, as (name, type)
    :param predicates: the declared predicates
    :param types: the type hierarchy; when given, argument types are checked too
    :raises DomainTextError: with ``text_line``/``text_column`` within ``text``
    """
    what = "goal"
    objects = tuple(objects)
    preds = {p.name: p for p in predicates}
    hierarchy = None if types is None else TypeHierarchy(tuple(types))

    def fail(detail: str, offset: int | None) -> DomainTextError:
        msg, line, col = _message(what, text, offset, detail)
        return DomainTextError(msg, text_line=line, text_column=col, detail=detail)

    if not text.strip():
        raise fail("empty goal", None)
    unbalanced = _check_balance(text)
    if unbalanced is not None:
        raise fail(*unbalanced)
    try:
        context = Problem("goal", "goal", objects)
    except DomainError as exc:
        raise fail(f"the objects are inconsistent: {exc}", None) from exc
    prefix = format_problem(context)
    prefix = prefix[: prefix.index("  (:goal")] + "  (:goal\n"
    parsed = _parse_embedded(prefix, text, "problem", fail)
    try:
        goal = conjunction(parsed.goal)
        if goal.atoms() and any(not a.is_ground for a in goal.atoms()):
            bad = next(a for a in goal.atoms() if not a.is_ground)
            raise fail(f"goal atom {bad} has a variable", _atom_offset(text, bad))
    except DomainError as exc:
        if isinstance(exc, DomainTextError):
            raise
        raise fail(str(exc), first_quoted_offset(str(exc), text)) from exc
    obj_types = dict(objects)
    for atom in goal.atoms():
        issues = ground_atom_issues(atom, preds, obj_types, hierarchy, where="goal")
        if issues:
            raise fail("; ".join(issues), _atom_offset(text, atom))
    return goal
