"""Action templates: headers parsed from the ontology, bodies resolved from the registry.

A template is stored with the functional object class that owns it
(``pc:templateOf``); its header is PDDL, parsed here with the real parser of
:mod:`reasoner.pddl`; its body is a *name* resolved only among the bodies the
installed code registers (:mod:`grounding.bodies`). :func:`lint` reports every
problem with the file and line of the triple that holds the header.
"""

from __future__ import annotations

import re
import weakref
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, TypeVar

from kb import KnowledgeBase, TemplateRecord
from kb.errors import DomainError, TemplateError
from kb.ontology import closest

from .pddl import Action, HeaderError, Predicate, Type, check_action, parse_action_header, parse_domain

ROOT_TYPE = "object"

__all__ = ["LintIssue", "ROOT_TYPE", "Template", "lint", "load_templates", "mentioned_types", "ontology_predicates",
           "ontology_types", "parse_template", "shape_issues"]

_T = TypeVar("_T")
#: per knowledge base: (generation, {what: value}); dropped with the kb, invalidated when its ontology changes
_MEMO: "weakref.WeakKeyDictionary[KnowledgeBase, tuple[int, dict[str, Any]]]" = weakref.WeakKeyDictionary()


def _memo(kb: KnowledgeBase, what: str, compute: Callable[[], _T]) -> _T:
    """``compute()`` once per knowledge base and ontology generation."""
    gen, values = _MEMO.get(kb, (-1, {}))
    if gen != kb.generation:
        values = {}
        _MEMO[kb] = (kb.generation, values)
    if what not in values:
        values[what] = compute()
    return values[what]  # type: ignore[no-any-return]


@dataclass(frozen=True)
class Template:
    """A parsed action template: its PDDL action and the name of its body."""

    name: str  # "_object.pick" — also the PDDL action name
    owner: str  # "_object"
    action_name: str  # "pick"
    body: str  # registered body name
    action: Action
    file: Path | None
    line: int | None

    @property
    def self_param(self) -> tuple[str, str]:
        """The parameter standing for the owning object (the first one of the owner's type)."""
        return self.action.params[0]


@dataclass(frozen=True)
class LintIssue:
    """One problem of one template (or predicate), located in its ontology file."""

    file: Path | None
    line: int | None
    subject: str
    message: str
    kind: str = ""  # what is wrong, for callers (``missing_task_frame``, ...; empty for header problems)
    severity: str = "error"  # "error" fails lint; "warning" (a class that cannot take part) does not

    def __str__(self) -> str:
        from kb.errors import where

        note = "warning: " if self.severity == "warning" else ""
        return f"{where(self.file, self.line)}: {note}{self.subject}: {self.message}"


def ontology_types(kb: KnowledgeBase) -> tuple[Type, ...]:
    """Every OWL class of the object namespace as a PDDL type (``child - parent``).

    A class with several superclasses appears once per parent (a :class:`TypeHierarchy` over
    these types knows every parent; a PDDL domain keeps one and encodes the others,
    :mod:`reasoner.domain`).
    """
    return _memo(kb, "types", lambda: _types(kb))


def _types(kb: KnowledgeBase) -> tuple[Type, ...]:
    out: list[Type] = []
    for name, info in sorted(kb.classes.items()):
        out.extend(Type(name, parent) for parent in info.parents or (None,))
    return tuple(out)


_NAME = re.compile(r"[A-Za-z_][\w.\-]*")


def mentioned_types(types: tuple[Type, ...], text: str) -> tuple[Type, ...]:
    """The types whose names occur in ``text``, with their ancestors, in the order of ``types``.

    Parsing a header or signature needs only these; handing the parser every class of a deep
    hierarchy made each parse cost as much as the whole ontology (see ``bench/kb_bench.py``).
    """
    parents: dict[str, list[str]] = {}
    for t in types:
        parents.setdefault(t.name, []).extend([t.parent] if t.parent else [])
    keep: set[str] = set()
    todo = [w for w in set(_NAME.findall(text)) if w in parents]
    while todo:
        word = todo.pop()
        if word not in keep:
            keep.add(word)
            todo.extend(parents[word])
    return tuple(t for t in types if t.name in keep)


