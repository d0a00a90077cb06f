"""A class with two superclasses in the PDDL domain: no parent is dropped, with either planner.

Two worlds, so that each side of the type tree is the one encoded by a type predicate:

* the packaged YCB ``mustard_bottle`` (a ``_solid``) refined on purpose into a squeeze bottle:
  its tree parent is ``_solid`` (parents sort by name), so ``_squeeze_bottle.serve`` needs
  ``(is-_squeeze_bottle ?s)`` and ``filled`` is widened;
* a user's ``my.hook_bottle``, a ``_squeeze_bottle`` and a ``my._hangable``: its tree parent is
  ``_squeeze_bottle``, so the user's ``my._hangable.hang`` needs ``(is-my._hangable ?h)``; the
  goal needs both parents' templates (serve and hang).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from reasoner_cases import PLANNER_NAMES

from kb import KnowledgeBase, load_kb, load_scene
from reasoner.domain import build_task
from reasoner.pddl import check_problem, validate_plan
from reasoner.solve import plan_goal

HEAD = """@prefix pc:   <https://w3id.org/pragmata/core#> .
@prefix p:    <https://w3id.org/pragmata/object#> .
@prefix owl:  <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
@prefix my:   <http://example.org/mylab#> .
"""
REFINE = HEAD + """
p:mustard_bottle a owl:Class ; rdfs:subClassOf p:_squeeze_bottle ;
    pc:refinement "our mustard comes in a squeeze bottle" ;
    pc:taskFrame [ pc:name "outlet" ; pc:pose [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.19 ] ] .
p:mustard a owl:Class ; rdfs:subClassOf p:_content .
"""
HOOK = HEAD + """
my:_hangable a owl:Class ; rdfs:subClassOf p:_object ; rdfs:comment "Hangs from a hook." .
my:hook_bottle a owl:Class ; rdfs:subClassOf p:_squeeze_bottle, my:_hangable ;
    pc:shape [ a pc:Cylinder ; pc:radius 0.03 ; pc:height 0.19 ; pc:offset [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.095 ] ] ;
    pc:taskFrame [ pc:name "outlet" ; pc:pose [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.19 ] ] .
my:sauce a owl:Class ; rdfs:subClassOf p:_content .
p:hanging a owl:ObjectProperty ; pc:predicate "(hanging ?h - my._hangable ?t - _tray)" .
my:_hangable.hang a owl:NamedIndividual, pc:ActionTemplate ;
    pc:templateOf my:_hangable ;
    pc:action "hang" ;
    pc:body <https://w3id.org/pragmata/body#object.place> ;
    pc:header \"\"\"
        :parameters (?h - my._hangable ?t - _tray ?m - _manipulator)
        :precondition (and (bound ?h ?m))
        :effect (and (hanging ?h ?t) (free ?m) (not (bound ?h ?m)))
    \"\"\" .
"""
TABLE = 'table: {class: table, pose: {x: 0.85, y: 0, z: 0}}'
SCENES = {
    "refine": (REFINE, f"""robot: justin
goal: (filled bowl mustard)
objects:
  {TABLE}
  bowl: {{class: bowl, on: table, at: {{x: 0.6, y: 0.0}}}}
  mustard_bottle: {{class: mustard_bottle, on: table, at: {{x: 0.58, y: -0.3}}}}
  mustard: {{class: mustard}}
facts: ["(filled mustard_bottle mustard)"]
"""),
    "hook": (HOOK, f"""robot: justin
goal: (and (filled bowl sauce) (hanging hook table))
objects:
  {TABLE}
  bowl: {{class: bowl, on: table, at: {{x: 0.6, y: 0.0}}}}
  hook: {{class: my.hook_bottle, on: table, at: {{x: 0.58, y: -0.3}}}}
  sauce: {{class: my.sauce}}
