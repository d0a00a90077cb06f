"""What an action template needs from the classes of its parameters, checked before anything runs.

A template declares its needs next to its header in the ontology::

    p:_squeeze_bottle.serve pc:requires [ pc:parameter "?s" ; pc:taskFrame "outlet" ] ,
                                         [ pc:parameter "?g" ; pc:taskFrame "fill" ] .

Kinds of requirement (one per ``pc:Requirement`` node, on the class that binds ``pc:parameter``):

* ``pc:taskFrame "name"`` — a task frame of that name (inherited frames count);
* ``pc:supportArea true`` — a support area, written or derived from the shapes;
* ``pc:graspSetFor "?m"`` — a grasp set, for the hand type of every manipulator that can bind
  ``?m``, that can be built (a pattern that cannot size itself is an error), with at least one
  grasp usable by the template's action (its tags). A class with grasp sets for other hands only
  is an error; one with no grasps at all (a table), or none for this action (a pump grasped
  only to serve), is not meant to take part this way: grounding finds no alternative and says
  so, and lint only warns, and only with a world;
* ``pc:needsJoint true`` — joints (an articulated object);
* ``pc:needsArticulation true`` — a ``pc:articulation`` whose joint and task frame exist;
* ``pc:needsProperty "pumpStroke"`` — a value of that property.

They are declared in the ontology rather than registered with the body in
Python because they are stated in terms of the header's parameter names,
which live in the ontology: a body may serve several templates (with other
parameter names and types), and a lab extending a family reads what it must
provide where it reads the header. Nothing here runs a body.

Which classes can bind a parameter: without a world, every physical class
(no leading underscore) below the parameter's type; with a world, the classes
of its instances. The template's own first parameter is skipped for classes
that override the template. Hand types: the manipulators of the world, or
without one every hand type a manipulator class declares. Every problem is a
:class:`~reasoner.templates.LintIssue` at the file and line of the class that
lacks something (its ``kind`` says what), found with SPARQL and the kb's own
property lookup, so inherited and derived values count as the run would see
them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable, Iterator, Protocol, TypeVar

from kb import KnowledgeBase
from kb.errors import OntologyError, RequirementError
from kb.locate import statement_line, subject_line
from kb.ontology import graph_file

if TYPE_CHECKING:
    from .templates import LintIssue, Template

__all__ = ["Requirement", "check_requirements", "read_requirements", "bound", "require_ok", "unmet"]

_REQUIRES = """
SELECT DISTINCT ?t ?r ?g WHERE { GRAPH ?g { ?t pc:requires ?r } GRAPH ?g2 { ?t a pc:ActionTemplate } } ORDER BY ?t
"""

#: requirement keys -> kind of issue when missing
KINDS = {"taskFrame": "missing_task_frame", "supportArea": "missing_support_area",
         "graspSetFor": "missing_grasp_set", "needsJoint": "missing_joint",
         "needsArticulation": "missing_articulation", "needsProperty": "missing_property"}


@dataclass(frozen=True)
class Requirement:
    """One need of a template: ``key`` (``taskFrame``, ...) with ``value`` on the class binding ``parameter``."""

    template: str
    parameter: str
    key: str
    value: Any
    file: Path | None
    line: int | None

    def describe(self) -> str:
        if self.key == "taskFrame":
            return f"a task frame {self.value!r}"
        if self.key == "supportArea":
            return "a support area (pc:supportArea, or shapes it can be derived from)"
        if self.key == "graspSetFor":
            return f"a grasp set for the hand of {self.value}"
        if self.key == "needsJoint":
            return "joints (pc:joint)"
        if self.key == "needsArticulation":
            return "a pc:articulation"
        return f"a value of pc:{self.value}"


def read_requirements(kb: KnowledgeBase) -> tuple[list[Requirement], list["LintIssue"]]:
    """Every ``pc:requires`` of every template, and the malformed ones as issues."""
    from .templates import LintIssue

    reqs: list[Requirement] = []
    issues: list[LintIssue] = []
    for t, node, g in kb.store.query(_REQUIRES).rows:
        name = kb.names.local(t.value)
        file = graph_file(g)
        line = statement_line(file, kb.names.curie(name), "pc:requires") if file else None
        fields = kb.fields(node)
        param = str(fields.get("parameter", [""])[0])
        keys = [k for k in KINDS if k in fields]
        if not param.startswith("?") or len(keys) != 1:
            issues.append(LintIssue(file, line, f"template {name}",
                                    "a pc:requires needs pc:parameter \"?x\" and exactly one of "
                                    f"{', '.join('pc:' + k for k in KINDS)}", kind="bad_requirement"))
            continue
        reqs.append(Requirement(name, param, keys[0], fields[keys[0]][0], file, line))
    return reqs, issues


def _binders(kb: KnowledgeBase, type_name: str, world: bool) -> list[str]:
    if type_name not in kb.classes:
        return []
    if world:
        return sorted({kb.world.class_of(i) for i in kb.world.instances()
                       if kb.world.class_of(i) in kb.classes and kb.is_subclass(kb.world.class_of(i), type_name)})
    return [c for c in kb.subclasses(type_name) if not c.startswith("_")]


def _hands(kb: KnowledgeBase, type_name: str, world: bool) -> list[str]:
    """Hand types of what can bind a manipulator parameter of ``type_name``."""
    hands = set()
    for cls in _binders(kb, type_name, world):
        hand = kb.get_prop(cls, "hand", default=None)
        if hand is not None and str(hand) in kb.classes and kb.is_subclass(str(hand), "_hand"):
            hands.add(str(hand))  # a hand that is no hand type is the robot's problem (robot lint), said once
    return sorted(hands)


def _overrides(kb: KnowledgeBase, cls: str, template: str) -> bool:
    return any(u.template.name == template and u.status == "overridden" for u in kb.templates_for(cls))


def check_requirements(kb: KnowledgeBase, templates: list["Template"], *, world: bool = False) -> list["LintIssue"]:
    """Every requirement not met by a class that can bind its parameter (see the module docstring)."""
    from .templates import LintIssue

    reqs, issues = read_requirements(kb)
    for req, tpl, params in bound(reqs, templates, "pc:requires", "bad_requirement", issues):
        if req.key == "graspSetFor" and str(req.value) not in params:
            issues.append(LintIssue(req.file, req.line, f"template {req.template}",
                                    f"pc:graspSetFor names parameter {req.value} that the header does not have",
                                    kind="bad_requirement"))
            continue
        for cls in _binders(kb, params[req.parameter], world):
            if req.parameter == tpl.self_param[0] and _overrides(kb, cls, req.template):
                continue
            missing = _missing(kb, cls, req, tpl, params, world)
            if missing is None:
                continue
            info = kb.classes[cls]
            line = subject_line(info.file, kb.names.curie(cls)) if info.file else None
            where_req = f"{req.file.name}:{req.line}" if req.file and req.line else "its pc:requires"
            severity = "warning" if isinstance(missing, _Warning) else "error"
            issues.append(LintIssue(info.file, line, f"class {cls}",
                                    f"binds {req.parameter} of {req.template}, which requires {req.describe()} "
                                    f"({where_req}): {missing}", kind=KINDS[req.key], severity=severity))
    return issues


class _OnTemplate(Protocol):
    """A statement about a template's parameter (a requirement, a need), where it was made."""

    @property
    def template(self) -> str: ...

    @property
    def parameter(self) -> str: ...

    @property
    def file(self) -> Path | None: ...

    @property
    def line(self) -> int | None: ...


