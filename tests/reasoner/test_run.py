"""The plan–ground–replan loop on the paper's scenes, in real SAPIEN, seeded."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import pytest

from grounding.bodies import BODIES
from grounding.reasons import Reason
from grounding.trace import validate
from grounding.sim import SimScene
from grounding.world_scene import object_specs
from kb import GroundingError, KnowledgeBase, load_kb, load_scene
from paper_runs import Run
from reasoner.run import EXPERIENCE_GRAPH, RunResult, run_task

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "tests" / "fixtures"
SCENES = ROOT / "scenes"

GOAL = "(on small_bottle tray)"


def world(scene: Path, extra: list[Path] | None = None) -> KnowledgeBase:
    kb = load_kb(extra or [], use_env=False)
    load_scene(kb, scene)
    return kb


@pytest.fixture(scope="module")
def pnp(pick_and_place_run: Run) -> tuple[KnowledgeBase, RunResult]:
    """The session's executed pick-and-place run (tests/conftest.py: its goal is :data:`GOAL`, seed 0)."""
    assert pick_and_place_run.result.trace.goal == GOAL
    return pick_and_place_run.kb, pick_and_place_run.result


@pytest.fixture(scope="module")
def unreachable() -> tuple[KnowledgeBase, RunResult]:
    kb = world(SCENES / "pick_and_place_unreachable.yaml")
    return kb, run_task(kb, GOAL, seed=0, settings={"execute": False})


def test_backtracks_from_place_to_pick_and_succeeds(pnp: tuple[KnowledgeBase, RunResult]) -> None:
    _, res = pnp
    assert res.success, res.message
    assert res.ending == "solved"
    assert [str(s) for s in res.steps] == ["_object.pick small_bottle right_arm table",
                                           "_object.place small_bottle tray right_arm"]
    tr = res.trace
    assert tr.backtracks >= 1 and tr.replans == 0
    (plan,) = tr.plans
    first = plan.attempts[0]
    assert (first.id, first.outcome, first.alternative) == ("pick_1", "ok", "grasp ring_180")
    under_first = [a for a in plan.attempts if a.parent == "pick_1"]
    assert [a.id for a in under_first] == ["place_1", "place_2", "place_3"]  # three samples, then back to pick
    assert all(not a.ok and "big_bottle" in a.reason for a in under_first)
    assert any(a.template == "_object.pick" and not a.ok for a in plan.attempts)  # a grasp that cannot be had
    picks = [a for a in plan.attempts if a.step == 0]
    for p in picks:  # the tree: every place hangs under a successful pick, at most three per pick
        kids = [a for a in plan.attempts if a.parent == p.id]
        assert (len(kids) <= 3) and (p.ok or not kids)
    assert plan.attempts[-1].ok and plan.attempts[-1].template == "_object.place"
    assert tr.final_attempts() == (plan.attempts[-1].parent, plan.attempts[-1].id)
    text = tr.tree()
    assert "├─ place_1" in text and "└─ place_3" in text and text.count(" *") == 2


def test_world_graph_has_the_small_bottle_on_the_tray(pnp: tuple[KnowledgeBase, RunResult]) -> None:
    kb, res = pnp
    facts = kb.world.facts()
    assert ("on", "small_bottle", "tray") in facts and ("on", "small_bottle", "table") not in facts
    assert ("free", "right_arm") in facts and not any(f[0] == "bound" for f in facts)
    tray = kb.world.pose("tray")
    on_tray = tray.inv() * kb.world.pose("small_bottle")
    assert abs(on_tray.p[0]) <= 0.124 and abs(on_tray.p[1]) <= 0.094 and on_tray.p[2] == pytest.approx(0.01, abs=1e-3)
    assert "(on small_bottle tray)" in res.trace.final_facts


def test_both_bottles_rest_collision_free_in_sapien(pnp: tuple[KnowledgeBase, RunResult]) -> None:
    kb, _ = pnp
    specs = object_specs(kb)
    sim = SimScene("justin", specs)
    sim.step(480)
    for name in ("small_bottle", "big_bottle"):
        assert sim.contacts(name) == {"tray"}, f"{name} touches {sim.contacts(name)}"
        moved = sim.get_pose(name).distance(kb.world.pose(name))
        assert moved[0] < 0.005 and moved[1] < 0.05, f"{name} settled {moved} away from its world pose"


def test_execution_ends_where_the_simulation_said(pnp: tuple[KnowledgeBase, RunResult]) -> None:
    _, res = pnp
    ex = res.execution
    assert ex is not None and ex.ok, ex.message if ex else "not executed"
    assert max(d for d, _ in ex.deviations.values()) < 0.01
    assert res.trace.times["execution"] > 0 and res.trace.execution["ok"]


