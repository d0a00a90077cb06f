"""The arm in the way as a fact: ``(hinders ?n ?o ?m)`` names the idle arm that was in the way, not the moving
arm, and the planner gives the object to another arm (reasoner/hinders.py, docs/failure-facts.md)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from kb import FailureReason, FailureRecord, KnowledgeBase, TriedAlternative, load_kb, load_scene
from kb.errors import OntologyError
from reasoner.hinders import arm_in_the_way, hinders_failure
from reasoner.pddl import format_domain, format_problem
from reasoner.run import run_task
from reasoner.solve import plan_goal

SCENES = Path(__file__).resolve().parents[2] / "scenes"


def _kb(scene: str, robot: str | None = None) -> KnowledgeBase:
    kb = load_kb(use_env=False)
    load_scene(kb, SCENES / f"{scene}.yaml", robot=robot)
    return kb


def _tried(n: int, blocker: str, *, clean: int = 0) -> tuple[TriedAlternative, ...]:
    """``n`` failed alternatives with ``blocker`` in the way, then ``clean`` that failed without any arm."""
    hit = FailureReason("collision", "collision between l_forearm_link and r_gripper_l_finger_link",
                        ("l_forearm_link", "r_gripper_l_finger_link"), "", (), blocker)
    wall = FailureReason("no_ik", "no IK for l_arm", (), "", (), "")
    return tuple(TriedAlternative(f"stack_{i}", f"grasp {i}", "failed", hit if i < n else wall, "plan_to")
                 for i in range(n + clean))


def test_only_a_failure_whose_every_alternative_names_the_arm_is_written_as_hinders() -> None:
    kb = _kb("tower", "pr2")
    reason = FailureReason("collision", "16 alternative(s) of step 4 failed",
                           ("l_forearm_link", "r_gripper_l_finger_link"), "", (), "r_arm")
    record = FailureRecord("unreachable", ("b3", "l_arm"), reason, _tried(3, "r_arm"), ("b3", "b2", "counter", "r_arm"),
                           4, "_block.stack", "r1", 0)
    assert arm_in_the_way(record) == "r_arm"
    written = hinders_failure(kb, record)
    assert written is not None and (written.predicate, *written.args) == ("hinders", "r_arm", "b3", "l_arm")
    assert written.reason.blocker == "r_arm" and written.reason.text.startswith("r_arm is in the way of l_arm")
    assert (written.tried, written.step, written.template, written.depends_on) == (
        record.tried, 4, "_block.stack", record.depends_on)
    # an alternative that failed without the arm in the way: the arm was not the whole cause, nothing is renamed
    assert hinders_failure(kb, replace(record, tried=_tried(3, "r_arm", clean=1))) is None
    assert hinders_failure(kb, replace(record, tried=())) is None  # no alternative at all
    assert hinders_failure(kb, replace(record, tried=_tried(2, "l_arm"))) is None  # never the moving arm itself
    assert hinders_failure(kb, replace(record, predicate="obstructs", args=("b2", "b3", "counter"))) is None


def test_hinders_forbids_only_the_moving_arm_getting_hold_of_the_object() -> None:
    # (hinders left_arm small_bottle right_arm): the right arm may not take the small bottle, the left arm may;
    # the planner reads it through the helper of its parameters ?o ?m, named as bound's are
    kb = _kb("pick_and_place")
    first = plan_goal(kb, "(on small_bottle tray)")
    assert first.solved and first.steps[0].args[:2] == ("small_bottle", "right_arm")
    why = FailureReason("collision", "left_arm in the way", ("right_arm_link4", "left_arm_link5"), "", (), "left_arm")
    kb.world.add_failure(FailureRecord("hinders", ("left_arm", "small_bottle", "right_arm"), why, _tried(2, "left_arm"),
                                       ("small_bottle", "table"), 1, "_object.pick", "r1", 0))
    assert kb.world.holds("hinders", "left_arm", "small_bottle", "right_arm")
    outcome = plan_goal(kb, "(on small_bottle tray)")
    assert outcome.solved, outcome.message
    assert [str(s) for s in outcome.steps] == ["_object.pick small_bottle left_arm table",
                                               "_object.place small_bottle tray left_arm"]
    assert "(hinders-forbids-bound small_bottle right_arm)" in format_problem(outcome.task.problem)
    assert "(not (hinders-forbids-bound ?o ?m))" in format_domain(outcome.task.domain)


def test_the_pr2_tower_names_the_arm_in_the_way_and_gives_it_the_block() -> None:
    """The PR2's tower, seed 0, its idle arm parked at home only (``park_away`` off: the tree before rest poses):
    r_arm stacked b2 and stays above the tower, and every stack of b3 by l_arm hits it, parked at home or not.
    That used to be written as the false ``(unreachable b3 l_arm)``; now the fact names the arm in the way,
    and the replan gives b3 to r_arm. Ground only."""
    kb = _kb("tower", "pr2")
    result = run_task(kb, "(and (on b2 b1) (on b3 b2))", robot="pr2", seed=0,
                      settings={"execute": False, "park_away": False})
    assert result.success, result.message
    assert result.failures == (("hinders", "r_arm", "b3", "l_arm"),)
    (fact,) = kb.world.failures()
    assert fact.fact == ("hinders", "r_arm", "b3", "l_arm") and fact.reason.blocker == "r_arm"
    assert fact.tried and all(t.reason is not None and t.reason.blocker == "r_arm" for t in fact.tried)
    first, second = result.trace.plans
    assert first.failure is not None and first.failure["fact"] == "(hinders r_arm b3 l_arm)"
    assert [str(s) for s in result.steps][2:] == ["_block.pick b3 r_arm counter", "_block.stack b3 b2 r_arm"]
    assert not kb.world.facts("unreachable")


def test_a_longer_failure_predicate_must_name_the_parameters_it_forbids(tmp_path: Path) -> None:
    # (stuck ?a ?x ?y) forbids bound (?o ?m) but names neither ?o nor ?m: refused, saying what it lacks
    (tmp_path / "stuck.ttl").write_text(
        "@prefix pc: <https://w3id.org/pragmata/core#> .\n@prefix p: <https://w3id.org/pragmata/object#> .\n"
        "@prefix owl: <http://www.w3.org/2002/07/owl#> .\n"
        'p:stuck a owl:ObjectProperty ; pc:predicate "(stuck ?a - _manipulator ?x - _object ?y - _manipulator)" ;\n'
        "    pc:forbids p:bound .\n")
    kb = load_kb([tmp_path], use_env=False)
    load_scene(kb, SCENES / "pick_and_place.yaml")
    why = FailureReason("collision", "left_arm in the way", (), "", (), "left_arm")
    kb.world.add_failure(FailureRecord("stuck", ("left_arm", "small_bottle", "right_arm"), why, (),
                                       ("small_bottle",), 1, "_object.pick", "r1", 0))
    with pytest.raises(OntologyError, match=r"stuck must name bound's parameters as bound does \(it has no \?o, \?m\)") \
            as err:
        plan_goal(kb, "(on small_bottle tray)")
    assert (Path(err.value.path or "").name, err.value.line) == ("stuck.ttl", 4)
