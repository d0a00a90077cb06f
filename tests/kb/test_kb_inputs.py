"""Inputs that cannot poison the graph: each bad scene, saved world and ontology value gives its exact error
(file, line, message), and a failed load leaves the world graph as it was."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import pytest
import yaml
from kbcases import KB_FIX

from kb import KnowledgeBase, OntologyError, QueryError, SceneError, WorldError, describe, load_kb, load_scene
from kb.limits import MAX_RDF_FILE_BYTES, MAX_SCENE_BYTES

INPUTS = KB_FIX / "inputs"
CASES = yaml.safe_load((INPUTS / "cases.yaml").read_text(encoding="utf-8"))


def _cases(section: str) -> list[Any]:
    return [pytest.param(c, id=c["id"]) for c in CASES[section]]


def _state(k: KnowledgeBase) -> list[str]:
    return sorted(map(str, k.store.ox))


@pytest.mark.parametrize("case", _cases("scenes"))
def test_bad_scene_gives_its_exact_error_and_changes_nothing(case: dict[str, Any],
                                                            fresh_kb: Callable[..., KnowledgeBase]) -> None:
    k = fresh_kb()
    before = _state(k)
    path = INPUTS / case["file"]
    data = path.read_bytes()
    with pytest.raises(SceneError) as err:
        load_scene(k, path)
    assert (err.value.message, err.value.line) == (case["error"], case["line"])
    assert err.value.path is not None and Path(err.value.path).resolve() == path.resolve()
    assert _state(k) == before  # the world graph is untouched (nothing half-loaded)
    assert path.read_bytes() == data


@pytest.mark.parametrize("case", _cases("ontology"))
def test_bad_ontology_value_is_reported_at_load(case: dict[str, Any]) -> None:
    with pytest.raises(OntologyError) as err:
        load_kb([INPUTS / case["folder"]], use_env=False)
    assert (err.value.message, err.value.line) == (case["error"], case["line"])
    assert err.value.path is not None and Path(err.value.path).resolve() == (INPUTS / case["file"]).resolve()


@pytest.mark.parametrize("case", _cases("meshes"))
def test_a_bad_mesh_is_reported_at_its_shape_statement_when_the_shape_is_used(case: dict[str, Any]) -> None:
    k = load_kb([INPUTS / case["folder"]], use_env=False)  # loading checks the mesh's fields, not its file
    with pytest.raises(OntologyError) as err:
        k.get_prop("cup", "shape")
    expected = case["error"].replace("{inputs}", str(INPUTS.resolve()))
    assert (err.value.message, err.value.line) == (expected, case["line"])
    assert err.value.path is not None and Path(err.value.path).resolve() == (INPUTS / case["file"]).resolve()


@pytest.mark.parametrize("case", _cases("settings"))
def test_a_bad_setting_is_refused_by_the_library(case: dict[str, Any]) -> None:
    from grounding.simstate import Settings
    from kb import GroundingError

    with pytest.raises(GroundingError) as err:
        Settings.from_dict({case["name"]: case["value"]})
    assert str(err.value) == case["error"]


def test_a_scene_over_the_size_limit_is_refused_before_parsing(tmp_path: Path,
                                                               fresh_kb: Callable[..., KnowledgeBase]) -> None:
    big = tmp_path / "big.yaml"
    with big.open("wb") as f:  # sparse: the size is what counts, it is never read
        f.truncate(MAX_SCENE_BYTES + 1)
    with pytest.raises(SceneError) as err:
        load_scene(fresh_kb(), big)
    assert err.value.message == (f"scene file of {MAX_SCENE_BYTES + 1:,} bytes is over the limit of "
                                 f"{MAX_SCENE_BYTES:,} bytes (1 MiB; see docs/input-limits.md)")


def test_an_ontology_file_over_the_size_limit_is_refused_before_parsing(tmp_path: Path) -> None:
    big = tmp_path / "huge.ttl"
    with big.open("wb") as f:
        f.truncate(MAX_RDF_FILE_BYTES + 1)
    with pytest.raises(OntologyError) as err:
        load_kb([tmp_path], use_env=False)
    assert err.value.path == str(big)
    assert err.value.message == (f"ontology file of {MAX_RDF_FILE_BYTES + 1:,} bytes is over the limit of "
                                 f"{MAX_RDF_FILE_BYTES:,} bytes (16 MiB; see docs/input-limits.md)")


def test_a_folder_is_not_a_scene(fresh_kb: Callable[..., KnowledgeBase]) -> None:
    with pytest.raises(SceneError) as err:
        load_scene(fresh_kb(), INPUTS / "scenes")
    assert err.value.message == "is a folder, not a scene file"


# --- values stated twice, imports --------------------------------------------------------------

def test_a_value_stated_again_in_a_later_file_overrides_it_with_a_warning_naming_both_places() -> None:
    k = load_kb([INPUTS / "ontology" / "override" / "a", INPUTS / "ontology" / "override" / "b"], use_env=False)
    a, b = INPUTS / "ontology" / "override" / "a" / "cup.ttl", INPUTS / "ontology" / "override" / "b" / "cup.ttl"
    assert k.get_prop("cup", "mass") == 0.25  # the file loaded last wins
    assert k.get_prop("cup", "taskFrame", "cap").pose.p[2] == pytest.approx(0.11)
    got = [(w.kind, w.path, w.line, w.others) for w in k.warnings]
    assert got == [("override", str(b), 8, ((str(a), 9),)), ("override", str(b), 9, ((str(a), 11),))]
    assert k.warnings[0].message.startswith("p:cup pc:mass: this value overrides the one at ")
    assert k.warnings[1].message.startswith("p:cup task frame 'cap': this value overrides the one at ")


def test_the_packaged_ontology_loads_without_warnings(kb: KnowledgeBase) -> None:
    assert kb.warnings == ()


def test_an_import_of_a_url_warns_that_imports_are_not_followed() -> None:
    k = load_kb([INPUTS / "ontology" / "imports_url"], use_env=False)
    (w,) = k.warnings
    assert (w.kind, w.path, w.line) == ("import", str(INPUTS / "ontology" / "imports_url" / "cup.ttl"), 9)
    assert w.message == ("owl:imports <https://example.org/other/handles.owl> is not followed: pragmata loads only "
                         "the ontology folders it is given (the packaged one, PRAGMATA_ONTOLOGY_PATH, --ontology), "
                         "and none of their files is or declares that ontology")


def test_imports_of_what_pragmata_loads_anyway_do_not_warn() -> None:
    k = load_kb([INPUTS / "ontology" / "imports_local"], use_env=False)
    assert k.warnings == ()
    assert "handle" in k.classes


# --- instances never shadow classes -----------------------------------------------------------

def test_an_instance_may_share_its_own_class_name_and_reads_its_own_class(
        fresh_kb: Callable[..., KnowledgeBase]) -> None:
    k = fresh_kb("pick_and_place")  # table of class table, tray of class tray
    assert k.world.class_of("table") == "table" and k.get_prop("table", "static") is True
    k.world.add_instance("bottle_2", "big_bottle")
    assert k.get_prop("bottle_2", "mass") == k.get_prop("big_bottle", "mass")


def test_an_instance_named_like_another_class_is_refused_everywhere(fresh_kb: Callable[..., KnowledgeBase]) -> None:
    k = fresh_kb()
    before = _state(k)
    msg = ("instance 'small_bottle' (a big_bottle) has the name of the class small_bottle; an instance may share "
           "only its own class's name (get_prop and the planner would read the name as that class): rename it")
    with pytest.raises(WorldError) as err:
        k.world.add_instance("small_bottle", "big_bottle")
    assert str(err.value) == msg
    with pytest.raises(QueryError) as qerr:
        k.update("INSERT DATA { w:small_bottle a p:big_bottle }")
    assert str(qerr.value) == f"SPARQL update rejected, nothing was changed: {msg}"
    assert _state(k) == before


# --- the world after an update ------------------------------------------------------------------

@pytest.mark.parametrize("update, error", [
    ('DELETE { w:tray pc:position ?p } INSERT { w:tray pc:position "0.6 0.1 0.75" } WHERE { w:tray pc:position ?p }',
     "instance 'tray': pc:position \"0.6 0.1 0.75\" is the old text form: use pc:position [ a pc:Pose ; "
     "pc:x 0.6 ; pc:y 0.1 ; pc:z 0.75 ]"),
    ('DELETE { ?p pc:y ?y } INSERT { ?p pc:y "NaN"^^xsd:double } WHERE { w:tray pc:position ?p . ?p pc:y ?y }',
     "instance 'tray': position: pc:y 'NaN' is not a finite number"),
    ('DELETE { w:tray pc:probability ?p } INSERT { w:tray pc:probability -0.5 } WHERE { w:tray pc:probability ?p }',
     "instance 'tray': probability '-0.5' must be within 0..1"),
    ("INSERT DATA { p:small_bottle pc:mass -1000 }",
     "the world graph states p:small_bottle pc:mass '-1000', a statement about a class or the vocabulary; class "
     "knowledge belongs in an ontology file"),
    ('DELETE { ?p pc:x ?x } INSERT { ?p pc:x "0.6" } WHERE { w:tray pc:position ?p . ?p pc:x ?x }',
     "instance 'tray': position: pc:x '0.6' is not a number (a typed literal such as 0.6)"),
    ('DELETE { ?p pc:z ?z } INSERT { ?p pc:z 2000.0 } WHERE { w:tray pc:position ?p . ?p pc:z ?z }',
     "instance 'tray': position: pc:z '2000' is out of range: coordinates lie within ±1000 m"),
], ids=["old-text-position", "nan-component", "negative-probability", "class-statement", "text-component",
        "absurd-component"])
def test_an_update_cannot_write_a_bad_value_into_the_world(update: str, error: str,
                                                           fresh_kb: Callable[..., KnowledgeBase]) -> None:
    k = fresh_kb("pick_and_place")
    before = _state(k)
    with pytest.raises(QueryError) as err:
        k.update(update)
    assert str(err.value) == f"SPARQL update rejected, nothing was changed: {error}"
    assert _state(k) == before


def test_an_update_of_the_ontology_is_checked_like_a_file(fresh_kb: Callable[..., KnowledgeBase]) -> None:
    k = fresh_kb()
    before = _state(k)
    graph = next(g for g in k.store.ox.named_graphs() if g.value.endswith("pick_and_place.ttl"))
    with pytest.raises(QueryError) as err:
        k.update(f"DELETE {{ GRAPH <{graph.value}> {{ p:small_bottle pc:mass ?m }} }} "
                 f"INSERT {{ GRAPH <{graph.value}> {{ p:small_bottle pc:mass -1.0 }} }} "
                 f"WHERE {{ GRAPH <{graph.value}> {{ p:small_bottle pc:mass ?m }} }}")
    assert str(err.value).startswith("SPARQL update rejected, nothing was changed: ")
    assert str(err.value).endswith("pick_and_place.ttl:32: p:small_bottle pc:mass: value -1.0 must be positive and "
                                   "at most 10000 kg")
    assert _state(k) == before and k.get_prop("small_bottle", "mass") > 0


# --- deep hierarchies ------------------------------------------------------------------------------

def write_chain(folder: Path, depth: int) -> Path:
    """``deep_bottle`` below ``depth`` abstract classes below ``_bottle``, and a pick-and-place scene of it."""
    lines = ["@prefix pc: <https://w3id.org/pragmata/core#> .\n@prefix p: <https://w3id.org/pragmata/object#> .\n"
             "@prefix owl: <http://www.w3.org/2002/07/owl#> .\n"
             "@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .\n"]
    for i in range(depth):
        lines.append(f"p:_deep{i} a owl:Class ; rdfs:subClassOf {'p:_bottle' if i == 0 else f'p:_deep{i - 1}'} .\n")
    lines.append(f"p:deep_bottle a owl:Class ; rdfs:subClassOf p:_deep{depth - 1} ; pc:mass 0.3 ;\n"
                 "    pc:shape [ a pc:Cylinder ; pc:radius 0.03 ; pc:height 0.2 ; pc:offset [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.1 ] ] .\n")
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "chain.ttl").write_text("".join(lines))
    (folder / "scene.yaml").write_text(
        "robot: justin\ngoal: (on bottle tray)\nobjects:\n  table: {class: table, pose: {x: 0.85, y: 0, z: 0}}\n"
        "  tray: {class: tray, on: table, at: {x: 0.64, y: -0.06}}\n"
        "  bottle: {class: deep_bottle, on: table, at: {x: 0.58, y: -0.42}}\n")
    return folder


@pytest.fixture(scope="module")
def chain3000(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_chain(tmp_path_factory.mktemp("chain") / "deep", 3000)


def test_a_3000_level_chain_answers_hierarchy_and_property_questions(chain3000: Path) -> None:
    k = load_kb([chain3000], use_env=False)
    chain = k.ancestors("deep_bottle")
    assert len(chain) == 3004 and chain[:2] == ("deep_bottle", "_deep2999") and chain[-3:] == (
        "_bottle", "_container", "_object")
    assert "deep_bottle" in k.subclasses("_bottle") and len(k.subclasses("_deep0")) == 3001
    grasps = k.get_prop("deep_bottle", "graspSet", "two_finger")  # _bottle's ring pattern, 3001 levels up
    assert [g.name for g in grasps][:2] == ["ring_180", "ring_225"] and len(grasps) == 8
    assert grasps[0].grasp_frame.p[2] == pytest.approx(0.45 * 0.2)
    with pytest.raises(OntologyError, match=r"^deep_bottle has no pumpStroke \(looked in deep_bottle, _deep2999, "
                                            r".*, \.\.\. \(3004 classes\)\)$"):
        k.get_prop("deep_bottle", "pumpStroke")
    d = describe(k, "_deep5")
    assert d.chain[0] == "_deep5" and d.grasp_sets[0].grasps == ()


def test_a_3000_level_chain_lints_and_plans(chain3000: Path) -> None:
    from reasoner.solve import plan_goal
    from reasoner.templates import lint

    k = load_kb([chain3000], use_env=False)
    assert lint(k) == []
    load_scene(k, chain3000 / "scene.yaml")
    steps = [str(s) for s in plan_goal(k, "(on bottle tray)").steps]
    assert steps == ["_object.pick bottle right_arm table", "_object.place bottle tray right_arm"]


def test_a_cycle_of_classes_is_found_without_recursion(tmp_path: Path) -> None:
    lines = ["@prefix p: <https://w3id.org/pragmata/object#> .\n@prefix owl: <http://www.w3.org/2002/07/owl#> .\n"
             "@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .\n"]
    n = 3000
    lines += [f"p:_c{i} a owl:Class ; rdfs:subClassOf p:_c{(i + 1) % n} .\n" for i in range(n)]
    (tmp_path / "ring.ttl").write_text("".join(lines))
    with pytest.raises(OntologyError, match=r"ring.ttl:4: class hierarchy has a cycle: _c0 -> _c1 -> .* -> _c2999 "
                                            r"-> _c0$"):
        load_kb([tmp_path], use_env=False)


def test_an_abstract_class_with_a_grasp_pattern_can_be_described(kb: KnowledgeBase) -> None:
    # _bottle has a ring pattern but no size of its own: the pattern expands per physical class
    assert kb.get_prop("_bottle", "graspSet", "two_finger") == []
    assert describe(kb, "_bottle").grasp_sets[0].hand == "two_finger"
    assert len(kb.get_prop("small_bottle", "graspSet", "two_finger")) == 8
