"""Failure facts that cannot poison later runs: a fact that leaves the goal without a plan is re-examined once
(refuted: retracted; confirmed: kept with this run's evidence), and a failure that followed alternatives from
experience is checked without them before any fact is written, while the experience loses rank."""

from __future__ import annotations

from pathlib import Path

from kb import ExperienceRecord, FailureReason, FailureRecord, KnowledgeBase, load_kb, load_scene
from reasoner.run import run_task
from reasoner.solve import plan_goal

SCENES = Path(__file__).resolve().parents[2] / "scenes"
GOAL = "(on small_bottle tray)"
SETTINGS = {"execute": False}


def poisoned(kb: KnowledgeBase) -> None:
    """What the poisoning run left: a learned placement at the table's far edge made the next pick fail, and
    the run blamed the big bottle: ``(obstructs big_bottle small_bottle table)``, following experience."""
    kb.world.record_experience([ExperienceRecord(
        "_object.place", "big_bottle", "sample 1 at (0.950, 0.000)", '{"offset": [0.27, 0.0]}',
        ("big_bottle", "tray", "right_arm"), 0, "poisoner")])
    kb.world.add_failure(FailureRecord(
        "obstructs", ("big_bottle", "small_bottle", "table"),
        FailureReason("collision", text="big_bottle in the way of the pick", obstacle="big_bottle"),
        depends_on=("big_bottle", "small_bottle", "table"), run="poisoner", from_experience=True))


def test_the_poisoning_sequence_no_longer_ends_every_tray_run_with_no_plan() -> None:
    kb = load_kb(use_env=False)
    load_scene(kb, SCENES / "pick_and_place.yaml")
    poisoned(kb)
    assert not plan_goal(kb, GOAL).solved  # what every tray-goal run answered before: "no plan"
    lines: list[str] = []
    res = run_task(kb, GOAL, settings=SETTINGS, progress=lines.append)
    assert res.success and res.ending == "solved"
    assert res.reexamined == ({"fact": "(obstructs big_bottle small_bottle table)", "outcome": "refuted"},)
    assert any("no plan while (obstructs big_bottle small_bottle table) holds (weight 0" in x for x in lines)
    assert kb.world.failures() == []  # the false fact is retracted, not left to the next run
    assert kb.world.holds("on", "small_bottle", "tray")


def test_a_blocking_fact_that_is_true_is_confirmed_with_this_runs_evidence_and_a_false_one_refuted() -> None:
    kb = load_kb(use_env=False)
    load_scene(kb, SCENES / "pick_and_place_unreachable.yaml")
    reason = FailureReason("no_alternative", text="written by hand")
    # the left arm reaches into the cubby (its fact is false); the right arm does not (true); the least
    # confirmed fact is re-examined first: the right arm's (one run), not the left arm's (two runs)
    for run in ("earlier", "earlier too"):
        kb.world.add_failure(FailureRecord("unreachable", ("small_bottle", "left_arm"), reason,
                                           depends_on=("small_bottle",), run=run))
    kb.world.add_failure(FailureRecord("unreachable", ("small_bottle", "right_arm"), reason,
                                       depends_on=("small_bottle",), run="earlier2"))
    assert sorted(f.weight for f in kb.world.failures()) == [1, 2]
    assert not plan_goal(kb, GOAL).solved
    res = run_task(kb, GOAL, settings=SETTINGS, progress=lambda line: None)
    assert res.success
    assert res.reexamined == ({"fact": "(unreachable small_bottle right_arm)", "outcome": "confirmed"},
                              {"fact": "(unreachable small_bottle left_arm)", "outcome": "refuted"})
    # the left arm's fact is retracted; the right arm's stays, with this run's evidence beside the earlier one
    # (both expired now that the bottle stands on the tray, each with the geometry it was written for)
    facts = kb.world.failures()
    assert {f.fact for f in facts} == {("unreachable", "small_bottle", "right_arm")}
    runs = [e.run for f in facts for e in f.evidence]
    assert len(runs) == 2 and "earlier2" in runs


def test_a_failure_after_experience_is_checked_without_it_and_the_experience_loses_rank() -> None:
    kb = load_kb(use_env=False)
    load_scene(kb, SCENES / "pick_and_place_unreachable.yaml")
    # another geometry's lesson: ring_180 worked for the right arm (it cannot reach into the cubby)
    kb.world.record_experience([ExperienceRecord("_object.pick", "small_bottle", "grasp ring_180",
                                                 '{"grasp": "ring_180"}', ("small_bottle", "right_arm", "table"),
                                                 0, "elsewhere")])
    lines: list[str] = []
    res = run_task(kb, GOAL, settings=SETTINGS, progress=lines.append)
    assert res.success
    assert any("followed alternatives from experience (grasp ring_180)" in x for x in lines)
    first, second = res.trace.plans[0], res.trace.plans[1]
    assert first.attempts[0].alternative == "grasp ring_180"  # first because of experience ...
    assert "worked" in first.attempts[0].params["ordered_by"]
    assert all("ordered_by" not in a.params for a in second.attempts)  # ... then without experience
    (fact,) = kb.world.failures()  # written only after the check without experience
    assert fact.fact == ("unreachable", "small_bottle", "right_arm") and fact.weight == 1
    demoted = [e for e in kb.world.experience("_object.pick", "small_bottle")
               if e.alternative == "grasp ring_180" and "right_arm" in e.args]
    assert [e.outcome for e in demoted][-2:] == ["dead_end", "ok"]  # newer than the lesson: it ranks last now

