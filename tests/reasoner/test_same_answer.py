"""The same answer from every planner: what cannot be moved is never picked, whichever planner plans.

``movable`` is a derived predicate (``pc:unless pc:static`` in the ontology): the reasoner states
``(movable x)`` for every object whose class is not static, and the templates that take their
object away need it. Before, Fast Downward's plan for the kitchen picked up the sink.
The planning tests only read their worlds (``shared_world``: each scene loaded once for the module).
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import pytest

from kb import KnowledgeBase, Scene, WorldError, load_kb, load_scene
from reasoner.domain import build_task
from reasoner.solve import plan_goal

ROOT = Path(__file__).resolve().parents[2]
SCENES = sorted((ROOT / "scenes").glob("*.yaml"))
World = Callable[..., tuple[KnowledgeBase, Scene]]


@pytest.mark.parametrize("scene", SCENES, ids=[s.stem for s in SCENES])
def test_both_planners_give_the_same_plan_and_pick_nothing_static(scene: Path, shared_world: World) -> None:
    """The same plan from pyperplan and Fast Downward for every scene (after pragmata's arm assignment),
    so the same grounding and outcome for the same seed; no step of either takes a static object."""
    kb, sc = shared_world(scene)
    goal = sc.goal or ""
    plans = {p: plan_goal(kb, goal, planner=p) for p in ("pyperplan", "fd")}
    assert plans["pyperplan"].solved and plans["fd"].solved
    assert [str(s) for s in plans["pyperplan"].steps] == [str(s) for s in plans["fd"].steps]
    for step in plans["fd"].steps:
        action = plans["fd"].task.domain.action_map[step.template]
        if any(a.pred == "movable" for a in action.precondition.atoms()):
            assert not kb.get_prop(step.args[0], "static", default=False), step


def test_static_objects_are_not_movable_in_the_problem(shared_world: World) -> None:
    kb, sc = shared_world(ROOT / "scenes" / "kitchen.yaml")
    goal = sc.goal or ""
    task = build_task(kb, goal, prune=False)
    movable = {a.args[0] for a in task.problem.init if a.pred == "movable"}
    assert movable == {"cabbage"}  # counter, sink and stove are static; the robot's arms are no objects
    pick = task.domain.action_map["_object.pick"]
    assert "(movable ?o)" in str(pick.precondition)


def test_a_scene_cannot_state_a_derived_fact() -> None:
    kb = load_kb(use_env=False)
    load_scene(kb, ROOT / "scenes" / "kitchen.yaml")
    with pytest.raises(WorldError, match=r"\(movable sink\): movable is derived by the reasoner \(it holds unless "
                                         r"pc:static is true, .*families.ttl:\d+\)"):
        kb.world.assert_fact("movable", "sink")
    assert ("movable", "sink") not in set(kb.world.facts())