@pytest.mark.parametrize("seed", [3, 7])
def test_a_planned_approach_does_not_brush_the_object_over(seed: int) -> None:
    """Seeds 3 and 7 once planned the path to the pre-grasp pose with the fingers allowed to touch the
    small bottle: the physics tipped it over, the grasp missed and the big bottle was knocked off the tray."""
    res = run_task(world(SCENES / "pick_and_place.yaml"), GOAL, seed=seed)
    assert res.success, res.message
    assert res.execution is not None and res.execution.ok and not res.execution.problems, res.execution


def test_successful_parameters_are_recorded(pnp: tuple[KnowledgeBase, RunResult]) -> None:
    kb, res = pnp
    learned = {x["template"]: x for x in res.trace.learned}
    assert set(learned) == {"_object.pick", "_object.place"}
    assert learned["_object.pick"]["class"] == "small_bottle" and learned["_object.pick"]["params"]["grasp"]
    assert "placement" in learned["_object.place"]["params"]
    rows = kb.query(f"""SELECT ?t ?c ?alt WHERE {{ GRAPH <{EXPERIENCE_GRAPH}> {{
        ?e a pc:Experience ; pc:template ?t ; pc:class ?c ; pc:alternative ?alt
        FILTER NOT EXISTS {{ ?e pc:outcome ?o }} }} }} ORDER BY ?t""").values()
    assert [(r["t"], r["c"]) for r in rows] == [("p:_object.pick", "p:small_bottle"), ("p:_object.place", "p:small_bottle")]
    assert rows[0]["alt"] == learned["_object.pick"]["alternative"]


def test_same_seed_same_trace(pnp: tuple[KnowledgeBase, RunResult], caplog: pytest.LogCaptureFixture) -> None:
    _, res = pnp
    with caplog.at_level(logging.INFO, logger="pragmata.progress"):
        again = run_task(world(SCENES / "pick_and_place.yaml"), GOAL, seed=0, settings={"execute": False})
    # without a progress callback the run reports to the pragmata.progress logger
    progress = [r.getMessage() for r in caplog.records if r.name == "pragmata.progress"]
    assert progress[0] == "planning (on small_bottle tray)" and any("no alternative left" in m for m in progress)
    key = [(a.id, a.alternative, a.outcome, a.reason, a.op, a.parent) for a in res.trace.attempts]
    assert [(a.id, a.alternative, a.outcome, a.reason, a.op, a.parent) for a in again.trace.attempts] == key


def test_trace_json_has_the_schema_keys(pnp: tuple[KnowledgeBase, RunResult]) -> None:
    _, res = pnp
    data = res.trace.to_json()
    assert {"scene", "goal", "seed", "robot", "planner", "success", "backtracks", "replans", "message", "times",
            "counts", "plans", "final_facts", "learned"} <= set(data)
    assert set(data["times"]) == {"planning", "ik", "collision", "motion", "execution", "total"}
    assert set(data["counts"]) == {"ik", "collision", "motion", "motion_checks"} and data["counts"]["motion"] > 0
    assert data["counts"]["motion_checks"] > 0  # the RRT's work, in collision checks
    plan = data["plans"][0]
    assert {"replan", "steps", "result", "failure", "attempts"} <= set(plan) and plan["result"] == "success"
    assert set(plan["attempts"][0]) == {"id", "step", "template", "alternative", "params", "outcome", "reason", "op",
                                        "parent"}
    assert data["scene"] == "pick_and_place" and data["seed"] == 0 and data["robot"] == "justin"
    assert (data["format"], data["version"]) == ("pragmata-trace", 2)
    validate(json.loads(json.dumps(data)))  # as written to a file


def test_failure_reasons_are_data(pnp: tuple[KnowledgeBase, RunResult]) -> None:
    """Every failed attempt carries a kind and its fields; the sentence is rendered from them."""
    _, res = pnp
    failed = [a for a in res.trace.attempts if not a.ok]
    assert failed and all(a.why is not None and a.reason == a.why.text() for a in failed)
    under_first = [a.why for a in res.trace.attempts if a.parent == "pick_1"]  # the three places next to big_bottle
    assert len(under_first) == 3
    assert all(w is not None and w.kind in ("no_ik", "collision") and w.pair is not None and "big_bottle" in w.pair
               and w.arm == "right_arm" and w.target is not None for w in under_first)
    for a in failed:
        data = a.to_json()["reason"]
        assert Reason.from_json(data) == a.why and data["text"] == a.reason


