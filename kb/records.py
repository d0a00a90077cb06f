"""Plain records the knowledge base hands out: where a value came from, templates, predicates
(robots: :mod:`kb.robots`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .errors import where

__all__ = ["PredicateRecord", "PropSource", "TemplateRecord", "TemplateUse"]


@dataclass(frozen=True)
class PropSource:
    """Where an effective property value was defined: the class, its file and line.

    ``note`` says how a value was obtained when it is not written literally
    (``derived from pc:shape`` for a footprint computed from the shapes).
    """

    cls: str
    file: Path | None
    line: int | None
    note: str = ""

    def __str__(self) -> str:
        text = f"{where(self.file, self.line)} ({self.cls})"
        return f"{text}, {self.note}" if self.note else text


@dataclass(frozen=True)
class TemplateRecord:
    """An action template as the ontology states it (the header is parsed by the reasoner)."""

    name: str  # "_object.pick"
    owner: str  # "_object"
    action: str  # "pick"
    body: str  # registered body name
    header: str
    file: Path | None
    line: int | None  # line of the pc:header statement
    header_line: int | None  # line where the header text starts (for PDDL positions)


@dataclass(frozen=True)
class TemplateUse:
    """A template as seen from one class: ``own``, ``inherited`` or ``overridden``.

    A class's template overrides an ancestor's template with the same action
    name; ``overrides`` names those it hides, ``overridden_by`` the template
    that hides this one.
    """

    template: TemplateRecord
    status: str  # "own" | "inherited" | "overridden"
    overrides: tuple[str, ...] = ()
    overridden_by: str | None = None


@dataclass(frozen=True)
class PredicateRecord:
    """A symbolic predicate declared with ``pc:predicate`` on an OWL property."""

    name: str
    signature: str
    forbids: tuple[str, ...]
    file: Path | None
    line: int | None