facts: ["(filled hook sauce)"]
"""),
}


@pytest.fixture(scope="module")
def worlds(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, Path]]:
    root = tmp_path_factory.mktemp("two_parents")
    out = {}
    for name, (ttl, scene) in SCENES.items():
        (root / name).mkdir()
        (root / name / f"{name}.ttl").write_text(ttl)
        (root / f"{name}.yaml").write_text(scene)
        out[name] = (root / name, root / f"{name}.yaml")
    return out


def _world(worlds: dict[str, tuple[Path, Path]], name: str) -> KnowledgeBase:
    folder, scene = worlds[name]
    k = load_kb([folder], use_env=False)
    load_scene(k, scene)
    return k


def test_the_refined_ycb_bottle_keeps_both_parents(worlds: dict[str, tuple[Path, Path]]) -> None:
    k = _world(worlds, "refine")
    assert k.is_subclass("mustard_bottle", "_solid") and k.is_subclass("mustard_bottle", "_container")
    task = build_task(k, "(filled bowl mustard)")
    types = {t.name: t.parent for t in task.domain.types}
    assert types["mustard_bottle"] == "_solid"  # the tree parent; the squeeze-bottle side is a predicate
    serve = task.domain.action_map["_squeeze_bottle.serve"]
    assert "(is-_squeeze_bottle ?s)" in {str(p) for p in serve.precondition.parts}
    assert dict(task.action("_squeeze_bottle.serve").params)["?s"] == "_squeeze_bottle"  # the ontology's type
    init = {str(a) for a in task.problem.init}
    assert {"(is-_squeeze_bottle mustard_bottle)", "(filled mustard_bottle mustard)"} <= init
    assert "(is-_squeeze_bottle bowl)" not in init  # a bowl is a _container, not a squeeze bottle
    assert check_problem(task.domain, task.problem) == []


@pytest.mark.parametrize("planner", PLANNER_NAMES)
@pytest.mark.parametrize("name, expected", [
    ("refine", ["_object.pick mustard_bottle right_arm table",
                "_squeeze_bottle.serve mustard_bottle bowl mustard right_arm"]),
    ("hook", ["_object.pick hook right_arm table", "_squeeze_bottle.serve hook bowl sauce right_arm",
              "my._hangable.hang hook table right_arm"]),
])
def test_both_parents_templates_plan(worlds: dict[str, tuple[Path, Path]], planner: str, name: str,
                                     expected: list[str]) -> None:
    k = _world(worlds, name)
    goal = "(filled bowl mustard)" if name == "refine" else "(and (filled bowl sauce) (hanging hook table))"
    outcome = plan_goal(k, goal, planner=planner)
    assert outcome.solved, outcome.message
    assert sorted(str(s) for s in outcome.steps) == sorted(expected)
    task = build_task(k, goal)
    ok, why = validate_plan(task.domain, task.problem, [(s.template, tuple(s.args)) for s in outcome.steps])
    assert ok, why


def test_the_other_tree_side_is_guarded_in_the_hook_world(worlds: dict[str, tuple[Path, Path]]) -> None:
    task = build_task(_world(worlds, "hook"), "(and (filled bowl sauce) (hanging hook table))")
    assert {t.name: t.parent for t in task.domain.types}["my.hook_bottle"] == "_squeeze_bottle"
    hang = task.domain.action_map["my._hangable.hang"]
    assert "(is-my._hangable ?h)" in {str(p) for p in hang.precondition.parts}
    assert dict(hang.params)["?h"] == "_object"  # widened to the tree type above both
    assert task.domain.predicate_map["hanging"].types == ("_object", "_tray")


def test_a_single_parent_world_gets_no_type_predicates() -> None:
    k = load_kb(use_env=False)
    load_scene(k, Path(__file__).resolve().parents[2] / "scenes" / "packed.yaml")
    task = build_task(k, None)
    assert task.stats["type_predicates"] == 0 and task.typed_actions == {}
    assert not any(p.name.startswith("is-") for p in task.domain.predicates)


def test_why_names_a_user_template_of_a_failure_fact(worlds: dict[str, tuple[Path, Path]], tmp_path: Path) -> None:
    from kb import FailureReason, FailureRecord
    from reasoner.why import explain_world

    k = _world(worlds, "hook")
    reason = FailureReason("no_ik", "no IK solution for the hook's grasps")
    k.world.add_failure(FailureRecord("unreachable", ("hook", "right_arm"), reason, (), ("hook",), step=3,
                                      template="my._hangable.hang"))
    assert [f.template for f in k.world.failures()] == ["my._hangable.hang"]
    saved = k.world.files.save(tmp_path / "failed.trig")
    again = load_kb([worlds["hook"][0]], use_env=False)
    again.world.files.load(saved)
    assert [f.template for f in again.world.failures()] == ["my._hangable.hang"]
    text = explain_world(again)
    assert "(unreachable hook right_arm)" in text and "step 3 (my._hangable.hang)" in text
