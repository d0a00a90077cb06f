"""The backtracking grounder with scripted bodies: order of attempts, tree, budget, blame, seeds, faults.

The bodies here are registered for the test only; their alternatives succeed
(no operation, or ``bind`` of a cube at the fingertips) or fail (``release``
of the table, which the hand does not hold), so the engine's logic is tested on real robot operations without
motion planning.
"""

from __future__ import annotations

from pathlib import Path

from typing import Callable

import pytest

from grounding.bodies import BODIES, BodyContext
from grounding.engine import Grounder, StepSpec
from grounding.ops import Alternative, bind, release
from grounding.robot import Robot
from grounding.simstate import Settings
from grounding.sim import ObjectSpec
from grounding.world_scene import load_robot, object_specs
from kb import GroundingError, KnowledgeBase, Pose, load_kb, load_scene
from kb.values import Geometry, Shape

ROOT = Path(__file__).resolve().parents[2]
SCENES = ROOT / "scenes"

ARM = "right_arm"


@pytest.fixture(scope="module")
def world() -> tuple[KnowledgeBase, Robot]:
    """The pick-and-place world plus a cube floating in the right hand's reach (it is bound, never moved)."""
    kb = load_kb(use_env=False)
    load_scene(kb, SCENES / "pick_and_place.yaml")
    model = load_robot(kb, "justin")
    at_hand = model.fk(ARM, model.arm(ARM).home)
    cube = ObjectSpec("cube", Geometry((Shape("box", size=(0.03, 0.03, 0.03)),)), Pose(at_hand.p), mass=0.1)
    return kb, Robot(model, (*object_specs(kb), cube), settings=Settings(max_attempts=40))


def ok(label: str, **params: object) -> Alternative:
    return Alternative(label, (), dict(params))


def hold(label: str, grasp: str) -> Alternative:
    """Succeeds: the hand takes the cube at its fingertips."""
    return Alternative(label, (bind(ARM, "cube"),), {"grasp": grasp})


def bad(label: str) -> Alternative:
    """Fails: the hand lets go of the table, which it does not hold."""
    return Alternative(label, (release(ARM, "table"),), {})


def register(monkeypatch: pytest.MonkeyPatch, name: str, fn: Callable[..., Alternative | None]) -> None:
    monkeypatch.setitem(BODIES, name, fn)


def steps(*actions: str) -> list[StepSpec]:
    return [StepSpec(f"_object.{a}", f"test.{a}", a, ("small_bottle", ARM)) for a in actions]


def pick_body(ctx: BodyContext, o: str, m: str) -> Alternative | None:
    """g1 holds, g2 fails, g3 holds; then no alternative is left."""
    menu = {"g1": hold("grasp g1", "g1"), "g2": bad("grasp g2"), "g3": hold("grasp g3", "g3")}
    for name, alt in menu.items():
        if name not in ctx.history:
            ctx.history.append(name)
            return alt
    return None


def place_body(ctx: BodyContext, o: str, m: str) -> Alternative | None:
    """Two samples per call; they fit only when the object is held by grasp g3."""
    if len(ctx.history) >= 2:
        return None
    ctx.history.append(f"sample {len(ctx.history) + 1}")
    held = ctx.holding(m)
    label = f"sample {len(ctx.history)}"
    return ok(label, r=float(ctx.rng.random())) if held and held[1] == "g3" else bad(label)


