"""Property needs of action templates, and whether a class meets them (substitution by properties).

A template states what it needs of the object one of its parameters binds as
``pc:PropertyNeed`` nodes (``ontology/substitution.ttl``)::

    p:_hammer.knock pc:needs [ a pc:PropertyNeed ; pc:parameter "?h" ; pc:property pc:mass ;
                               pc:comparison pc:atLeast ; pc:value 0.3 ] .

:func:`property_needs` finds them with SPARQL (each with its file and line);
:func:`check_needs` compares a class's own values (inheritance and overrides
as :meth:`kb.KnowledgeBase.get_prop` gives them) with each need. Which world
objects are offered to the planner as substitutes is the reasoner's business
(:mod:`reasoner.substitution`): it adds the template's ``pc:requires`` (a
grasp set for the hand, task frames), which need the reasoner's view of the
templates. A result is data (:class:`NeedCheck`: the property, the class's
value, the bound, whether it holds), and its sentence is rendered from it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import pyoxigraph as ox

from .errors import OntologyError
from .locate import statement_line, text_line
from .namespaces import CORE
from .ontology import closest, graph_file

if TYPE_CHECKING:
    from .knowledge import KnowledgeBase

__all__ = ["COMPARISONS", "NeedCheck", "PropertyNeed", "check_needs", "needs_of", "parameter_type", "property_needs"]

#: comparison IRIs (local names in ``pc:``) -> (symbol, test)
COMPARISONS = {"atLeast": (">=", lambda have, bound: have >= bound),
               "atMost": ("<=", lambda have, bound: have <= bound)}

#: units of the properties needs compare, for sentences (the vocabulary's comments say the same)
UNITS = {"mass": "kg", "elasticModulus": "MPa", "flatFaceWidth": "m", "capacity": "l", "pumpStroke": "m", "servingHeight": "m"}

_NEEDS = """
SELECT ?t ?need ?param ?prop ?cmp ?value ?g WHERE {
  GRAPH ?g { ?t pc:needs ?need }
  OPTIONAL { ?need pc:parameter ?param } OPTIONAL { ?need pc:property ?prop }
  OPTIONAL { ?need pc:comparison ?cmp } OPTIONAL { ?need pc:value ?value }
} ORDER BY ?t ?param ?prop
"""


@dataclass(frozen=True)
class PropertyNeed:
    """One need of a template: the class binding ``parameter`` has ``prop`` ``comparison`` ``value``."""

    template: str
    parameter: str
    prop: str  # local name in pc: (``mass``)
    comparison: str  # ``atLeast`` | ``atMost``
    value: float
    file: Path | None = None
    line: int | None = None

    def describe(self) -> str:
        """``pc:mass >= 0.3 kg``."""
        unit = UNITS.get(self.prop, "")
        return f"pc:{self.prop} {COMPARISONS[self.comparison][0]} {self.value:g}{' ' + unit if unit else ''}"


@dataclass(frozen=True)
class NeedCheck:
    """How one class fares against one need: its value (``None``: it states none) and the verdict."""

    need: PropertyNeed
    cls: str
    have: float | None
    ok: bool

    @property
    def kind(self) -> str:
        """``met``, ``too_low``/``too_high`` (the comparison fails) or ``missing`` (no value)."""
        if self.ok:
            return "met"
        if self.have is None:
            return "missing"
        return "too_low" if self.need.comparison == "atLeast" else "too_high"

    def text(self) -> str:
        """``pc:mass 0.02 kg < 0.3 kg`` and the like, rendered from the data."""
        n = self.need
        unit = UNITS.get(n.prop, "")
        u = f" {unit}" if unit else ""
        if self.have is None:
            return f"{self.cls} states no pc:{n.prop} (needs {COMPARISONS[n.comparison][0]} {n.value:g}{u})"
        sym = COMPARISONS[n.comparison][0] if self.ok else {"atLeast": "<", "atMost": ">"}[n.comparison]
        return f"pc:{n.prop} {self.have:g}{u} {sym} {n.value:g}{u}"


def _local(term: object) -> str:
    value = term.value if isinstance(term, (ox.NamedNode, ox.Literal)) else ""
    return value[len(CORE):] if value.startswith(CORE) else value


def property_needs(kb: "KnowledgeBase") -> list[PropertyNeed]:
    """Every ``pc:PropertyNeed`` of every template, found with SPARQL.

    :raises OntologyError: at the file and line of a need without a parameter, with a property
        pragmata does not read, an unknown comparison or a value that is no number.
    """
    from .knowledge import PROPS

    out = []
    for t, _need, param, prop, cmp, value, g in kb.store.query(_NEEDS).rows:
        file = graph_file(g)
        name = kb.names.local(t.value)
        line = statement_line(file, kb.names.curie(name), "pc:needs") if file else None
        if param is None or not str(param.value).startswith("?"):
            raise OntologyError(f"template {name}: a pc:needs needs pc:parameter \"?x\"", path=file, line=line)
        prop_name = _local(prop) if prop is not None else ""
        if prop_name not in PROPS:
            raise OntologyError(f"template {name}: pc:needs compares property {prop_name or '(none)'!r}, which "
                                f"pragmata does not read{closest(prop_name, PROPS)}", path=file,
                                line=(text_line(file, "pc:property", after=line or 0) if file else None) or line)
        cmp_name = _local(cmp) if cmp is not None else ""
        if cmp_name not in COMPARISONS:
            raise OntologyError(f"template {name}: pc:comparison must be one of "
                                f"{', '.join('pc:' + c for c in COMPARISONS)}, got {cmp_name or '(none)'!r}",
                                path=file, line=(text_line(file, "pc:comparison", after=line or 0) if file else None)
                                or line)
        try:
            bound = float(value.value) if isinstance(value, ox.Literal) else float("nan")
        except ValueError:
            bound = float("nan")
        if bound != bound:  # NaN: absent or not a number
            raise OntologyError(f"template {name}: pc:needs pc:{prop_name} needs a number as pc:value "
                                f"(a typed literal such as 0.3)", path=file, line=line)
        at = (text_line(file, f"pc:property pc:{prop_name}", after=line or 0) if file else None) or line
        out.append(PropertyNeed(name, str(param.value), prop_name, cmp_name, bound, file, at))
    return out


def needs_of(kb: "KnowledgeBase", template: str, parameter: str | None = None) -> list[PropertyNeed]:
    """The property needs of one template (of one of its parameters when given)."""
    return [n for n in property_needs(kb) if n.template == template and (parameter is None or n.parameter == parameter)]


def parameter_type(kb: "KnowledgeBase", template: str, parameter: str) -> str | None:
    """The type a template's header gives ``parameter`` (``_hammer`` for ``?h`` of ``_hammer.knock``),
    read from its ``:parameters`` list; ``None`` if the template or the parameter is not there."""
    from .world import Signature

    rec = next((t for t in kb.templates() if t.name == template), None)
    found = re.search(r":parameters\s*\(([^)]*)\)", rec.header) if rec is not None else None
    if found is None:
        return None
    names = re.findall(r"\?[^\s)]+", found.group(1))
    types = Signature.parse(f"(p {found.group(1)})").types
    return dict(zip(names, types)).get(parameter)


def check_needs(kb: "KnowledgeBase", cls: str, needs: list[PropertyNeed]) -> list[NeedCheck]:
    """Each need against the value ``cls`` has (its own or inherited; ``None`` if it states none)."""
    out = []
    for n in needs:
        have = kb.get_prop(cls, n.prop, default=None)
        try:
            number = None if have is None or isinstance(have, bool) else float(have)
        except (TypeError, ValueError):
            number = None
        ok = number is not None and bool(COMPARISONS[n.comparison][1](number, n.value))
        out.append(NeedCheck(n, cls, number, ok))
    return out
