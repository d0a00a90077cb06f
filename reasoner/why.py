"""Ask why: the failure facts of a saved world explained, and one attempt of a trace.

:func:`explain_world` answers, for each failure fact (or one), from SPARQL over
the failure graph ``w:failures`` and the experience graph ``w:experience``
(:data:`QUERIES`; ``docs/closing-the-loop.md`` shows them so that users can
write their own): why it is there — the step and template that failed, the
reason with the colliding pair and obstacle, every alternative tried —,
whether it still holds (its geometry fingerprint against the current world,
and what moved if not), and which plan it changed: the steps the same run
executed afterwards (its experience records).

:func:`explain_attempt` finds one attempt in a trace's JSON (``pragmata run
--trace``): its plan and step, what was tried, how it went and why, why it came
where it did (``ordered_by``), what it continued from, whether it was executed,
and the failure fact its plan wrote (and, for a substitute, the needs it met).

:func:`explain_substitutions` answers, for a world (a scene), which objects
stand in for a class the world lacks and which are refused, need by need
(:mod:`reasoner.substitution`).
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any, Mapping

from kb import KnowledgeBase
from kb.errors import PragmataError
from kb.namespaces import PREFIXES
from kb.experience import order_number
from kb.records import ORDER_PARAMS

__all__ = ["QUERIES", "explain_attempt", "explain_substitutions", "explain_world"]

#: the SPARQL queries behind ``pragmata why`` (prefixes pc:, p:, w: are bound); ``?f`` is a failure node
QUERIES: dict[str, str] = {
    "facts": """SELECT ?f ?pred ?a1 ?a2 ?a3 ?status ?step ?template ?tried ?kind ?text ?pairA ?pairB ?obstacle
       ?run ?seed ?recorded WHERE { GRAPH w:failures {
  ?f a pc:Failure ; pc:factPredicate ?pred ; pc:arg1 ?a1 ; pc:status ?status ; pc:step ?step ;
     pc:alternativesTried ?tried ; pc:run ?run ; pc:recordedAt ?recorded ; pc:reason ?r .
  ?r pc:kind ?kind ; pc:text ?text .
  OPTIONAL { ?f pc:arg2 ?a2 } OPTIONAL { ?f pc:arg3 ?a3 } OPTIONAL { ?f pc:template ?template }
  OPTIONAL { ?f pc:seed ?seed }
  OPTIONAL { ?r pc:pairA ?pairA ; pc:pairB ?pairB } OPTIONAL { ?r pc:obstacle ?obstacle } } }
ORDER BY ?recorded ?f""",
    "tried": """SELECT ?rank ?attempt ?alternative ?outcome ?op ?kind ?obstacle WHERE { GRAPH w:failures {
  ?f pc:triedAlternative ?t . ?t pc:rank ?rank ; pc:attempt ?attempt ; pc:alternative ?alternative ;
     pc:outcome ?outcome .
  OPTIONAL { ?t pc:op ?op } OPTIONAL { ?t pc:reason ?r . ?r pc:kind ?kind OPTIONAL { ?r pc:obstacle ?obstacle } } } }
