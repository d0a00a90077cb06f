"""The symbolic model: types, predicates, formulas, actions, domains, problems.

Every class is a frozen dataclass over tuples and frozensets and validates itself
when it is built (:class:`kb.errors.DomainError` on bad input). Conditions and
effects are conjunctions of literals (positive or negated atoms): that is all
pragmata's templates need, and anything else is rejected.

Canonical forms, so that equal models print the same text and a parsed text is
equal to the model it was printed from:

- a condition, an effect and a goal are always an :class:`And`; a single
  :class:`Atom` or :class:`Not` given in its place is wrapped, and repeated
  literals are dropped (first occurrence kept, order otherwise preserved);
- a domain keeps its types in hierarchy order (parents first, siblings by
  name), its predicates and actions sorted by name;
- a problem keeps its objects sorted by name.

Variables are written with their ``?``; atoms in actions use variables, ground
atoms use object names. The root type is ``object`` (:data:`ROOT`): a type whose
parent is ``None`` derives from it.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import TypeVar, Union

from kb.errors import DomainError

from .names import name_problem

#: The implicit root of every type hierarchy.
ROOT = "object"

#: The requirements pragmata writes and understands.
STRIPS = ":strips"
TYPING = ":typing"
NEGATIVE_PRECONDITIONS = ":negative-preconditions"
REQUIREMENT_ORDER = (STRIPS, TYPING, NEGATIVE_PRECONDITIONS)
SUPPORTED_REQUIREMENTS = frozenset(REQUIREMENT_ORDER)

Params = tuple[tuple[str, str], ...]


def _check_name(kind: str, value: object, *, variable: bool = False) -> None:
    problem = name_problem(value, variable=variable)
    if problem is not None:
        raise DomainError(f"{kind}: {problem}")


def _check_type_ref(kind: str, value: object) -> None:
    if value == ROOT:
        return
    _check_name(kind, value)


def _params(kind: str, params: Iterable[tuple[str, str]]) -> Params:
    try:
        result = tuple((var, typ) for var, typ in params)
    except (TypeError, ValueError) as exc:
        raise DomainError(f"{kind}: parameters must be (variable, type) pairs, got {params!r}") from exc
    seen: set[str] = set()
    for var, typ in result:
        _check_name(f"{kind}: parameter", var, variable=True)
        _check_type_ref(f"{kind}: type of {var}", typ)
        if var in seen:
            raise DomainError(f"{kind}: parameter {var} appears twice")
        seen.add(var)
    return result


@dataclass(frozen=True)
class Type:
    """A type ``name`` deriving from ``parent`` (``None`` or ``"object"``: the root)."""

    name: str
    parent: str | None = None

    def __post_init__(self) -> None:
        _check_name("type", self.name)
        if self.parent == ROOT:
            object.__setattr__(self, "parent", None)
        if self.parent is not None:
            _check_name(f"parent of type {self.name!r}", self.parent)
            if self.parent == self.name:
                raise DomainError(f"type {self.name!r} cannot be its own parent")


@dataclass(frozen=True)
class Predicate:
    """A predicate declaration, e.g. ``Predicate("on", (("?o", "_object"), ("?t", "_tray")))``."""

    name: str
    params: Params = ()

    def __post_init__(self) -> None:
        _check_name("predicate", self.name)
        object.__setattr__(self, "params", _params(f"predicate {self.name!r}", self.params))

    @property
    def arity(self) -> int:
        """The number of arguments."""
        return len(self.params)

    @property
    def types(self) -> tuple[str, ...]:
        """The parameter types in order."""
        return tuple(t for _, t in self.params)


@dataclass(frozen=True)
class Atom:
    """An atom ``(pred arg ...)``; arguments are variables (``?x``) or object names."""

    pred: str
    args: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        _check_name("predicate of atom", self.pred)
        if isinstance(self.args, str):
            raise DomainError(f"atom ({self.pred} ...): args must be a sequence of names, got the string {self.args!r}")
        args = tuple(self.args)
        for arg in args:
            _check_name(f"argument of ({self.pred} ...)", arg, variable=isinstance(arg, str) and arg.startswith("?"))
        object.__setattr__(self, "args", args)

    @property
    def is_ground(self) -> bool:
        """Whether no argument is a variable."""
        return not any(a.startswith("?") for a in self.args)

    def __str__(self) -> str:
        return "(" + " ".join((self.pred, *self.args)) + ")"


@dataclass(frozen=True)
class Not:
    """The negation of an atom (nothing else can be negated)."""

    atom: Atom

    def __post_init__(self) -> None:
        if not isinstance(self.atom, Atom):
            raise DomainError(f"only atoms can be negated, got {self.atom!r}")

    def __str__(self) -> str:
        return f"(not {self.atom})"


Literal = Union[Atom, Not]


@dataclass(frozen=True, init=False)
class And:
    """A conjunction of literals: ``And(Atom(...), Not(Atom(...)), ...)``."""

    parts: tuple[Literal, ...]

    def __init__(self, *parts: Literal) -> None:
        unique: dict[Literal, None] = {}
        for part in parts:
            if not isinstance(part, (Atom, Not)):
                raise DomainError(
                    f"a conjunction holds only atoms and negated atoms, got {part!r} "
                    "(or, imply, quantifiers, equality and nested formulas are not supported)"
                )
            unique.setdefault(part, None)
        object.__setattr__(self, "parts", tuple(unique))

    @property
    def positive(self) -> tuple[Atom, ...]:
        """The positive atoms."""
        return tuple(p for p in self.parts if isinstance(p, Atom))

    @property
    def negative(self) -> tuple[Atom, ...]:
        """The atoms that appear negated."""
        return tuple(p.atom for p in self.parts if isinstance(p, Not))

    def atoms(self) -> tuple[Atom, ...]:
        """Every atom, positive or negated, in order."""
        return tuple(p if isinstance(p, Atom) else p.atom for p in self.parts)

    def __str__(self) -> str:
        return "(and" + "".join(" " + str(p) for p in self.parts) + ")"


Formula = Union[Atom, Not, And]


def conjunction(formula: Formula | None, *, kind: str = "formula") -> And:
    """Normalize a formula to an :class:`And` (``None`` is the empty conjunction)."""
    if formula is None:
        return And()
    if isinstance(formula, And):
        return formula
    if isinstance(formula, (Atom, Not)):
        return And(formula)
    raise DomainError(f"{kind}: expected Atom, Not or And, got {formula!r}")


@dataclass(frozen=True)
class Action:
    """An action: typed parameters, a precondition and add/delete effects.

    Structure is checked here (names, unique parameters, literal conjunctions,
    no atom both added and deleted); whether types and predicates exist is
    checked against a domain by :func:`check_action`.
    """

    name: str
    params: Params = ()
    precondition: And = field(default_factory=And)
    effect: And = field(default_factory=And)

    def __post_init__(self) -> None:
        _check_name("action", self.name)
        kind = f"action {self.name!r}"
        object.__setattr__(self, "params", _params(kind, self.params))
        object.__setattr__(self, "precondition", conjunction(self.precondition, kind=f"{kind} precondition"))
        object.__setattr__(self, "effect", conjunction(self.effect, kind=f"{kind} effect"))
        both = set(self.effect.positive) & set(self.effect.negative)
        if both:
            atom = sorted(both, key=str)[0]
            raise DomainError(f"{kind}: effect both adds and deletes {atom}")

    @property
    def add_effects(self) -> tuple[Atom, ...]:
        """Atoms the action makes true."""
        return self.effect.positive

    @property
    def del_effects(self) -> tuple[Atom, ...]:
        """Atoms the action makes false."""
        return self.effect.negative

    @property
    def variables(self) -> tuple[str, ...]:
        """Parameter variables in order."""
        return tuple(v for v, _ in self.params)


class TypeHierarchy:
    """Parent links of a set of types, with subtype queries.

    A type may have several parents (an OWL class with two superclasses): give it once per
    parent (``Type("mustard_bottle", "_solid")``, ``Type("mustard_bottle", "_squeeze_bottle")``)
    and every parent counts. A :class:`Domain` itself keeps one parent per type (PDDL's typing
    is a tree); :mod:`reasoner.domain` encodes the other parents.
    """

    def __init__(self, types: Iterable[Type] | Mapping[str, str | None]) -> None:
        pairs = types.items() if isinstance(types, Mapping) else ((t.name, t.parent) for t in types)
        self.parents: dict[str, tuple[str, ...]] = {}
        for name, parent in pairs:
            have = self.parents.setdefault(name, ())
            if parent is not None and parent != ROOT and parent not in have:
                self.parents[name] = (*have, parent)
        self._ancestors: dict[str, tuple[str, ...]] = {}

    def known(self, name: str) -> bool:
        """Whether ``name`` is declared (or the root)."""
        return name == ROOT or name in self.parents

    def ancestors(self, name: str) -> tuple[str, ...]:
        """``name`` and its ancestors (every parent's, breadth first) up to and including :data:`ROOT`."""
        if name not in self._ancestors:
            chain = [name]
            seen = {name}
            i = 0
            while i < len(chain):
                for parent in self.parents.get(chain[i], ()):
                    if parent not in seen:
                        seen.add(parent)
                        chain.append(parent)
                i += 1
            if chain[-1] != ROOT:
                chain.append(ROOT)
            self._ancestors[name] = tuple(chain)
        return self._ancestors[name]

    def fits(self, child: str, parent: str) -> bool:
        """Whether a value of type ``child`` may stand where ``parent`` is expected."""
        return parent in self.ancestors(child)


def action_issues(
    action: Action, hierarchy: TypeHierarchy, predicates: Mapping[str, Predicate]
) -> list[tuple[str, str | Atom]]:
    """Problems of an action as (message, where: the offending type name or atom) pairs."""
    issues: list[tuple[str, str | Atom]] = []
    where = f"action {action.name}"
    param_types = dict(action.params)
    for var, typ in action.params:
        if not hierarchy.known(typ):
            issues.append((f"{where}: parameter {var} has unknown type {typ!r}", typ))
    for section, formula in (("precondition", action.precondition), ("effect", action.effect)):
        for atom in formula.atoms():
            at = f"{where}: {section} {atom}"
            pred = predicates.get(atom.pred)
            if pred is None:
                issues.append((f"{at}: undeclared predicate {atom.pred!r}", atom))
                continue
            if pred.arity != len(atom.args):
                issues.append((f"{at}: predicate {atom.pred!r} takes {pred.arity} argument(s), got {len(atom.args)}", atom))
                continue
            for arg, (_, want) in zip(atom.args, pred.params):
                if arg not in param_types:
                    what = "variable" if arg.startswith("?") else "constant"
                    issues.append((f"{at}: {what} {arg} is not a parameter of the action", atom))
                    continue
                have = param_types[arg]
                if hierarchy.known(have) and hierarchy.known(want) and not hierarchy.fits(have, want):
                    issues.append(
                        (f"{at}: {arg} has type {have!r}, but {atom.pred!r} expects {want!r} there", atom)
                    )
    return issues


def check_action(action: Action, types: Iterable[Type], predicates: Iterable[Predicate]) -> list[str]:
    """List what is wrong with an action against declared types and predicates.

    Reports unknown parameter types, undeclared predicates, wrong arity, argument
    types that do not fit the predicate's parameter types (a subtype fits) and
    arguments that are not parameters of the action. An empty list means fine.
    """
    preds = {p.name: p for p in predicates}
    return [msg for msg, _ in action_issues(action, TypeHierarchy(types), preds)]


def _order_types(types: tuple[Type, ...]) -> tuple[Type, ...]:
    by_name: dict[str, Type] = {}
    for t in types:
        if t.name in by_name:
            if by_name[t.name] != t:
                raise DomainError(f"type {t.name!r} declared twice with different parents")
            continue
        by_name[t.name] = t
    for t in by_name.values():
        if t.parent is not None and t.parent not in by_name:
            raise DomainError(f"undeclared type {t.parent!r} is the parent of type {t.name!r}")
    children: dict[str | None, list[str]] = {}
    for t in by_name.values():
        children.setdefault(t.parent, []).append(t.name)
    ordered: list[Type] = []
    stack = sorted(children.get(None, []), reverse=True)
    while stack:
        name = stack.pop()
        ordered.append(by_name[name])
        stack.extend(sorted(children.get(name, []), reverse=True))
    if len(ordered) != len(by_name):
        cyclic = sorted(set(by_name) - {t.name for t in ordered})
        raise DomainError(f"cycle in the type hierarchy among {cyclic}")
    return tuple(ordered)


_Named = TypeVar("_Named", Predicate, Action)


def _unique_sorted(kind: str, items: Iterable[_Named]) -> tuple[_Named, ...]:
    by_name: dict[str, _Named] = {}
    for item in items:
        if item.name in by_name and by_name[item.name] != item:
            raise DomainError(f"{kind} {item.name!r} declared twice, differently")
        by_name[item.name] = item
    return tuple(by_name[k] for k in sorted(by_name))


@dataclass(frozen=True)
class Domain:
    """A PDDL domain. ``requirements=None`` computes what the actions need.

    :raises DomainError: on duplicate or undeclared names, type cycles, any
        problem :func:`check_action` reports, or requirements that are
        unsupported or do not cover what the actions use
    """

    name: str
    types: tuple[Type, ...] = ()
    predicates: tuple[Predicate, ...] = ()
    actions: tuple[Action, ...] = ()
    requirements: frozenset[str] | None = None

    def __post_init__(self) -> None:
        _check_name("domain", self.name)
        for kind, items, cls in (("type", self.types, Type), ("predicate", self.predicates, Predicate), ("action", self.actions, Action)):
            for item in items:
                if not isinstance(item, cls):
                    raise DomainError(f"domain {self.name!r}: expected {cls.__name__} among {kind}s, got {item!r}")
        object.__setattr__(self, "types", _order_types(tuple(self.types)))
        object.__setattr__(self, "predicates", _unique_sorted("predicate", self.predicates))
        object.__setattr__(self, "actions", _unique_sorted("action", self.actions))
        for pred in self.predicates:
            for var, typ in pred.params:
                if not self.hierarchy.known(typ):
                    raise DomainError(f"predicate {pred.name!r}: parameter {var} has unknown type {typ!r}")
        problems = [msg for a in self.actions for msg, _ in action_issues(a, self.hierarchy, self.predicate_map)]
        if problems:
            raise DomainError(f"domain {self.name!r}: " + "; ".join(problems))
        needed = {STRIPS, TYPING}
        if any(a.precondition.negative for a in self.actions):
            needed.add(NEGATIVE_PRECONDITIONS)
        if self.requirements is None:
            object.__setattr__(self, "requirements", frozenset(needed))
        else:
            reqs = frozenset(self.requirements)
            unsupported = reqs - SUPPORTED_REQUIREMENTS
            if unsupported:
                raise DomainError(f"domain {self.name!r}: unsupported requirements {sorted(unsupported)}")
            missing = needed - reqs
            if missing:
                raise DomainError(f"domain {self.name!r}: requirements lack {sorted(missing)}")
            object.__setattr__(self, "requirements", reqs)

    @cached_property
    def hierarchy(self) -> TypeHierarchy:
        """The type hierarchy."""
        return TypeHierarchy(self.types)

    @cached_property
    def predicate_map(self) -> dict[str, Predicate]:
        """Predicates by name."""
        return {p.name: p for p in self.predicates}

    @cached_property
    def action_map(self) -> dict[str, Action]:
        """Actions by name."""
        return {a.name: a for a in self.actions}


@dataclass(frozen=True)
class Problem:
    """A PDDL problem: typed objects, a ground initial state and a goal conjunction."""

    name: str
    domain_name: str
    objects: tuple[tuple[str, str], ...] = ()
    init: frozenset[Atom] = frozenset()
    goal: And = field(default_factory=And)

    def __post_init__(self) -> None:
        _check_name("problem", self.name)
        _check_name(f"domain of problem {self.name!r}", self.domain_name)
        try:
            objects = tuple((o, t) for o, t in self.objects)
        except (TypeError, ValueError) as exc:
            raise DomainError(f"problem {self.name!r}: objects must be (name, type) pairs") from exc
        seen: dict[str, str] = {}
        for obj, typ in objects:
            _check_name("object", obj)
            _check_type_ref(f"type of object {obj!r}", typ)
            if obj in seen and seen[obj] != typ:
                raise DomainError(f"problem {self.name!r}: object {obj!r} declared as {seen[obj]!r} and {typ!r}")
            seen[obj] = typ
        object.__setattr__(self, "objects", tuple(sorted(seen.items())))
        init = frozenset(self.init)
        for atom in init:
            if not isinstance(atom, Atom) or not atom.is_ground:
                raise DomainError(f"problem {self.name!r}: init holds only ground atoms, got {atom}")
        object.__setattr__(self, "init", init)
        goal = conjunction(self.goal, kind=f"problem {self.name!r} goal")
        for atom in goal.atoms():
            if not atom.is_ground:
                raise DomainError(f"problem {self.name!r}: goal atom {atom} has a variable")
        object.__setattr__(self, "goal", goal)

    @cached_property
    def object_types(self) -> dict[str, str]:
        """Object name to type."""
        return dict(self.objects)
