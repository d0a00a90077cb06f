"""Substitution by properties: objects of other classes offered for a template's parameter.

When the world holds no instance of a parameter's type, a template would be
left out of the domain ("no _hammer in the world"). If the template states
property needs for that parameter (``pc:needs``, :mod:`kb.substitutes`), every
world object that

* can stand where the header uses the parameter (the predicates' own
  parameter types: ``(bound ?h ?m)`` takes any ``_object``),
* meets every property need of the parameter (its class's values, inherited
  as the kb gives them), and
* meets every ``pc:requires`` of the parameter (a grasp set for the hand of
  ``?m``, task frames: :mod:`reasoner.requirements`)

is offered to the planner as a **substitute**: the template's action enters the
domain under its own name with the parameter widened to the header's types
and a static guard ``(<template>-substitute ?h)`` that holds for the accepted
objects only. The plan then reads ``_hammer.knock stone nail right_arm``, and
grounding runs the template's body on the stone: its own geometry and grasps.
Every object the header admits but that fails a need is *refused*, with the
need that fails as data (:class:`kb.substitutes.NeedCheck`).

Only when no object of the type is present: a hammer in the world is used as
a hammer, and nothing stands in for it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from kb import KnowledgeBase
from kb.substitutes import NeedCheck, check_needs, property_needs

from .pddl import Action, And, Atom, Predicate
from .templates import Template

if TYPE_CHECKING:
    from .templates import LintIssue

__all__ = ["Candidate", "Substitution", "lint_needs", "offer", "substitute_action"]


@dataclass(frozen=True)
class Candidate:
    """One world object considered for a parameter: how it fares against each need and requirement."""

    obj: str
    cls: str
    checks: tuple[NeedCheck, ...]
    #: requirements (``pc:requires``) of the parameter it does not meet: ``(kind, why)``
    unmet: tuple[tuple[str, str], ...] = ()

    @property
    def ok(self) -> bool:
        """Whether it meets every need and requirement."""
        return all(c.ok for c in self.checks) and not self.unmet

    @property
    def failing(self) -> tuple[NeedCheck, ...]:
        """The needs it fails."""
        return tuple(c for c in self.checks if not c.ok)

    def text(self) -> str:
        """``stone: pc:mass 0.73 kg >= 0.3 kg, ...`` or what fails."""
        if self.ok:
            return f"{self.obj} ({self.cls}): " + ", ".join(c.text() for c in self.checks)
        parts = [c.text() for c in self.failing] + [why for _, why in self.unmet]
        return f"{self.obj} ({self.cls}) refused: " + "; ".join(parts)


@dataclass(frozen=True)
class Substitution:
    """What was offered for one parameter of one template, and what was refused."""

    template: str
    parameter: str
    stands_for: str  # the parameter's type, of which the world has no instance
    widened_to: str  # the type the substituting action gives the parameter
    accepted: tuple[Candidate, ...]
    refused: tuple[Candidate, ...]

    def lines(self) -> list[str]:
        """Sentences for people: one per accepted and refused object."""
        head = f"no {self.stands_for} in the world: {self.template} {self.parameter}"
        out = [f"{head}: {c.obj} substitutes for {self.stands_for} ({', '.join(x.text() for x in c.checks)})"
               for c in self.accepted]
        out += [f"{head}: {c.text()}" for c in self.refused]
        return out

    def to_json(self) -> dict[str, object]:
        """As data: every candidate with each need's property, value, bound and verdict."""
        def cand(c: Candidate) -> dict[str, object]:
            return {"object": c.obj, "class": c.cls, "ok": c.ok,
                    "needs": [{"property": x.need.prop, "comparison": x.need.comparison, "value": x.need.value,
                               "have": x.have, "kind": x.kind} for x in c.checks],
                    "requirements": [{"kind": k, "why": w} for k, w in c.unmet]}
        return {"template": self.template, "parameter": self.parameter, "stands_for": self.stands_for,
                "widened_to": self.widened_to, "accepted": [cand(c) for c in self.accepted],
                "refused": [cand(c) for c in self.refused]}


def _header_types(template: Template, var: str, preds: dict[str, Predicate]) -> list[str]:
    """The types the header's predicates give ``var`` (where it appears as an argument)."""
    out = []
    for atom in (*template.action.precondition.atoms(), *template.action.effect.atoms()):
        p = preds.get(atom.pred)
        if p is None:
            continue
        out += [p.types[i] for i, a in enumerate(atom.args) if a == var and i < len(p.types)]
    return out


