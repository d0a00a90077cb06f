"""Experience makes the next run cheaper: what worked, what failed and what led nowhere reorders the
alternatives of the next run, each with the experience that caused its place (dispenser scene and the
crowded tray, seed 0)."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pyoxigraph as ox

from kb import KnowledgeBase, load_kb, load_scene
from kb.namespaces import EXPERIENCE_GRAPH, FAILURES_GRAPH
from kb.records import ORDER_PARAMS, ORDERED_BY, ORDERED_OUTCOME
from reasoner.doubts import from_experience
from reasoner.run import RunResult, run_task

SCENES = Path(__file__).resolve().parents[2] / "scenes"
GOAL = "(filled bowl ketchup)"


def test_the_second_run_of_the_dispenser_needs_at_most_half_the_attempts() -> None:
    kb = load_kb(use_env=False)
    load_scene(kb, SCENES / "serve_ketchup_dispenser.yaml")
    first = run_task(kb, GOAL, seed=0, settings={"execute": False})
    assert first.success, first.message
    records = kb.world.experience()
    outcomes = {r.outcome for r in records}
    assert outcomes == {"ok", "failed", "dead_end"}  # failures are kept as well as successes
    assert all(r.attempt for r in records)
    # the same kb's knowledge, the scene's world again (the first run filled the bowl)
    again = load_kb(use_env=False)
    load_scene(again, SCENES / "serve_ketchup_dispenser.yaml")
    again.world.record_experience(list(reversed(records)))
    assert [r.alternative for r in again.world.experience()] == [r.alternative for r in records]
    second = run_task(again, GOAL, seed=0, settings={"execute": False})
    assert second.success, second.message
    n1, n2 = len(first.trace.attempts), len(second.trace.attempts)
    assert n1 > 2 and n2 <= n1 / 2, (n1, n2)
    pick = second.trace.attempts[0]
    worked = next(r for r in records if r.outcome == "ok" and r.template == "_object.pick")
    assert pick.alternative == worked.alternative  # the grasp that worked comes first ...
    assert "worked" in pick.params["ordered_by"] and worked.node.rsplit("#", 1)[-1] in pick.params["ordered_by"]
    assert pick.params[ORDERED_OUTCOME] == "ok" and from_experience(pick)  # the outcome as data, not the sentence
    tried = [a.alternative for a in second.trace.attempts if a.template == "_object.pick"]
    failed = {r.alternative for r in records if r.outcome == "failed" and r.template == "_object.pick"}
    assert failed and not failed & set(tried)  # ... and those that failed for geometry are not reached
    kept = {k for r in again.world.experience() for k in json.loads(r.params)}
    assert kept and not kept & set(ORDER_PARAMS)  # not kept as parameters


def test_the_second_run_of_the_crowded_tray_needs_at_most_half_the_attempts(
        crowded_run: tuple[KnowledgeBase, RunResult]) -> None:
    kb, first = crowded_run
    assert first.success and first.trace.replans == 1, first.message  # it had to find the obstacle
    # what a saved world keeps besides the world: the failure facts and the experience, onto the scene's start
    learned = [q for g in (FAILURES_GRAPH, EXPERIENCE_GRAPH) for q in kb.store.quads(None, None, None, ox.NamedNode(g))]
    again = load_kb(use_env=False)
    load_scene(again, SCENES / "pick_and_place_crowded.yaml")
    again.store.add(learned)
    again.world.refresh_failures()
    assert again.world.holds("obstructs", "medium_bottle", "small_bottle", "narrow_tray")  # the same geometry
    second = run_task(again, "(on small_bottle narrow_tray)", seed=0, settings={"execute": False})
    assert second.success, second.message
    n1, n2 = len(first.trace.attempts), len(second.trace.attempts)
    assert n1 > 2 * len(first.steps) and n2 <= n1 / 2, (n1, n2)
    assert second.trace.replans == 0 and [str(s) for s in second.steps] == [str(s) for s in first.steps]
    # each step's first alternative is the one that was executed in the first run, and it works again
    executed = {x["template"] + " " + " ".join(x["args"]): x["params"] for x in first.trace.learned}
    for a in second.trace.attempts:
        assert a.ok and "worked" in a.params["ordered_by"], (a.id, a.alternative, a.reason)
        assert from_experience(a)
    for item in second.trace.learned:
        before = executed[item["template"] + " " + " ".join(item["args"])]
        assert item["params"].get("grasp") == before.get("grasp")
        assert item["params"].get("offset") == before.get("offset")



def test_a_tray_covered_by_what_no_earlier_step_moved_is_no_reason_to_doubt_experience() -> None:
    # the crowded tray with its experience alone (no failure facts): every grasp experience put first works,
    # then the tray has no free spot. No order of grasps could free it, so the run writes the obstacle fact at
    # once instead of grounding the plan again without experience (measured: 22 attempts before, 12 now,
    # against the first run's 18; docs/closing-the-loop.md)
    from grounding.engine import Failure
    from reasoner.doubts import covered_regardless
    from reasoner.obstacles import moved_objects
    from reasoner.solve import PlanStep, plan_goal

    kb = load_kb(use_env=False)
    load_scene(kb, SCENES / "pick_and_place_crowded.yaml")
    task = plan_goal(kb, "(on small_bottle narrow_tray)").task
    pick = PlanStep("_object.pick", ("small_bottle", "right_arm", "table"))
    moved = PlanStep("_object.place", ("medium_bottle", "narrow_tray", "right_arm"))
    covered = Failure("small_bottle", "right_arm", 1, "_object.place", "no free spot", "", kind="no_alternative",
                      in_the_way=("medium_bottle",))
    assert covered_regardless(covered, moved_objects(kb, task, [pick]))
    assert moved_objects(kb, task, [moved, pick]) == ("medium_bottle", "small_bottle")  # the ?o of their (on ?o ?t)
    assert not covered_regardless(covered, moved_objects(kb, task, [moved, pick]))  # an earlier step put it there
    assert not covered_regardless(replace(covered, kind="collision"), ())  # alternatives that failed
    assert not covered_regardless(replace(covered, in_the_way=()), ())


def test_what_a_step_moves_is_read_from_its_actions_effects_not_from_its_first_argument() -> None:
    # the dispenser's serve is about the dispenser (its first parameter) and changes no (on ?o ?t): it moves
    # nothing that stays moved; the pick of the bowl moves the bowl
    from reasoner.obstacles import moved_objects
    from reasoner.solve import PlanStep, plan_goal

    kb = load_kb(use_env=False)
    load_scene(kb, SCENES / "serve_ketchup_dispenser.yaml")
    outcome = plan_goal(kb, GOAL)
    assert outcome.solved, outcome.message
    serve = next(s for s in outcome.steps if s.template == "_dispenser.serve")
    assert moved_objects(kb, outcome.task, [serve]) == ()
    picks = [s for s in outcome.steps if s.template == "_object.pick"]
    assert picks and moved_objects(kb, outcome.task, picks) == tuple(dict.fromkeys(s.args[0] for s in picks))
    assert moved_objects(kb, outcome.task, [PlanStep(serve.template, serve.args)]) == ()


def test_what_experience_said_of_an_alternative_is_read_from_its_data_not_its_sentence() -> None:
    from grounding.trace import Attempt

    def attempt(**params: str) -> Attempt:
        return Attempt("pick_1", 0, "_object.pick", "grasp ring_0", {"grasp": "ring_0", **params}, "ok")

    assert from_experience(attempt(**{ORDERED_BY: "experience_3_ab: worked (attempt pick_2, seed 0)",
                                      ORDERED_OUTCOME: "ok"}))
    # a record that worked but led nowhere, or one that failed, did not put it first, whatever the sentence says
    assert not from_experience(attempt(**{ORDERED_BY: "experience_3_ab: worked (attempt pick_2, seed 0)",
                                          ORDERED_OUTCOME: "dead_end"}))
    assert not from_experience(attempt(**{ORDERED_BY: "drawn away from 2 spot(s) that failed before"}))
    assert not from_experience(attempt())