def test_backtracks_from_place_to_pick_like_fig5(world: tuple[KnowledgeBase, Robot],
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    kb, robot = world
    register(monkeypatch, "test.pick", pick_body)
    register(monkeypatch, "test.place", place_body)
    res = Grounder(kb, robot, seed=0).ground(steps("pick", "place"), robot.initial_state())
    assert res.success and res.backtracks == 1
    got = [(a.id, a.alternative, a.outcome, a.parent) for a in res.attempts]
    assert got == [
        ("pick_1", "grasp g1", "ok", None),
        ("place_1", "sample 1", "failed", "pick_1"),
        ("place_2", "sample 2", "failed", "pick_1"),
        ("pick_2", "grasp g2", "failed", None),
        ("pick_3", "grasp g3", "ok", None),
        ("place_3", "sample 1", "ok", "pick_3"),  # a fresh history: the re-entered step samples anew
    ]
    assert res.attempts[1].reason == "right_arm does not hold table" and res.attempts[1].op == "release(right_arm, table)"
    assert [c.attempt for c in res.chosen] == ["pick_3", "place_3"]
    assert res.final.held[ARM].grasp == "g3"


def test_no_alternative_left_blames_the_deepest_step(world: tuple[KnowledgeBase, Robot],
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    kb, robot = world
    register(monkeypatch, "test.pick", pick_body)
    register(monkeypatch, "test.place", lambda ctx, o, m: None if len(ctx.history) >= 2 else
             (ctx.history.append("s"), bad("sample"))[1])
    res = Grounder(kb, robot, seed=0).ground(steps("pick", "place"), robot.initial_state())
    assert not res.success and res.backtracks == 2
    assert [a.id for a in res.attempts] == ["pick_1", "place_1", "place_2", "pick_2", "pick_3", "place_3", "place_4"]
    f = res.failure
    assert f is not None and (f.obj, f.manipulator, f.step) == ("table", ARM, 1)
    assert "4 alternative(s) of step 2 (_object.place small_bottle right_arm) failed" in f.reason
    assert "pick_2 grasp g2: failed" in f.tried
    assert "no geometric alternative is left" in res.message


def test_attempts_are_bounded(world: tuple[KnowledgeBase, Robot], monkeypatch: pytest.MonkeyPatch) -> None:
    kb, robot = world
    register(monkeypatch, "test.pick", lambda ctx, o, m: bad("again and again"))
    res = Grounder(kb, robot, seed=0).ground(steps("pick"), robot.initial_state())
    assert not res.success and len(res.attempts) == robot.settings.max_attempts == 40
    assert "budget of 40 attempts is used up" in res.message


def test_same_seed_same_draws_and_ids_count_across_plans(world: tuple[KnowledgeBase, Robot],
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    kb, robot = world
    register(monkeypatch, "test.pick", pick_body)
    register(monkeypatch, "test.place", place_body)

    def draws(seed: int) -> list[tuple[str, object]]:
        res = Grounder(kb, robot, seed=seed).ground(steps("pick", "place"), robot.initial_state())
        return [(a.id, a.params.get("r")) for a in res.attempts]

    assert draws(3) == draws(3)
    assert draws(3) != draws(4)
    g = Grounder(kb, robot, seed=0)
    g.ground(steps("pick", "place"), robot.initial_state())
    again = g.ground(steps("pick", "place"), robot.initial_state(), replan=1)
    assert again.attempts[0].id == "pick_4"  # numbering continues over the plans of a run


def test_a_body_that_raises_names_template_and_step(world: tuple[KnowledgeBase, Robot],
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    kb, robot = world
    register(monkeypatch, "test.pick", pick_body)

    def broken(ctx: BodyContext, o: str, m: str) -> Alternative | None:
        return {}["no such grasp"]  # type: ignore[no-any-return]

    register(monkeypatch, "test.place", broken)
    with pytest.raises(GroundingError, match=r"step 2 \(_object.place small_bottle right_arm\): template "
                                             r"_object.place, body 'test.place' raised KeyError"):
        Grounder(kb, robot, seed=0).ground(steps("pick", "place"), robot.initial_state())
    register(monkeypatch, "test.place", lambda ctx, o, m: "not an alternative")
    with pytest.raises(GroundingError, match=r"step 2 .* returned str, not an Alternative or None"):
        Grounder(kb, robot, seed=0).ground(steps("pick", "place"), robot.initial_state())


def test_a_body_missing_knowledge_is_a_failure_of_its_own_kind(world: tuple[KnowledgeBase, Robot],
                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    """An OntologyError in a body (the knowledge lacks what it reads) ends grounding with reason ``knowledge``,
    from which no failure fact is derived; it is no exception that ends the run."""
    kb, robot = world
    register(monkeypatch, "test.pick", pick_body)

    def reads_a_missing_frame(ctx: BodyContext, o: str, m: str) -> Alternative | None:
        ctx.kb.get_prop(o, "taskFrame", key="no_such_frame")  # raises OntologyError
        return None

    register(monkeypatch, "test.place", reads_a_missing_frame)
    res = Grounder(kb, robot, seed=0).ground(steps("pick", "place"), robot.initial_state())
    assert not res.success and res.failure is not None
    f = res.failure
    assert f.kind == "knowledge" and not f.writes_fact and f.step == 1 and f.obj == "small_bottle"
    assert f.cause is not None and f.cause.kind == "knowledge" and "no_such_frame" in f.cause.detail
    assert f.to_json()["fact"] == "" and "lacks what the step needs" in res.message


def test_a_step_whose_alternatives_all_hit_what_an_earlier_step_moved_goes_back_to_that_step() -> None:
    from grounding.engine import _culprit
    from grounding.simstate import SimState
    from kb import FailureReason, TriedAlternative

    def state(**at: float) -> SimState:
        return SimState({n: Pose((x, 0.0, 0.0)) for n, x in at.items()}, {}, {})

    # steps: pick b, place b (b moves), pick t (t moves); step 3 (place t) then fails
    states = [state(b=0.0, t=1.0), state(b=0.5, t=1.0), state(b=0.9, t=1.0), state(b=0.9, t=1.5), None]

    def hit(x: str, kind: str = "collision") -> TriedAlternative:
        return TriedAlternative("place_1", "sample 1", "failed", FailureReason(kind, "", ("arm_link", x), x))

    assert _culprit(states, 3, [hit("b"), hit("b")]) == (1, "b")  # the placement of b, not the pick of t
    assert _culprit(states, 3, [hit("b"), hit("walls")]) is None  # something the plan did not move was hit too
    assert _culprit(states, 3, [hit("b"), hit("t")]) is None  # two objects the plan moved: no one step to blame
    assert _culprit(states, 3, [hit("b"), hit("", "no_ik")]) is None  # one failed otherwise
    assert _culprit(states, 3, []) is None
    assert _culprit(states, 2, [hit("b")]) is None  # the step before: the usual way back