def offer(kb: KnowledgeBase, template: Template, var: str, preds: dict[str, Predicate],
          classes: dict[str, str]) -> Substitution | None:
    """The substitutes for parameter ``var`` of ``template`` among the world's objects (``None`` if the
    template states no property needs for it)."""
    from .templates import _memo

    needs = [n for n in _memo(kb, "property_needs", lambda: property_needs(kb))
             if n.template == template.name and n.parameter == var]
    if not needs:
        return None
    from .requirements import read_requirements, unmet as unmet_requirement

    params = dict(template.action.params)
    bases = [t for t in _header_types(template, var, preds) if t in kb.classes]
    # the most specific of the header's types (they lie on one chain when the header type-checks)
    widened = max(bases, key=lambda t: len(kb.ancestors(t)), default=None)
    reqs = [r for r in _memo(kb, "requirements", lambda: read_requirements(kb)[0]) if r.template == template.name and r.parameter == var]
    accepted: list[Candidate] = []
    refused: list[Candidate] = []
    verdicts: dict[str, tuple[tuple[NeedCheck, ...], tuple[tuple[str, str], ...]]] = {}  # per class, once
    for obj, cls in sorted(classes.items()):
        if cls not in kb.classes or kb.is_subclass(cls, params[var]):
            continue
        if any(not kb.is_subclass(cls, b) for b in bases):
            continue  # the header could not take it (a manipulator, a content)
        if cls not in verdicts:
            checks = tuple(check_needs(kb, cls, needs))
            unmet = []
            if all(c.ok for c in checks):  # requirements (grasps for the hand) only for what meets the needs
                for r in reqs:
                    why = unmet_requirement(kb, cls, r, template)
                    if why is not None:
                        unmet.append((r.key, f"{r.describe()}: {why}"))
            verdicts[cls] = (checks, tuple(unmet))
        cand = Candidate(obj, cls, *verdicts[cls])
        (accepted if cand.ok else refused).append(cand)
    return Substitution(template.name, var, params[var], widened or "object", tuple(accepted), tuple(refused))


def guard_name(template: str) -> str:
    """The static guard predicate of a substituting action."""
    return f"{template}-substitute"


def substitute_action(template: Template, subs: list[Substitution]) -> tuple[Action, list[Predicate], set[Atom]]:
    """The template's action with each substituted parameter widened and guarded by its accepted objects."""
    widened = {s.parameter: s.widened_to for s in subs}
    params = tuple((v, widened.get(v, t)) for v, t in template.action.params)
    guards = [Atom(guard_name(template.name), tuple(s.parameter for s in subs))]
    pred = Predicate(guard_name(template.name), tuple((s.parameter, s.widened_to) for s in subs))
    init: set[Atom] = set()
    if len(subs) == 1:
        init = {Atom(pred.name, (c.obj,)) for c in subs[0].accepted}
    else:  # every combination of the accepted objects
        from itertools import product

        init = {Atom(pred.name, tuple(c.obj for c in combo)) for combo in product(*(s.accepted for s in subs))}
    action = Action(template.action.name, params, And(*template.action.precondition.parts, *guards),
                    template.action.effect)
    return action, [pred], init


def lint_needs(kb: KnowledgeBase, templates: list[Template]) -> list["LintIssue"]:
    """The property needs' problems, as lint issues at their file and line: a need that does not read
    (``bad_need``), one about a parameter the header lacks (``bad_need``), and a physical class of the
    parameter's own type that fails its template's need (a warning, ``own_class_fails_need``: the
    template's own objects would not qualify as substitutes of themselves)."""
    from kb.errors import OntologyError

    from .requirements import bound
    from .templates import LintIssue

    try:
        needs = property_needs(kb)
    except OntologyError as e:
        return [LintIssue(Path(e.path) if e.path else None, e.line, "pc:needs", e.message, kind="bad_need")]
    issues: list[LintIssue] = []
    for n, _, params in bound(needs, templates, "pc:needs", "bad_need", issues):
        for cls in kb.subclasses(params[n.parameter]) if params[n.parameter] in kb.classes else []:
            if cls.startswith("_"):
                continue
            (check,) = check_needs(kb, cls, [n])
            if not check.ok:
                issues.append(LintIssue(n.file, n.line, f"template {n.template}",
                                        f"its own class {cls} fails {n.describe()}: {check.text()}",
                                        kind="own_class_fails_need", severity="warning"))
    return issues