S = TypeVar("S", bound=_OnTemplate)


def bound(statements: Iterable[S], templates: list["Template"], term: str, kind: str,
          issues: list["LintIssue"]) -> Iterator[tuple[S, "Template", dict[str, str]]]:
    """Each statement with its template and the header's parameters; a statement naming a parameter the
    header lacks is added to ``issues`` (of ``kind``) instead, one about a broken template is left to lint's
    own check of the template."""
    from .templates import LintIssue

    by_name = {t.name: t for t in templates}
    for st in statements:
        tpl = by_name.get(st.template)
        if tpl is None:
            continue
        params = dict(tpl.action.params)
        if st.parameter in params:
            yield st, tpl, params
        else:
            issues.append(LintIssue(st.file, st.line, f"template {tpl.name}", f"{term} names parameter "
                                    f"{st.parameter} that the header does not have (parameters: {' '.join(params)})",
                                    kind=kind))


def _missing(kb: KnowledgeBase, cls: str, req: Requirement, tpl: "Template", params: dict[str, str],
             world: bool) -> str | None:  # a _Warning for a class that merely cannot take part
    """Why ``cls`` does not meet ``req`` (``None`` if it does)."""
    try:
        if req.key == "taskFrame":
            if kb.get_prop(cls, "taskFrame", key=str(req.value), default=None) is None:
                have = sorted(f.name for f, _ in kb.task_frames(cls))
                return f"it has no task frame {req.value!r} (its frames: {', '.join(have) or 'none'})"
        elif req.key == "supportArea":
            if kb.get_prop(cls, "supportArea", default=None) is None:
                from kb.props import support_of

                geo = kb.get_prop(cls, "geometry", default=None)
                why = support_of(geo)[1] if geo is not None else "it has no shapes"
                return f"it has no pc:supportArea and none can be derived: {why}"
        elif req.key == "graspSetFor":
            hands = _hands(kb, params[str(req.value)], world)
            declared = sorted(kb.grasp_sets(cls))  # builds every set: a pattern that cannot size itself raises
            for hand in hands:
                grasps = kb.get_prop(cls, "graspSet", key=hand, default=None)
                if grasps is None and any(kb.get_prop(cls, "graspSet", key=h, default=None) for h in declared):
                    return f"it has no grasp set for hand type {hand!r} (only for {', '.join(declared)})"
                if grasps is None or not any(g.usable_for(tpl.action_name) for g in grasps):
                    # not meant to be held this way (a table, a pump grasped only to serve): grounding
                    # finds no alternative and says so; only a warning, and only for a world
                    why = ("it has no grasps" if grasps is None else
                           f"it has no grasps that fit hand type {hand!r}" if not grasps else
                           f"none of its {len(grasps)} grasps for hand type {hand!r} is usable by "
                           f"{tpl.action_name!r} (tags)")
                    return _Warning(why) if world else None
        elif req.key == "needsJoint":
            geo = kb.get_prop(cls, "geometry", default=None)
            if geo is None or not geo.joints:
                return "it has no joints"
        elif req.key == "needsArticulation":
            art = kb.get_prop(cls, "articulation", default=None)
            if art is None:
                return "it has no pc:articulation"
            geo = kb.get_prop(cls, "geometry", default=None)
            if geo is None or art.joint not in {j.name for j in geo.joints}:
                return f"its articulation drives joint {art.joint!r}, which it does not have"
            if kb.get_prop(cls, "taskFrame", key=art.task_frame, default=None) is None:
                return f"its articulation's task frame {art.task_frame!r} does not exist"
        elif req.key == "needsProperty":
            if kb.get_prop(cls, str(req.value), default=None) is None:
                return f"it has no pc:{req.value}"
    except OntologyError as e:  # a value that does not convert (a grasp pattern that cannot size itself)
        return e.message if hasattr(e, "message") else str(e)
    return None


def unmet(kb: KnowledgeBase, cls: str, req: Requirement, tpl: "Template", *, world: bool = True) -> str | None:
    """Why ``cls`` does not meet ``req`` of template ``tpl`` (``None`` if it does): the check lint and
    ``plan`` make, for a class that may bind the parameter (a substitute, :mod:`reasoner.substitution`)."""
    return _missing(kb, cls, req, tpl, dict(tpl.action.params), world)


class _Warning(str):
    """A reason that makes a warning, not an error."""


def require_ok(kb: KnowledgeBase) -> None:
    """Check the requirements for the classes of the current world; raise on the first problem.

    :raises RequirementError: at the file and line of the class that lacks what a template needs.
    """
    from .templates import load_templates

    issues = [i for i in check_requirements(kb, load_templates(kb), world=True) if i.severity == "error"]
    if issues:
        first = issues[0]
        more = f" (and {len(issues) - 1} more problem(s); `pragmata lint --scene` lists them)" if len(issues) > 1 \
            else ""
        raise RequirementError(f"{first.subject}: {first.message}{more}", kind=first.kind,
                               subject=first.subject.split(" ", 1)[-1], path=first.file, line=first.line)