def ontology_predicates(kb: KnowledgeBase) -> tuple[Predicate, ...]:
    """The declared predicates, each signature parsed by the real PDDL parser (bad ones left out)."""
    return _memo(kb, "predicates", lambda: _predicates(kb))[0]


def _predicates(kb: KnowledgeBase) -> tuple[tuple[Predicate, ...], list[LintIssue]]:
    types = ontology_types(kb)
    preds: list[Predicate] = []
    issues: list[LintIssue] = []
    for rec in kb.predicates():
        # The parser needs only the names the signature uses, declared flat: the ``pddl`` package's
        # type-cycle check walks every chain with a quadratic cost (minutes for a 3000-level hierarchy).
        type_text = " ".join(dict.fromkeys(t.name for t in mentioned_types(types, rec.signature))) + f" - {ROOT_TYPE}"
        text = (f"(define (domain signature) (:requirements :strips :typing)\n(:types {type_text})\n"
                f"(:predicates {rec.signature}))")
        try:
            dom = parse_domain(text)
        except DomainError as e:
            issues.append(LintIssue(rec.file, rec.line, f"predicate {rec.name}",
                                    f"signature {rec.signature!r} does not parse: "
                                    f"{_explain(getattr(e, 'detail', str(e)), types, ())}"))
            continue
        if len(dom.predicates) != 1 or dom.predicates[0].name != rec.name:
            issues.append(LintIssue(rec.file, rec.line, f"predicate {rec.name}",
                                    f"signature {rec.signature!r} must declare exactly the predicate {rec.name}"))
            continue
        preds.append(dom.predicates[0])
    return tuple(preds), issues


_UNKNOWN_TYPE = re.compile(r"types \[([^\]]*)\] of term Variable\((\w+)\) are not in available types \{.*?\}")
_UNDECLARED = re.compile(r"undeclared predicate '([^']+)'")


def _explain(detail: str, types: tuple[Type, ...], preds: tuple[Predicate, ...]) -> str:
    """The parser's words, with unknown names as such and the closest known one."""
    type_names = [t.name for t in types]

    def unknown_type(m: re.Match[str]) -> str:
        names = re.findall(r"'([^']+)'", m.group(1))
        return "; ".join(f"parameter ?{m.group(2)} has unknown type {n!r}{closest(n, type_names)}" for n in names)

    detail = _UNKNOWN_TYPE.sub(unknown_type, detail)
    return _UNDECLARED.sub(lambda m: m.group(0) + closest(m.group(1), [p.name for p in preds]), detail)


def parse_template(rec: TemplateRecord, types: tuple[Type, ...], preds: tuple[Predicate, ...]) -> Template:
    """Parse one template's header and check it against the ontology's types and predicates.

    :raises TemplateError: at the file and line of the problem: the line within the header for a
        syntax error, an unknown type or predicate, a wrong arity or an argument of the wrong type;
        the ``pc:header`` line for a first parameter that is not of the owning class
    """
    # what the header and the predicates name, with their ancestors: enough to parse and check the header
    near = mentioned_types(types, rec.header + " " + " ".join(t for p in preds for _, t in p.params))
    try:
        action = parse_action_header(rec.name, rec.header, types=near, predicates=preds)
    except HeaderError as e:
        start = rec.header_line or rec.line
        line = start + e.text_line - 1 if start and e.text_line else start
        col = f" at column {e.text_column}" if e.text_column else ""
        try:  # a syntax error, or a header that parses but does not fit the ontology?
            parse_action_header(rec.name, rec.header, types=near, predicates=preds, check=False)
            what = "header"
        except HeaderError:
            what = "header does not parse"
        raise TemplateError(f"template {rec.name}: {what}{col}: {_explain(e.detail, types, preds)}",
                            path=rec.file, line=line) from None
    if not action.params:
        raise TemplateError(f"template {rec.name}: header has no parameters", path=rec.file, line=rec.line)
    first_type = action.params[0][1]
    if first_type != rec.owner:
        raise TemplateError(f"template {rec.name}: its first parameter must be of the owning class "
                            f"{rec.owner!r}, not {first_type!r}", path=rec.file, line=rec.line)
    return Template(rec.name, rec.owner, rec.action, rec.body, action, rec.file, rec.line)