ORDER BY ?rank""",
    "changed": """SELECT ?changed ?robot WHERE { GRAPH w:failures {
  { ?f pc:changed ?changed } UNION { ?f pc:robotChanged ?robot } } }""",
    "plan_after": """SELECT ?e ?template ?args ?alternative WHERE { GRAPH w:experience {
  ?e a pc:Experience ; pc:run ?run ; pc:template ?template ; pc:args ?args ; pc:alternative ?alternative .
  FILTER NOT EXISTS { ?e pc:outcome ?outcome } } }""",
}


def _bind(query: str, **values: str) -> str:
    """``query`` with ``VALUES`` for the given variables (IRIs in ``<...>``, literals quoted)."""
    rows = " ".join(v if v.startswith("<") else json.dumps(v) for v in values.values())
    head = " ".join(f"?{k}" for k in values)
    at = query.index("{") + 1
    return query[:at] + f" VALUES ({head}) {{ ({rows}) }} " + query[at:]


_USER_CURIE = re.compile(r"([a-z][a-z0-9_-]*):(?!//)")


def _local(value: Any) -> str:
    """The name of a readable IRI: ``w:x`` and ``p:x`` are ``x``; ``my:x`` (a user's class namespace) is ``my.x``."""
    text = "" if value is None else str(value)
    for prefix in ("w:", "p:"):
        if text.startswith(prefix):
            return text[len(prefix):]
    m = _USER_CURIE.match(text)
    return f"{m.group(1)}.{text[m.end():]}" if m and m.group(1) not in PREFIXES else text


def fact_pattern(fact: str) -> list[str]:
    """The words of a fact to look for, ``(unreachable small_bottle`` or ``(unreachable small_bottle right_arm)``:
    a predicate and a prefix of its arguments, in parentheses (the closing one may be left out).

    :raises PragmataError: for anything else, naming the column (1-based) where it goes wrong.
    """
    text = fact.strip()
    lead = len(fact) - len(fact.lstrip())
    if not text.startswith("("):
        raise PragmataError(f"fact {fact!r}: column {lead + 1}: a fact starts with '(' as in "
                            "'(unreachable small_bottle right_arm)'")
    body = text[1:]
    if body.endswith(")"):
        body = body[:-1]
    for i, ch in enumerate(body):
        if ch in "()":
            raise PragmataError(f"fact {fact!r}: column {lead + 2 + i}: unexpected {ch!r}; a fact is one "
                                "'(predicate arg ...)' without nested parentheses")
    words = body.split()
    if not words:
        raise PragmataError(f"fact {fact!r}: column {lead + len(text) + 1}: no predicate; a fact is "
                            "'(predicate arg ...)'")
    return words


def _matches(fact: str | None, pred: str, args: list[str]) -> bool:
    if not fact:
        return True
    want = fact_pattern(fact)
    return want == [pred, *args][: len(want)]


def explain_world(kb: KnowledgeBase, fact: str | None = None) -> str:
    """Every failure fact of ``kb``'s world (or those matching ``fact``, e.g. ``(unreachable small_bottle)``)
    explained as text (see the module docstring).

    :raises PragmataError: when the world has no failure fact (matching ``fact``).
    """
    if fact:
        fact_pattern(fact)  # a malformed fact is an error, never a pattern that matches every fact
    kb.world.refresh_failures()
    out: list[str] = []
    facts = kb.query(QUERIES["facts"]).values()
    for row in facts:
        pred = _local(row["pred"])
        args = [_local(row[k]) for k in ("a1", "a2", "a3") if row.get(k)]
        if not _matches(fact, pred, args):
            continue
        iri = _iri(str(row["f"]))
        text = f"({' '.join([pred, *args])})"
        out.append(f"{text} — {row['status']}")
        where = f"step {row['step']}" + (f" ({_local(row.get('template'))})" if row.get("template") else "")
        seed = f", seed {row['seed']}" if row.get("seed") is not None else ""
        out.append(f"  written by run {row['run']}{seed} at {row['recorded']} when {where} failed after "
                   f"{row['tried']} alternative(s)")
        why = f"  why: {row['kind']}"
        if row.get("pairA"):
            why += f" between {row['pairA']} and {row['pairB']}"
        if row.get("obstacle"):
            why += f" (obstacle {_local(row['obstacle'])})"
        out += [why, f"  reason: {row['text']}"]
        tried = kb.query(_bind(QUERIES["tried"], f=iri)).values()
        if tried:
            out.append("  tried:")
            for t in tried:
                how = str(t["outcome"]) + (f" at {t['op']}" if t.get("op") else "")
                if t.get("kind"):
                    how += f": {t['kind']}" + (f" with {_local(t['obstacle'])}" if t.get("obstacle") else "")
                out.append(f"    {t['rank']}. {t['attempt']} {t['alternative']}: {how}")
        if row["status"] == "active":
            out.append("  still valid: yes — the robot and every pose it depends on are as recorded")
        else:
            changed = kb.query(_bind(QUERIES["changed"], f=iri)).values()
            what = [_local(c["changed"]) for c in changed if c.get("changed")]
            if any(c.get("robot") for c in changed):
                what.append("the robot or its base")
            out.append(f"  still valid: no — expired: {', '.join(what) or 'its geometry'} changed since")
        after = kb.query(_bind(QUERIES["plan_after"], run=str(row["run"]))).values()
        if after:
            steps = sorted(after, key=lambda r: order_number(str(r["e"])))
            out.append("  the plan it changed to (executed by the same run): " +
                       "; ".join(f"{_local(r['template'])} {r['args']} [{r['alternative']}]" for r in steps))
        else:
            out.append("  the plan it changed to: none executed by that run (no plan succeeded after it)")
        out.append("")
    if not out:
        which = f" matching {fact}" if fact else ""
        raise PragmataError(f"the world has no failure fact{which}; facts: " +
                            (", ".join(f"({_local(r['pred'])} {_local(r['a1'])} {_local(r.get('a2'))})".replace(" )", ")")
                                       for r in facts) or "none"))
    return "\n".join(out).rstrip() + "\n"


def _iri(short: str) -> str:
    from kb.namespaces import WORLD

    return f"<{WORLD}{short[2:]}>" if short.startswith("w:") else f"<{short}>"


def explain_attempt(trace: Mapping[str, Any] | Path, attempt: str) -> str:
    """One attempt of a trace (its JSON, or the file) explained as text (see the module docstring).

    :raises PragmataError: for a file that is not a trace, or an attempt id that is not in it.
    """
    if isinstance(trace, Path):
        try:
            data = json.loads(trace.read_text(encoding="utf-8"))
        except (OSError, ValueError) as e:
            raise PragmataError(f"{trace}: not a readable trace JSON ({e})") from None
        name = str(trace)
    else:
        data, name = dict(trace), "the trace"
    plans = data.get("plans") if isinstance(data, dict) else None
    if not isinstance(plans, list):
        raise PragmataError(f"{name}: not a pragmata trace (no 'plans')")
    executed = {x.get("attempt") for x in data.get("learned", []) if isinstance(x, dict)}
    ids: list[str] = []
    for plan in plans:
        for a in plan.get("attempts", []):
            ids.append(a.get("id", ""))
            if a.get("id") != attempt:
                continue
            steps = plan.get("steps", [])
            step = steps[a["step"]] if 0 <= a.get("step", -1) < len(steps) else a.get("template", "")
            from grounding.trace import plan_label  # how every view names a plan

            lines = [f"{attempt}: {plan_label(int(plan.get('replan') or 0))} ({plan.get('result')}), "
                     f"step {a.get('step', 0) + 1}: {step}",
                     f"  tried: {a.get('alternative')}", f"  outcome: {a.get('outcome')}"]
            if a.get("outcome") != "ok":
                reason = a.get("reason")
                if isinstance(reason, dict):  # a structured reason
                    reason = reason.get("text") or json.dumps(reason)
                lines.append(f"  failed at: {str(a.get('op', '')).split('(')[0] or '?'} — {reason}")
            params = a.get("params", {}) or {}
            if params.get("ordered_by"):
                lines.append(f"  tried when it was because of experience: {params['ordered_by']}")
            if params.get("substitution"):
                lines.append(f"  a substitute (no {params.get('substitute_for', '?')} in the world): "
                             f"{params['substitution']}")
            shown = {k: v for k, v in params.items() if k not in (*ORDER_PARAMS, "substitution")}
            if shown:
                lines.append(f"  parameters: {json.dumps(shown, sort_keys=True)}")
            lines.append(f"  continued from: {a.get('parent') or 'the start state'}")
            kids = [b.get("id") for b in plan.get("attempts", []) if b.get("parent") == attempt]
            if kids:
                lines.append(f"  followed by: {', '.join(kids)}")
            lines.append(f"  executed: {'yes' if attempt in executed else 'no'}")
            failure = plan.get("failure")
            if isinstance(failure, dict) and failure.get("step") == a.get("step"):
                lines.append(f"  its plan failed at this step and wrote {failure.get('fact')}: {failure.get('reason')}")
            return "\n".join(lines) + "\n"
    near = ", ".join(i for i in ids if i.split("_")[0] == attempt.split("_")[0])[:300]
    raise PragmataError(f"{name}: no attempt {attempt!r}; attempts: {near or ', '.join(ids)[:300] or 'none'}")


def explain_substitutions(kb: KnowledgeBase, obj: str | None = None) -> str:
    """Which objects of the world stand in for a template's missing class, and which are refused and why
    (every need with the class's value and the bound, the need's file and line); ``obj`` keeps one object.

    :raises PragmataError: for an ``obj`` the world does not have.
    """
    from .domain import build_task

    if obj is not None and not kb.world.has(obj):
        raise PragmataError(f"no object {obj!r} in the world")
    task = build_task(kb, None)
    out: list[str] = []
    for sub in task.substitutions:
        cands = [c for c in (*sub.accepted, *sub.refused) if obj is None or c.obj == obj]
        if not cands:
            continue
        out.append(f"{sub.template} {sub.parameter}: the world has no {sub.stands_for}; objects the header admits "
                   f"({sub.widened_to}) checked against its needs:")
        for c in cands:
            verdict = f"substitutes for {sub.stands_for}" if c.ok else "refused"
            out.append(f"  {c.obj} ({c.cls}): {verdict}")
            for chk in c.checks:
                n = chk.need
                place = f" [{n.file.name}:{n.line}]" if n.file is not None and n.line else ""
                out.append(f"    {'ok  ' if chk.ok else 'FAIL'} {chk.text()}{place}")
            for kind, why in c.unmet:
                out.append(f"    FAIL {why} [{kind}]")
    if not out:
        who = f" for {obj}" if obj is not None else ""
        out.append(f"no substitution{who}: every template whose class the world lacks states no property needs, "
                   "or the world has an object of each class a template needs")
    return "\n".join(out) + "\n"
