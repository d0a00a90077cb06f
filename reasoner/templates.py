"""Action templates: headers parsed from the ontology, bodies resolved from the registry.

A template is stored with the functional object class that owns it
(``pc:templateOf``); its header is PDDL, parsed here with the real parser of
:mod:`reasoner.pddl`; its body is a *name* resolved only among the bodies the
installed code registers (:mod:`grounding.bodies`). :func:`lint` reports every
problem with the file and line of the triple that holds the header.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from kb import KnowledgeBase, TemplateRecord
from kb.errors import DomainError, TemplateError

from .pddl import Action, HeaderError, Predicate, Type, check_action, parse_action_header, parse_domain

ROOT_TYPE = "object"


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

    def __str__(self) -> str:
        from kb.errors import where

        return f"{where(self.file, self.line)}: {self.subject}: {self.message}"


def ontology_types(kb: KnowledgeBase) -> tuple[Type, ...]:
    """Every OWL class of the object namespace as a PDDL type (``child - parent``)."""
    out = []
    for name, info in sorted(kb.classes.items()):
        parent = info.parents[0] if info.parents else None
        out.append(Type(name, parent))
    return tuple(out)


def ontology_predicates(kb: KnowledgeBase) -> tuple[Predicate, ...]:
    """The declared predicates, each signature parsed by the real PDDL parser."""
    return _predicates(kb)[0]


def _predicates(kb: KnowledgeBase) -> tuple[tuple[Predicate, ...], list[LintIssue]]:
    types = ontology_types(kb)
    type_text = " ".join(f"{t.name} - {t.parent or ROOT_TYPE}" for t in types)
    preds: list[Predicate] = []
    issues: list[LintIssue] = []
    for rec in kb.predicates():
        text = (f"(define (domain signature) (:requirements :strips :typing)\n(:types {type_text})\n"
                f"(:predicates {rec.signature}))")
        try:
            dom = parse_domain(text)
        except DomainError as e:
            issues.append(LintIssue(rec.file, rec.line, f"predicate {rec.name}",
                                    f"signature {rec.signature!r} does not parse: {getattr(e, 'detail', e)}"))
            continue
        if len(dom.predicates) != 1 or dom.predicates[0].name != rec.name:
            issues.append(LintIssue(rec.file, rec.line, f"predicate {rec.name}",
                                    f"signature {rec.signature!r} must declare exactly the predicate {rec.name}"))
            continue
        preds.append(dom.predicates[0])
    return tuple(preds), issues


def parse_template(rec: TemplateRecord, types: tuple[Type, ...], preds: tuple[Predicate, ...]) -> Template:
    """Parse one template's header; :class:`TemplateError` located at its file and line."""
    try:
        action = parse_action_header(rec.name, rec.header, types=types, predicates=preds)
    except HeaderError as e:
        line = rec.line + (e.text_line or 1) - 1 if rec.line and e.text_line else rec.line
        col = f", column {e.text_column}" if e.text_column else ""
        raise TemplateError(f"template {rec.name}: header does not parse{col}: {e.detail}",
                            path=rec.file, line=line) from None
    if not action.params:
        raise TemplateError(f"template {rec.name}: header has no parameters", path=rec.file, line=rec.line)
    first_type = action.params[0][1]
    if first_type != rec.owner:
        raise TemplateError(f"template {rec.name}: its first parameter must be of the owning class "
                            f"{rec.owner!r}, not {first_type!r}", path=rec.file, line=rec.line)
    return Template(rec.name, rec.owner, rec.action, rec.body, action, rec.file, rec.line)


def load_templates(kb: KnowledgeBase) -> list[Template]:
    """All templates of the ontology, parsed and with resolvable bodies; the first problem raises."""
    return list(_load(kb))


@lru_cache(maxsize=8)
def _cached(kb_id: int, generation: int, kb: KnowledgeBase) -> tuple[Template, ...]:
    from grounding.bodies import resolve

    types = ontology_types(kb)
    preds = ontology_predicates(kb)
    out = []
    for rec in kb.templates():
        t = parse_template(rec, types, preds)
        resolve(rec.body, template=rec.name, path=rec.file, line=_body_line(rec))
        out.append(t)
    return tuple(out)


def _load(kb: KnowledgeBase) -> tuple[Template, ...]:
    return _cached(id(kb), kb.generation, kb)


def _body_line(rec: TemplateRecord) -> int | None:
    from kb.locate import statement_line

    return statement_line(rec.file, f"p:{rec.name}", "pc:body") if rec.file else rec.line


def lint(kb: KnowledgeBase) -> list[LintIssue]:
    """Every problem of every template and predicate signature, in file order."""
    from grounding.bodies import resolve

    types = ontology_types(kb)
    preds, issues = _predicates(kb)
    for rec in kb.templates():
        try:
            t = parse_template(rec, types, preds)
            extra = check_action(t.action, types, preds)
            for msg in extra:
                issues.append(LintIssue(rec.file, rec.line, f"template {rec.name}", msg))
        except TemplateError as e:
            issues.append(LintIssue(e.path and Path(e.path), e.line, f"template {rec.name}",
                                    e.message.split(": ", 1)[-1] if e.message.startswith("template") else e.message))
        if not rec.body:
            issues.append(LintIssue(rec.file, rec.line, f"template {rec.name}", "has no pc:body"))
        else:
            try:
                resolve(rec.body, template=rec.name)
            except TemplateError as e:
                issues.append(LintIssue(rec.file, _body_line(rec), f"template {rec.name}",
                                        e.message.split(": ", 1)[-1]))
    return sorted(issues, key=lambda i: (str(i.file), i.line or 0))