def load_templates(kb: KnowledgeBase) -> list[Template]:
    """All templates of the ontology, parsed and with resolvable bodies; the first problem raises.

    :raises TemplateError: located at the file and line of the offending statement
    """
    return list(_memo(kb, "templates", lambda: _load(kb)))


def _load(kb: KnowledgeBase) -> tuple[Template, ...]:
    from grounding.bodies import resolve

    types = ontology_types(kb)
    preds = ontology_predicates(kb)
    out = []
    for rec in kb.templates():
        t = parse_template(rec, types, preds)
        resolve(rec.body, template=rec.name, path=rec.file, line=_body_line(kb, rec))
        out.append(t)
    return tuple(out)


def _body_line(kb: KnowledgeBase, rec: TemplateRecord) -> int | None:
    from kb.locate import statement_line

    return statement_line(rec.file, kb.names.curie(rec.name), "pc:body") if rec.file else rec.line


def lint(kb: KnowledgeBase, *, world: bool = False) -> list[LintIssue]:
    """Every problem of every template and predicate signature, every unmet template requirement, and every
    property need that does not read or that the template's own classes fail (:mod:`reasoner.substitution`).

    :param world: check requirements for the classes of the world's instances (a scene is loaded)
        instead of every physical class (:mod:`reasoner.requirements`).
    """
    from grounding.bodies import resolve

    from .requirements import check_requirements
    from .substitution import lint_needs

    types = ontology_types(kb)
    preds, issues = _predicates(kb)
    parsed: list[Template] = []
    for rec in kb.templates():
        try:
            t = parse_template(rec, types, preds)
            parsed.append(t)
            extra = check_action(t.action, types, preds)
            for msg in extra:
                issues.append(LintIssue(rec.file, rec.line, f"template {rec.name}", msg))
        except TemplateError as e:
            issues.append(LintIssue(Path(e.path) if e.path else None, e.line, f"template {rec.name}",
                                    e.message.split(": ", 1)[-1] if e.message.startswith("template") else e.message))
        if not rec.body:
            issues.append(LintIssue(rec.file, rec.line, f"template {rec.name}", "has no pc:body"))
        else:
            try:
                resolve(rec.body, template=rec.name)
            except TemplateError as e:
                issues.append(LintIssue(rec.file, _body_line(kb, rec), f"template {rec.name}",
                                        e.message.split(": ", 1)[-1]))
    issues.extend(check_requirements(kb, parsed, world=world))
    issues.extend(lint_needs(kb, parsed))
    issues.extend(robot_issues(kb))
    return sorted(issues, key=lambda i: (str(i.file), i.line or 0))


def shape_issues(extra: list[Path]) -> list[LintIssue]:
    """Every statement of the ontology files (the packaged folder and ``extra``) that does not fit the SHACL
    shapes (:mod:`kb.shacl`), as lint issues with the shape's kind, at the file and line of the statement.

    Text where a typed node belongs (kind ``text_form``) is left to the readers, which refuse the old text
    form at its line with the new form computed from the old value (docs/typed-knowledge.md).
    """
    from kb.ontology import ontology_dirs, ontology_files
    from kb.shacl import validate_files

    return [LintIssue(v.file, v.line, v.subject, f"{v.message} [{v.kind}]", kind=v.kind)
            for v in validate_files(ontology_files(ontology_dirs(extra))) if v.kind != "text_form"]


def robot_issues(kb: KnowledgeBase) -> list[LintIssue]:
    """Every problem of every robot of the kb (:func:`grounding.robots.check.lint_robots`), as lint issues."""
    from grounding.robots.check import lint_robots

    out = []
    for e in lint_robots(kb):
        subject = f"robot {e.robot}"
        message = e.message[len(subject):].lstrip(":, ") if e.message.startswith(subject) else e.message
        out.append(LintIssue(Path(e.path) if e.path else None, e.line, subject, message, kind=e.kind,
                             severity=e.severity))
    return out
