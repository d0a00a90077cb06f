"""End to end: a failure fact written by a run, saved, loaded, constraining the plan, and expiring when
the obstacle it was derived from moves (the unreachable scene, real SAPIEN grounding)."""

from __future__ import annotations

from pathlib import Path

from kb import load_kb, load_scene
from reasoner.domain import build_task
from reasoner.pddl import format_domain, format_problem
from reasoner.run import run_task
from reasoner.solve import plan_goal

SCENES = Path(__file__).resolve().parents[2] / "scenes"
GOAL = "(on small_bottle tray)"

WHY = """SELECT ?o ?m ?kind ?a ?b ?obstacle ?status WHERE { GRAPH w:failures {
    ?f a pc:Failure ; pc:factPredicate p:unreachable ; pc:arg1 ?o ; pc:arg2 ?m ; pc:status ?status ;
       pc:reason [ pc:kind ?kind ; pc:pairA ?a ; pc:pairB ?b ; pc:obstacle ?obstacle ] } }"""


def test_a_failure_fact_constrains_the_plan_until_its_obstacle_moves(tmp_path: Path) -> None:
    kb = load_kb(use_env=False)
    load_scene(kb, SCENES / "pick_and_place_unreachable.yaml")
    res = run_task(kb, GOAL, seed=0, max_replans=0, settings={"execute": False})
    assert not res.success and "gave up after 0 replan(s)" in res.message  # replanning is bounded
    assert res.ending == "replans_used_up"
    assert "failures written: (unreachable small_bottle right_arm)" in res.message
    (f,) = kb.world.failures()
    assert f.fact == ("unreachable", "small_bottle", "right_arm") and not f.expired
    assert (f.reason.kind, f.reason.obstacle, f.step, f.template) == ("collision", "cubby", 1, "_object.pick")
    assert f.reason.pair and f.reason.pair[0].startswith("right_arm_") and f.reason.pair[1].split("/")[0] == "cubby"
    assert [t.attempt for t in f.tried][:2] == ["pick_1", "pick_2"] and all(t.outcome == "failed" for t in f.tried)
    assert {d.instance for d in f.dependencies} >= {"small_bottle", "cubby", "table"} and len(f.fingerprint) == 64

    saved = kb.world.save(tmp_path / "after.trig")
    loaded = load_kb(use_env=False)
    load_scene(loaded, saved)
    assert set(loaded.world.quads()) == set(kb.world.quads())
    rows = loaded.query(WHY).values()
    assert rows == [{"o": "w:small_bottle", "m": "w:right_arm", "kind": "collision", "a": f.reason.pair[0],
                     "b": f.reason.pair[1], "obstacle": "w:cubby", "status": "active"}]
    plan = plan_goal(loaded, GOAL)  # the fact constrains the plan: the left arm
    assert [str(s) for s in plan.steps] == ["_object.pick small_bottle left_arm table",
                                            "_object.place small_bottle tray left_arm"]
    assert "unreachable" in format_domain(plan.task.domain) and plan.task.failure_basis == ((f.node, f.fingerprint),)

    # Someone moves the cubby out of the way (an edit of the saved world through SPARQL) ...
    loaded.update("""DELETE { ?p pc:y ?y } INSERT { ?p pc:y -0.60 } WHERE { w:cubby pc:position ?p . ?p pc:y ?y }""")
    # ... the fact expires: queryable as expired with its provenance, no longer in the domain or problem
    again = plan_goal(loaded, GOAL)
    assert [str(s) for s in again.steps] == ["_object.pick small_bottle right_arm table",
                                             "_object.place small_bottle tray right_arm"]
    task = build_task(loaded, GOAL)
    assert "unreachable" not in format_domain(task.domain) + format_problem(task.problem)
    assert task.failure_basis == ()
    resaved = loaded.world.save(tmp_path / "moved.trig")
    check = load_kb(use_env=False)
    load_scene(check, resaved)
    expired = check.query("""SELECT ?o ?m ?changed ?kind ?step ?tried WHERE { GRAPH w:failures {
        ?f pc:status "expired" ; pc:arg1 ?o ; pc:arg2 ?m ; pc:changed ?changed ; pc:reason/pc:kind ?kind ;
           pc:step ?step ; pc:alternativesTried ?tried } }""").values()
    assert expired == [{"o": "w:small_bottle", "m": "w:right_arm", "changed": "w:cubby", "kind": "collision",
                        "step": "1", "tried": str(len(f.tried))}]
    assert check.world.facts("unreachable") == []


def test_no_plan_names_the_failure_facts_used_and_those_expired() -> None:
    from kb import FailureReason, FailureRecord, Pose

    kb = load_kb(use_env=False)
    load_scene(kb, SCENES / "pick_and_place.yaml")

    def unreachable(arm: str) -> None:
        kb.world.add_failure(FailureRecord("unreachable", ("small_bottle", arm), FailureReason("no_ik", "no IK")))

    unreachable("right_arm")
    kb.world.set_pose("small_bottle", kb.world.pose("small_bottle") * Pose.from_xyz_rpy((0.0, 0.05, 0.0)))
    unreachable("right_arm")
    unreachable("left_arm")
    out = plan_goal(kb, GOAL)
    assert not out.solved
    assert "known failures: (unreachable small_bottle left_arm), (unreachable small_bottle right_arm)" in out.message
    assert ("expired failure facts (their geometry changed; not used): (unreachable small_bottle right_arm) "
            "[small_bottle changed]") in out.message
    assert len(out.task.failure_basis) == 2
