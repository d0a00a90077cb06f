"""A user's ontology folder with its own namespace through every command, as a user runs them.

The folder (written here) has a family of its own below the packaged ``_squeeze_bottle``, a
template-less object in it that shares its local name with the packaged YCB ``mustard_bottle``,
and a template of its own; a scene uses both mustard bottles. ``run`` grounds it once (no
execution); the saved world plans again. A file that redeclares a packaged class is refused
by ``lint`` with both places.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from reasoner.pddl import portable_task
from reasoner.domain import build_task
from kb import load_kb, load_scene
from kb.ontology import PACKAGED_ONTOLOGY

from cli_run import run

HEAD = """@prefix pc:   <https://w3id.org/pragmata/core#> .
@prefix p:    <https://w3id.org/pragmata/object#> .
@prefix owl:  <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
"""
MYLAB = HEAD + """@prefix my:   <http://example.org/mylab#> .

my:_pouch a owl:Class ; rdfs:subClassOf p:_squeeze_bottle ; rdfs:comment "A soft pouch, served by squeezing." .
my:mustard_bottle a owl:Class ; rdfs:subClassOf my:_pouch ;
    pc:mass 0.3 ;
    pc:shape [ a pc:Cylinder ; pc:radius 0.03 ; pc:height 0.19 ; pc:offset [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.095 ] ] ;
    pc:footprint [ a pc:Circle ; pc:radius 0.03 ] ;
    pc:taskFrame [ pc:name "outlet" ; pc:pose [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.19 ] ] .
my:mustard a owl:Class ; rdfs:subClassOf p:_content .
my:sauce_bottle a owl:Class ; rdfs:subClassOf p:_squeeze_bottle ;
    pc:shape [ a pc:Cylinder ; pc:radius 0.03 ; pc:height 0.19 ; pc:offset [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.095 ] ] ;
    pc:taskFrame [ pc:name "outlet" ; pc:pose [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.19 ] ] .

my:_pouch.serve a owl:NamedIndividual, pc:ActionTemplate ;
    pc:templateOf my:_pouch ;
    pc:action "serve" ;
    pc:body <https://w3id.org/pragmata/body#squeeze_bottle.serve> ;
    pc:requires [ a pc:Requirement ; pc:parameter "?s" ; pc:taskFrame "outlet" ] ;
    pc:header \"\"\"
        :parameters (?s - my._pouch ?g - _container ?l - _content ?m - _manipulator)
        :precondition (and (bound ?s ?m) (filled ?s ?l))
        :effect (and (filled ?g ?l) (not (filled ?s ?l)))
    \"\"\" .
"""
SCENE = """description: Serve mustard from my lab's pouch; the YCB mustard bottle stands by
robot: justin
goal: (filled bowl mustard)
objects:
  table:       {class: table, pose: {x: 0.85, y: 0, z: 0}}
  bowl:        {class: bowl, on: table, at: {x: 0.6, y: 0.0}}
  my_mustard:  {class: my.mustard_bottle, on: table, at: {x: 0.58, y: -0.3}}
  ycb_mustard: {class: mustard_bottle, on: table, at: {x: 0.75, y: 0.3}}
  mustard:     {class: my.mustard}
facts:
  - (filled my_mustard mustard)
