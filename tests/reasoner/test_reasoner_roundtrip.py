"""Every scene: the generated domain and problem parse back to the same model, and both planners
return a plan that :func:`validate_plan` accepts (the planner's own plan, before manipulator renaming).

The tests only read their worlds: each scene is loaded once for the module (``shared_world``)."""

from __future__ import annotations

from pathlib import Path

import pytest
from reasoner_cases import BOTH, OVERRIDE, PLANNER_NAMES, ROOT, SCENES, World

from reasoner.domain import build_task
from reasoner.pddl import format_domain, format_problem, get_planner, parse_domain, parse_problem, validate_plan

#: (scene, extra ontology folders): the user scenes, and the fixture scenes that need an override
WORLDS = [(s, ()) for s in SCENES] + [(BOTH, ()), (OVERRIDE / "glass_and_bottle.yaml", (OVERRIDE,))]
IDS = [str(s.relative_to(ROOT)) for s, _ in WORLDS]


def test_every_user_scene_is_covered() -> None:
    assert {s.stem for s in SCENES} >= {"pick_and_place", "serve_ketchup_bottle", "serve_ketchup_dispenser",
                                        "cut_ribbon"}


@pytest.mark.parametrize("prune", [True, False], ids=["pruned", "full"])
@pytest.mark.parametrize(("scene", "ontology"), WORLDS, ids=IDS)
def test_round_trip(scene: Path, ontology: tuple[Path, ...], prune: bool, shared_world: World) -> None:
    kb, sc = shared_world(scene, ontology=ontology)
    task = build_task(kb, sc.goal, prune=prune)
    text = format_domain(task.domain)
    assert parse_domain(text) == task.domain
    assert format_domain(parse_domain(text)) == text
    ptext = format_problem(task.problem)
    assert parse_problem(ptext, domain=task.domain) == task.problem
    assert format_problem(parse_problem(ptext)) == ptext


@pytest.mark.parametrize("planner", PLANNER_NAMES)
@pytest.mark.parametrize(("scene", "ontology"), WORLDS, ids=IDS)
def test_both_planners_plan_every_scene(scene: Path, ontology: tuple[Path, ...], planner: str,
                                        shared_world: World) -> None:
    kb, sc = shared_world(scene, ontology=ontology)
    task = build_task(kb, sc.goal)
    result = get_planner(planner).solve(task.domain, task.problem)
    assert result.solved, result.reason
    ok, why = validate_plan(task.domain, task.problem, result.steps)
    assert ok, why
    assert len(result.steps) >= 2


def test_no_goal_is_the_whole_world(shared_world: World) -> None:
    kb, _ = shared_world(ROOT / "scenes" / "pick_and_place.yaml")
    task = build_task(kb, None)
    assert not task.pruned and task.problem.goal.parts == ()
    assert {o for o, _ in task.problem.objects} == {"table", "tray", "big_bottle", "small_bottle", "left_arm",
                                                    "right_arm"}
    assert [a.name for a in task.domain.actions] == ["_object.pick", "_object.place"]


def test_world_types_and_facts(shared_world: World) -> None:
    """Types are the classes present and their ancestors; init is the world's facts."""
    kb, sc = shared_world(ROOT / "scenes" / "serve_ketchup_dispenser.yaml")
    task = build_task(kb, sc.goal, prune=False)
    types = {t.name: t.parent for t in task.domain.types}
    assert types["ketchup_dispenser"] == "_dispenser" and types["_dispenser"] == "_container"
    assert types["_container"] == "_object" and types["_object"] is None
    assert types["bowl"] == "_bowl" and types["_bowl"] == "_vessel" and types["lwr_arm"] == "_manipulator"
    assert "hedge_shear" not in types and "_shear" not in types and "_squeeze_bottle" not in types
    assert dict(task.problem.objects)["ketchup_dispenser"] == "ketchup_dispenser"
    init = {str(a) for a in task.problem.init}
    assert init == {"(filled ketchup_dispenser ketchup)", "(free left_arm)", "(free right_arm)",
                    "(on bowl table)", "(on ketchup_dispenser table)",
                    "(movable bowl)"}  # derived: the bowl is not static (the dispenser and the table are)
    excluded = [t for t, _ in task.excluded]
    assert "_shear.cut" in excluded and "_squeeze_bottle.serve" in excluded and "_dispenser.serve" not in excluded
