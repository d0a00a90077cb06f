"""The arm in the way as a fact: ``(hinders ?n ?o ?m)`` instead of ``(unreachable ?o ?m)``.

On a robot with two arms, grounding parks an idle arm that is in the way of the
other (at its home, then at a rest pose away from the other arm's goal:
:meth:`grounding.robot.Robot.simulate`). When that did not make any
alternative work, each failed alternative's reason names the arm in the way as
data (``FailureReason.blocker``). If *every* failed alternative of the step
names the same arm ``n`` of the robot, the cause of the failure is ``n``, not
the geometry between the moving arm ``m`` and the object ``o``: writing
``(unreachable o m)`` would claim that ``m`` cannot get hold of ``o`` at all,
which nothing showed (with ``n`` elsewhere it may well). What was shown is
written instead: ``(hinders n o m)``, "the arm ``n``, where the plan had left it
(its start, or where an earlier step put it), was in the way of every
alternative of ``m`` getting hold of ``o``, and parking it, where it could be
parked, did not make any of them work". Its reason is the
step's reason (naming ``n`` as ``pc:blocker``), its provenance and fingerprint
those of the step (:mod:`kb.failures`).

The planner acts on it through the predicate's declaration in the ontology
(``ontology/families.ttl``): ``hinders`` forbids ``bound`` over its parameters
``?o ?m`` (:func:`reasoner.domain._failure_guards`), so the next plan gives
``o`` to another arm — ``n`` itself, the one that was in the way, on a
two-armed robot. No action moves an idle arm by itself (moving it out of the
way is grounding's parking, and it was tried).

A failure where some alternative failed without the arm in the way (on a wall,
without an IK solution) keeps ``(unreachable o m)``: the arm was not the whole
cause. Only a failure whose every alternative names the arm is written this way.
"""

from __future__ import annotations

from kb import FailureReason, FailureRecord, KnowledgeBase

__all__ = ["HINDERS", "arm_in_the_way", "hinders_failure"]

#: the failure predicate for an arm in the way, declared in the ontology (``p:hinders``)
HINDERS = "hinders"


def arm_in_the_way(record: FailureRecord) -> str:
    """The one arm every failed alternative of ``record``'s step names as in the way (``pc:blocker``),
    never the moving arm itself, or ``""`` (no alternative failed, or one failed without that arm)."""
    failed = [t for t in record.tried if t.outcome == "failed"]
    arms = {t.reason.blocker if t.reason is not None else "" for t in failed}
    if len(arms) != 1:
        return ""
    (arm,) = arms
    return arm if arm not in record.args else ""


def hinders_failure(kb: KnowledgeBase, record: FailureRecord) -> FailureRecord | None:
    """``(hinders n o m)`` for a failure ``record`` ``(unreachable o m)`` whose every failed alternative had the
    arm ``n`` in the way (:func:`arm_in_the_way`), with ``record``'s provenance; ``None`` otherwise, or when
    the ontology declares no ``hinders`` failure predicate."""
    if record.predicate != "unreachable" or len(record.args) != 2:
        return None
    arm = arm_in_the_way(record)
    if not arm or not any(p.name == HINDERS and p.is_failure for p in kb.predicates()):
        return None
    obj, moving = record.args
    r = record.reason
    n = sum(1 for t in record.tried if t.outcome == "failed")
    text = (f"{arm} is in the way of {moving} getting hold of {obj}: each of {n} failed alternative(s) hit it, "
            f"and parking it, where it could be parked, did not make any of them work; {r.text}")
    reason = FailureReason(r.kind, text, r.pair, r.obstacle, r.numbers, arm)
    return FailureRecord(HINDERS, (arm, obj, moving), reason, record.tried,
                         tuple(dict.fromkeys((*record.depends_on, arm))), record.step, record.template,
                         record.run, record.seed, record.from_experience)