"""
PLAN = ["_object.pick my_mustard right_arm table", "my._pouch.serve my_mustard bowl mustard right_arm"]


@pytest.fixture(scope="module")
def lab(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("lab")
    (root / "mylab").mkdir()
    (root / "mylab" / "mylab.ttl").write_text(MYLAB)
    (root / "serve.yaml").write_text(SCENE)
    return root / "mylab", root / "serve.yaml"


def _steps(out: str) -> list[str]:
    return [ln.strip() for ln in out.splitlines() if ln.strip().startswith(("_", "my."))]


def test_lint_show_and_classes(lab: tuple[Path, Path]) -> None:
    folder, scene = lab
    out, _ = run("lint", "-O", str(folder), "--scene", str(scene))
    assert "ok:" in out
    out, _ = run("show", "my.mustard_bottle", "-O", str(folder))
    assert "class chain: my.mustard_bottle -> my._pouch -> _squeeze_bottle" in out and "mylab.ttl:" in out
    out, _ = run("classes", "-O", str(folder))
    assert "my._pouch" in out and "my.mustard_bottle" in out


@pytest.mark.parametrize("planner", ["pyperplan", "fd"])
def test_plan_with_two_mustard_bottles(lab: tuple[Path, Path], planner: str) -> None:
    folder, scene = lab
    out, _ = run("plan", str(scene), "-O", str(folder), "-p", planner, "--no-prune")
    assert _steps(out) == PLAN
    dom, _ = run("domain", str(scene), "-O", str(folder), "--no-prune")
    assert "my.mustard_bottle - my._pouch" in dom and "mustard_bottle - _solid" in dom


def test_a_template_less_class_under_a_packaged_family_plans(lab: tuple[Path, Path], tmp_path: Path) -> None:
    folder, _ = lab
    scene = tmp_path / "sauce.yaml"
    scene.write_text(SCENE.replace("my_mustard:  {class: my.mustard_bottle", "my_mustard:  {class: my.sauce_bottle"))
    out, _ = run("lint", "-O", str(folder), "--scene", str(scene))
    assert "ok:" in out
    out, _ = run("plan", str(scene), "-O", str(folder))
    assert _steps(out) == ["_object.pick my_mustard right_arm table",
                           "_squeeze_bottle.serve my_mustard bowl mustard right_arm"]


def test_portable_names_stay_unique_and_map_back(lab: tuple[Path, Path], tmp_path: Path) -> None:
    folder, scene = lab
    k = load_kb([folder], use_env=False)
    load_scene(k, scene)
    task = build_task(k, "(filled bowl mustard)", prune=False)
    names = portable_task(task.domain, task.problem).names
    assert names.portable("my.mustard_bottle") != names.portable("mustard_bottle")
    assert names.pragmata(names.portable("my._pouch.serve")) == "my._pouch.serve"
    plan = tmp_path / "plan.txt"
    plan.write_text("".join(f"({' '.join(names.portable(w) for w in step.split())})\n" for step in PLAN))
    out, _ = run("plan", str(scene), "-O", str(folder), "--no-prune", "--from-plan", str(plan))
    assert _steps(out) == PLAN


def test_run_grounds_and_the_saved_world_plans_again(lab: tuple[Path, Path], tmp_path: Path) -> None:
    folder, scene = lab
    saved = tmp_path / "after.trig"
    out, _ = run("run", str(scene), "-O", str(folder), "--no-execute", "--seed", "0", "--save-world", str(saved))
    assert "success" in out and "my._pouch.serve my_mustard bowl mustard right_arm" in out
    assert "<http://example.org/mylab#mustard_bottle>" in saved.read_text() or "my:mustard_bottle" in saved.read_text()
    out, _ = run("plan", str(saved), "-O", str(folder), "-g", "(on my_mustard table)")
    assert _steps(out) == ["_object.place my_mustard table right_arm"]
    _, err = run("plan", str(saved), "-g", "(on my_mustard table)", code=1)
    assert "no loaded ontology file declares classes in" in err


def test_lint_refuses_a_redeclared_packaged_class_with_both_places(tmp_path: Path) -> None:
    (tmp_path / "squeeze").mkdir()
    (tmp_path / "squeeze" / "squeeze.ttl").write_text(
        HEAD + "\np:mustard_bottle a owl:Class ; rdfs:subClassOf p:_squeeze_bottle .\n")
    _, err = run("lint", "-O", str(tmp_path / "squeeze"), code=1)
    ycb = PACKAGED_ONTOLOGY / "objects" / "ycb.ttl"
    line = next(i for i, ln in enumerate(ycb.read_text().splitlines(), 1) if ln.startswith("p:mustard_bottle a"))
    assert "squeeze.ttl:6: p:mustard_bottle is already declared at" in err and f"ycb.ttl:{line}" in err


def test_show_names_both_parents_of_a_refined_class(tmp_path: Path) -> None:
    (tmp_path / "refine").mkdir()
    (tmp_path / "refine" / "refine.ttl").write_text(
        HEAD + '\np:mustard_bottle a owl:Class ; rdfs:subClassOf p:_squeeze_bottle ; pc:refinement "squeezed" .\n')
    out, err = run("show", "mustard_bottle", "-O", str(tmp_path / "refine"))
    assert "parents:     mustard_bottle -> _solid, _squeeze_bottle" in out
    assert err.count("warning:") == 1 and "refine.ttl:6: p:mustard_bottle refines the class declared at" in err