def test_a_trace_that_breaks_the_schema_is_named(pnp: tuple[KnowledgeBase, RunResult]) -> None:
    _, res = pnp
    data = json.loads(json.dumps(res.trace.to_json()))
    data["plans"][0]["attempts"][1]["reason"] = {"kind": "bad_luck", "text": "?"}
    with pytest.raises(GroundingError, match="run.json: not a valid pragmata trace v2 at plans/0/attempts/1/reason"):
        validate(data, source="run.json")
    data = json.loads(json.dumps(res.trace.to_json()))
    path = next(seg for seg in data["motion"]["segments"] if seg["kind"] == "path")
    del path["rows"]
    with pytest.raises(GroundingError, match="at motion"):
        validate(data)


def test_unreachable_right_arm_is_written_and_the_left_arm_replans(
        unreachable: tuple[KnowledgeBase, RunResult]) -> None:
    kb, res = unreachable
    assert res.success, res.message
    assert res.failures == (("unreachable", "small_bottle", "right_arm"),)
    (failure,) = kb.world.failures()
    assert failure.fact == ("unreachable", "small_bottle", "right_arm")
    assert "_object.pick small_bottle right_arm table" in failure.reason.text and failure.reason.obstacle == "cubby"
    assert (failure.tried[0].attempt, failure.tried[0].alternative, failure.tried[0].outcome) == \
        ("pick_1", "grasp ring_180", "failed")
    # the run moved the bottle onto the tray: the fact, derived at the table, has expired
    assert failure.expired and failure.changed == ("small_bottle",)
    assert not kb.world.holds("unreachable", "small_bottle", "right_arm")
    assert [str(s) for s in res.steps] == ["_object.pick small_bottle left_arm table",
                                           "_object.place small_bottle tray left_arm"]
    first, second = res.trace.plans
    assert first.result == "failed" and first.failure["fact"] == "(unreachable small_bottle right_arm)"
    assert first.failure["kind"] == "collision" and first.failure["obstacles"][0] == "cubby"
    assert second.replan == 1 and second.result == "success" and res.trace.replans == 1
    assert ("on", "small_bottle", "tray") in kb.world.facts()


def test_a_goal_out_of_reach_is_refused_before_planning_with_why() -> None:
    # the small bottle beyond both arms' reach: no grasp frame of it has an IK solution for either arm, so the
    # run says so before any search (it used to plan, ground, write both unreachable facts and re-examine them)
    kb = world(FIXTURES / "grounding" / "out_of_reach.yaml")
    res = run_task(kb, GOAL, seed=0, max_replans=3)
    assert not res.success and res.ending == "out_of_reach"
    assert not res.trace.plans and res.failures == () and list(kb.world.failures()) == []
    assert "small_bottle is out of reach" in res.message
    assert "right_arm" in res.message and "left_arm" in res.message
    assert ("on", "small_bottle", "table") in kb.world.facts()  # nothing else changed


def test_a_body_that_raises_leaves_the_world_as_it_was(monkeypatch: pytest.MonkeyPatch) -> None:
    kb = world(SCENES / "pick_and_place.yaml")
    before = kb.world.snapshot()

    def broken(ctx, o, t, m):  # type: ignore[no-untyped-def]
        raise ZeroDivisionError("bad placement data")

    monkeypatch.setitem(BODIES, "object.place", broken)
    with pytest.raises(GroundingError, match=r"step 2 \(_object.place small_bottle tray right_arm\): template "
                                             r"_object.place, body 'object.place' raised ZeroDivisionError: bad "
                                             r"placement data"):
        run_task(kb, GOAL, seed=0)
    assert set(kb.world.snapshot().quads) == set(before.quads)


def test_an_object_without_geometry_is_an_error_and_changes_nothing() -> None:
    kb = world(FIXTURES / "grounding" / "ghost.yaml", [FIXTURES / "grounding" / "ghost"])
    before = kb.world.snapshot()
    with pytest.raises(GroundingError, match="object 'ghost' .* has no geometry"):
        run_task(kb, GOAL, seed=0)
    assert set(kb.world.snapshot().quads) == set(before.quads)


@pytest.mark.parametrize("kwargs", [{"seed": -1}, {"seed": 1.5}, {"seed": True}, {"max_replans": -2}])
def test_run_task_refuses_a_bad_seed_or_replan_count_before_any_work(kwargs: dict[str, object]) -> None:
    kb = world(SCENES / "pick_and_place.yaml")
    before = kb.world.snapshot()
    name = next(iter(kwargs))
    with pytest.raises(ValueError, match=f"run_task: {name} must be a whole number >= 0, not {kwargs[name]!r}"):
        run_task(kb, GOAL, **kwargs)  # type: ignore[arg-type]
    assert kb.world.snapshot() == before
