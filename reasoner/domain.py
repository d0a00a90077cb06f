"""The PDDL domain and problem of the current world graph.

* **Types** are the OWL classes of the instances present and their ancestors
  (``child - parent``).
* **Actions** are the templates whose parameters can all be bound to present
  instances; a template needing more distinct manipulators than the robot has
  is left out (and the reason kept, for "no plan" messages). A subclass's
  template of the same action name overrides its ancestor's for the instances
  of that subclass: the ancestor's action then carries a static guard
  ``(<template>-applies ?self)`` listing the instances it still governs. An
  instance whose own template is left out (too few manipulators) is not handed
  to the ancestor's template.
* **Failure guards**: a predicate declared with ``pc:forbids Q`` (``unreachable``
  forbids ``bound``) adds ``(not (P ?x ?y))`` to every action that needs or makes
  ``(Q ?x ?y)`` — only while the world holds some ``P`` fact; a ``P`` with more
  parameters (``(hinders ?n ?o ?m)``) forbids ``Q`` over those named as ``Q``'s,
  through a helper ``P-forbids-Q`` of its facts. Only failure facts
  that have not expired count (:meth:`kb.World.facts`: a fact whose geometry
  fingerprint no longer matches the world is left out); the ones used are the
  task's :attr:`Task.failure_basis`.
* **Obstacle facts** (``pc:obstacleFor``, ``(obstructs ?x ?o ?t)``) become guards
  and clearing and freeing variants of the actions (:mod:`reasoner.obstacles`).
* **Predicates** are the declared ones the chosen actions and the goal use.
* **Problem**: the instances with their most specific class, the world's facts
  (failure facts included), one object per manipulator, and the user's goal.

With ``prune=True`` only goal-relevant objects are kept (:mod:`reasoner.relevance`).
:attr:`Task.hopeless` lists goal literals no action can change (a cheap, sound
"no plan"). The goal is parsed against the objects it mentions only, so a big
world costs nothing there; an unknown name gets the closest known one.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

from kb import KnowledgeBase
from kb.errors import DomainError, OntologyError
from kb.ontology import closest

from .pddl import (Action, And, Atom, Domain, DomainTextError, Not, Predicate, Problem, Type, TypeHierarchy,
                   parse_goal)
from .obstacles import obstacle_guards
from .relevance import Fact, relevant_objects
from .substitution import Substitution, guard_name, offer, substitute_action
from .supertypes import encode_supertypes
from .templates import Template, load_templates, ontology_predicates, ontology_types

MANIPULATOR = "_manipulator"


@dataclass(frozen=True)
class Task:
    """A built planning task and what went into it."""

    domain: Domain
    problem: Problem
    templates: dict[str, Template]  # by PDDL action name
    goal: str
    excluded: tuple[tuple[str, str], ...] = ()  # (template, why it is not in the domain)
    pruned: bool = False
    stats: dict[str, Any] = field(default_factory=dict)
    #: goal literals no action of the (unpruned) domain can change and init does not satisfy
    hopeless: tuple[Atom, ...] = ()
    #: the failure facts the task was built on: ``(node IRI, fingerprint)`` of each active one
    failure_basis: tuple[tuple[str, str], ...] = ()
    #: clearing and freeing variants of actions (:mod:`reasoner.obstacles`): name -> (action name, its parameter count)
    variants: dict[str, tuple[str, int]] = field(default_factory=dict)
    #: the actions with the ontology's parameter types, where the domain widened some
    #: (a class with several superclasses, :mod:`reasoner.supertypes`); use :meth:`action`
    typed_actions: dict[str, Action] = field(default_factory=dict)
    #: substitution by properties (:mod:`reasoner.substitution`): per template parameter whose type the
    #: world lacks and that states property needs, the objects offered in its place and those refused
    substitutions: tuple[Substitution, ...] = ()

    def action(self, name: str) -> Action:
        """The action ``name`` with the ontology's parameter types (a domain's may be widened)."""
        return self.typed_actions.get(name) or self.domain.action_map[name]


def _world_classes(kb: KnowledgeBase) -> dict[str, str]:
    return kb.world.classes()


def _parse_goal(goal: str, classes: dict[str, str], preds: tuple[Predicate, ...],
                types: tuple[Type, ...]) -> And:
    """Parse the goal against the objects it mentions; unknown names get a did-you-mean hint."""
    mentioned = set(re.findall(r"[^\s()]+", goal))
    objects = sorted((o, c) for o, c in classes.items() if o in mentioned)
    try:
        return parse_goal(goal, objects=objects, predicates=preds, types=types)
    except DomainTextError as e:
        pools = {"object": classes, "predicate": [p.name for p in preds]}

        def hint(m: re.Match[str]) -> str:
            return m.group(0) + closest(m.group(2), pools[m.group(1)])

        detail = re.sub(r"undeclared (object|predicate) '([^']+)'", hint, e.detail)
        if detail == e.detail:
            raise
        raise DomainTextError(str(e).replace(e.detail, detail, 1), text_line=e.text_line,
                              text_column=e.text_column, detail=detail) from None


def _hopeless(goal: And, actions: list[Action], init: set[Fact]) -> tuple[Atom, ...]:
    """Goal literals no action can change: a positive one false in init whose predicate no action adds,
    a negated one true in init whose predicate no action deletes. Any of them means: no plan."""
    adds = {a.pred for act in actions for a in act.add_effects}
    dels = {a.pred for act in actions for a in act.del_effects}
    out = [a for a in goal.positive if (a.pred, a.args) not in init and a.pred not in adds]
    out += [a for a in goal.negative if (a.pred, a.args) in init and a.pred not in dels]
    return tuple(out)


def build_task(kb: KnowledgeBase, goal: str | None, *, prune: bool = True, name: str = "pragmata") -> Task:
    """Build the domain and problem for reaching ``goal`` (PDDL text) from the current world.

    Without a goal the task holds the whole world (no pruning) and an empty goal.

    :raises DomainTextError: for a goal that does not parse or names an unknown object or predicate
        (with its position in the goal text and the closest known name)
    """
    classes = _world_classes(kb)
    all_types = ontology_types(kb)
    all_preds = ontology_predicates(kb)
    pred_map = {p.name: p for p in all_preds}
    if goal is None or not goal.strip():
        goal_formula, prune = And(), False
    else:
        goal_formula = _parse_goal(goal, classes, all_preds, all_types)
    present: set[str] = set()
    for c in set(classes.values()):
        present.update(kb.ancestors(c))
    manipulators = sorted(o for o, c in classes.items() if MANIPULATOR in kb.ancestors(c))
    robot = kb.world.robot() or "the robot"

    templates = load_templates(kb)
    chosen: list[Template] = []
    excluded: list[tuple[str, str]] = []
    substituted: list[tuple[Template, list[Substitution]]] = []
    substitutions: list[Substitution] = []
    for t in templates:
        missing = [typ for _, typ in t.action.params if typ not in present]
        subs: list[Substitution | None] = []
        if missing:
            subs = _substitutes(kb, t, present, pred_map, classes)
            substitutions.extend(s for s in subs if s is not None)
            if not all(s is not None and s.accepted for s in subs):
                why = f"no {missing[0]} in the world"
                refused = [c.text() for s in subs if s is not None for c in s.refused]
                excluded.append((t.name, why + (f"; no substitute ({'; '.join(refused)})" if refused else "")))
                continue
        k = sum(1 for _, typ in t.action.params if typ in kb.classes and kb.is_subclass(typ, MANIPULATOR))
        if k > len(manipulators):
            have = f"{len(manipulators)} ({', '.join(manipulators)})" if manipulators else "none"
            excluded.append((t.name, f"{t.name} needs {k} manipulators; {robot} has {have}"))
            continue
        if subs:
            substituted.append((t, [s for s in subs if s is not None]))
        else:
            chosen.append(t)

    actions, extra_preds, extra_init = _overrides(kb, templates, chosen, present, classes, excluded)
    for t, offered in substituted:  # no instance of the template's own class: its action takes the substitutes
        act, guard_preds, guard_init = substitute_action(t, offered)
        actions.append(act)
        extra_preds = [*extra_preds, *guard_preds]
        extra_init = extra_init | guard_init
        chosen.append(t)
    facts = kb.world.facts()
    basis = tuple(sorted((f.node, f.fingerprint) for f in kb.world.failures(expired=False)))
    actions, guard_preds, guard_init = _failure_guards(kb, actions, facts, pred_map)
    actions, obstacle_preds, obstacle_init, variants = obstacle_guards(kb, actions, facts, pred_map)
    extra_preds = [*extra_preds, *guard_preds, *obstacle_preds]
    extra_init = extra_init | guard_init | obstacle_init

    init: set[Fact] = ({(f[0], tuple(f[1:])) for f in facts} | {(a.pred, a.args) for a in extra_init} |
                       _derived(kb, classes))
    hopeless = _hopeless(goal_formula, actions, init)
    objects = dict(classes)
    stats: dict[str, Any] = {"objects_total": len(objects), "facts_total": len(init)}
    if prune:
        hierarchy = TypeHierarchy(all_types)
        goal_lits = [(a, True) for a in goal_formula.positive] + [(a, False) for a in goal_formula.negative]
        rel = relevant_objects(actions, init, goal_lits, objects, hierarchy.fits, manipulators,
                               offers={guard_name(t.name) for t, _ in substituted})
        objects = {o: c for o, c in objects.items() if o in rel.objects}
        kept_types: set[str] = set()
        for c in set(objects.values()):
            kept_types.update(kb.ancestors(c))
        actions = [a for a in actions if all(typ in kept_types for _, typ in a.params)]
        stats["patterns"] = rel.patterns

    used = {a.pred for act in actions for a in (*act.precondition.atoms(), *act.effect.atoms())}
    used |= {a.pred for a in goal_formula.atoms()}
    preds = [pred_map[p] for p in sorted(used) if p in pred_map] + [p for p in extra_preds if p.name in used]
    keep_preds = {p.name for p in preds}
    kept = {Atom(p, args) for p, args in init if p in keep_preds and all(x in objects for x in args)}
    stats.update(objects_kept=len(objects), facts_kept=len(kept), actions=len(actions))

    needed: set[str] = set()
    for c in set(objects.values()):
        needed.update(kb.ancestors(c))
    for typ in {t for p in preds for t in p.types} | {t for a in actions for _, t in a.params}:
        if typ in kb.classes:
            needed.update(kb.ancestors(typ))
    enc = encode_supertypes(needed, kb.ancestors, lambda c: kb.classes[c].parents, preds, actions, objects)
    domain = Domain(name, enc.types, enc.predicates, enc.actions)
    problem = Problem(f"{name}-task", name, tuple(sorted(objects.items())), frozenset(kept) | enc.init, goal_formula)
    by_name = {t.name: t for t in chosen}
    stats["type_predicates"] = len(enc.type_predicates)
    return Task(domain, problem, {a.name: by_name[variants.get(a.name, (a.name, 0))[0]] for a in actions},
                goal or "", tuple(excluded), prune, stats, hopeless, basis, variants,
                {a.name: a for a in actions} if enc.type_predicates else {}, tuple(substitutions))


def _substitutes(kb: KnowledgeBase, t: Template, present: set[str], preds: dict[str, Predicate],
                 classes: dict[str, str]) -> list[Substitution | None]:
    """For each parameter of ``t`` whose type has no instance: what may stand in for it
    (``None`` for a parameter without property needs; :mod:`reasoner.substitution`)."""
    return [offer(kb, t, var, preds, classes) for var, typ in t.action.params if typ not in present]


def _derived(kb: KnowledgeBase, classes: dict[str, str]) -> set[Fact]:
    """The facts of derived predicates (``pc:unless``): ``(P x)`` for each instance ``x`` of P's parameter
    type whose boolean property (``pc:static`` for ``movable``) is not true."""
    out: set[Fact] = set()
    for rec in kb.predicates():
        if rec.unless is None:
            continue
        (typ,) = kb.world.signature(rec.name).types  # one parameter (checked when the signatures are read)
        for name, cls in classes.items():
            if typ in kb.ancestors(cls) and not kb.get_prop(name, rec.unless, default=False):
                out.add((rec.name, (name,)))
    return out


def _overrides(kb: KnowledgeBase, templates: list[Template], chosen: list[Template], present: set[str],
               classes: dict[str, str], excluded: list[tuple[str, str]]
               ) -> tuple[list[Action], list[Predicate], set[Atom]]:
    """Apply overriding: a subclass's template of the same action name wins for its instances.

    Which template governs an instance is decided over *all* templates of the
    ontology, not only the chosen ones: an instance whose own template is not
    available (a two-handed pick for a one-armed robot) is not handed to its
    ancestor's template, it simply has no such action.
    """
    actions: list[Action] = []
    preds: list[Predicate] = []
    init: set[Atom] = set()
    by_action: dict[str, list[Template]] = {}
    for t in templates:
        if t.owner in present:
            by_action.setdefault(t.action_name, []).append(t)
    for t in chosen:
        rivals = [r for r in by_action[t.action_name] if r is not t and kb.is_subclass(r.owner, t.owner)]
        if not rivals:
            actions.append(t.action)
            continue
        owners = {r.owner for r in by_action[t.action_name]}
        governs: dict[str, bool] = {}  # class -> is t the most specific template for it?
        for cls in set(classes.values()):
            chain = kb.ancestors(cls)
            if t.owner in chain:
                governs[cls] = next(c for c in chain if c in owners) == t.owner
        governed = sorted(o for o, c in classes.items() if governs.get(c))
        if not governed:
            excluded.append((t.name, f"overridden by {', '.join(r.name for r in rivals)} for every instance"))
            continue
        guard = f"{t.name}-applies"
        var, typ = t.self_param
        preds.append(Predicate(guard, ((var, typ),)))
        init.update(Atom(guard, (o,)) for o in governed)
        pre = And(*t.action.precondition.parts, Atom(guard, (var,)))
        actions.append(Action(t.action.name, t.action.params, pre, t.action.effect))
    return actions, preds, init


def _failure_guards(kb: KnowledgeBase, actions: list[Action], facts: list[tuple[str, ...]],
                    preds: dict[str, Predicate]) -> tuple[list[Action], list[Predicate], set[Atom]]:
    """Add ``(not (P ...))`` for failure predicates P that forbid a predicate Q the action needs or makes.

    A P of Q's arity forbids Q argument by argument (``unreachable`` forbids ``bound``). A P with more
    parameters forbids Q over those of its parameters named as Q's are (``(hinders ?n ?o ?m)`` forbids
    ``(bound ?o ?m)``): its active facts, projected onto them, become the static helper ``P-forbids-Q``,
    and the guard is ``(not (P-forbids-Q ...))``.

    :returns: the guarded actions, the helper predicates and their init atoms.
    :raises DomainError: for a P with fewer parameters than Q.
    :raises OntologyError: for a P with more that lacks a parameter named as Q's (its file and line).
    """
    present = {f[0] for f in facts}
    declared = {rec.name: rec for rec in kb.predicates()}
    rules = [(rec.name, q) for rec in declared.values() for q in rec.forbids if rec.name in present]
    if not rules:
        return actions, [], set()
    guard: dict[tuple[str, str], str] = {}
    helpers: list[Predicate] = []
    init: set[Atom] = set()
    for p, q in rules:
        if p not in preds or q not in preds or preds[p].arity < preds[q].arity:
            raise DomainError(f"predicate {p} forbids {q}, but has fewer parameters")
        guard[(p, q)] = p
        if preds[p].arity == preds[q].arity:
            continue
        names = [v for v, _ in preds[p].params]
        missing = [v for v, _ in preds[q].params if v not in names]
        if missing:
            raise OntologyError(f"predicate {p} forbids {q}, which has fewer parameters: {p} must name {q}'s "
                                f"parameters as {q} does (it has no {', '.join(missing)})",
                                path=declared[p].file, line=declared[p].line)
        at = [names.index(v) for v, _ in preds[q].params]
        guard[(p, q)] = f"{p}-forbids-{q}"
        helpers.append(Predicate(guard[(p, q)], preds[q].params))
        init |= {Atom(guard[(p, q)], tuple(f[1 + i] for i in at)) for f in facts if f[0] == p}
    out = []
    for act in actions:
        extra = []
        for p, q in rules:
            for atom in (*act.precondition.positive, *act.add_effects):
                if atom.pred == q:
                    extra.append(Not(Atom(guard[(p, q)], atom.args)))
        if extra:
            act = Action(act.name, act.params, And(*act.precondition.parts, *extra), act.effect)
        out.append(act)
    return out, helpers, init
