"""A hand too small for an object: lint says so before any simulation, and the run ends with
"no grasp fits" without writing a failure fact.

The test writes its own robot (justin's URDF, its grippers opened only 57.7 mm: the open value of each
finger joint is stated, so the hand measures as small as its hand type says), bottle and scene.
"""

from __future__ import annotations

import sys
from pathlib import Path

import jsonschema
import pytest

from kb import load_kb, load_scene
from reasoner.run import run_task

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "cli"))
from cli_run import run as cli  # noqa: E402

HEAD = ("@prefix pc: <https://w3id.org/pragmata/core#> .\n@prefix p: <https://w3id.org/pragmata/object#> .\n"
        "@prefix owl: <http://www.w3.org/2002/07/owl#> .\n@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .\n")

HANDS = HEAD + """
p:tiny_gripper a owl:Class ; rdfs:subClassOf p:two_finger ;
    pc:maxOpening 0.0577 ;
    pc:fingerDepth 0.065 ; pc:fingerWidth 0.025 ; pc:tcpInset 0.02 .
p:tiny_arm a owl:Class ; rdfs:subClassOf p:_manipulator ; rdfs:label "tiny_arm" ; pc:hand p:tiny_gripper .
""" + (Path(__file__).resolve().parents[2] / "ontology" / "robots.ttl").read_text(encoding="utf-8").split(
    "p:justin a owl:Class", 1)[1].split("p:single_arm a owl:Class", 1)[0].join(["p:tiny_justin a owl:Class", ""]) \
    .replace('rdfs:label "justin"', 'rdfs:label "tiny_justin"').replace("p:lwr_arm", "p:tiny_arm") \
    .replace('pc:joint "right_arm_finger_joint1" ]', 'pc:joint "right_arm_finger_joint1" ; pc:open 0.02885 ; pc:closed 0.0 ]') \
    .replace('pc:joint "right_arm_finger_joint2" ]', 'pc:joint "right_arm_finger_joint2" ; pc:open 0.02885 ; pc:closed 0.0 ]') \
    .replace('pc:joint "left_arm_finger_joint1" ]', 'pc:joint "left_arm_finger_joint1" ; pc:open 0.02885 ; pc:closed 0.0 ]') \
    .replace('pc:joint "left_arm_finger_joint2" ]', 'pc:joint "left_arm_finger_joint2" ; pc:open 0.02885 ; pc:closed 0.0 ]')
OBJECTS = HEAD + """
p:fat_bottle a owl:Class ; rdfs:subClassOf p:_bottle ; pc:mass 0.3 ;
    pc:shape [ a pc:Cylinder ; pc:radius 0.03 ; pc:height 0.16 ; pc:offset [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.08 ] ] .
p:plain_box a owl:Class ; rdfs:subClassOf p:_object ; pc:mass 0.2 ;
    pc:shape [ a pc:Box ; pc:size [ a pc:Extent ; pc:x 0.05 ; pc:y 0.06 ; pc:z 0.12 ] ; pc:offset [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.06 ] ] .
"""
SCENE = """description: a bottle too wide for the hand
robot: tiny_justin
goal: (on fat_bottle tray)
objects:
  table:      {class: table, pose: {x: 0.85, y: 0, z: 0}}
  tray:       {class: tray, on: table, at: {x: 0.64, y: -0.06}}
  fat_bottle: {class: fat_bottle, on: table, at: {x: 0.58, y: -0.42}}
"""


@pytest.fixture(scope="module")
def user(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("user")
    folder = root / "ontology"
    folder.mkdir()
    (folder / "hands.ttl").write_text(HANDS)
    (folder / "objects.ttl").write_text(OBJECTS)
    scene = root / "too_wide.yaml"
    scene.write_text(SCENE)
    return folder, scene


def test_lint_reports_the_object_no_hand_can_hold_with_both_places(user: tuple[Path, Path]) -> None:
    folder, scene = user
    out, err = cli("lint", "-O", str(folder), "--scene", str(scene), code=1)
    line = next(ln for ln in out.splitlines() if "object fat_bottle" in ln)
    shape_at, opening_at = f"{folder / 'objects.ttl'}:7", f"{folder / 'hands.ttl'}:7"
    assert line.startswith(shape_at + ": object fat_bottle: no manipulator's hand can hold it")
    assert "width 0.0600 m" in line and f"shape at {shape_at}" in line
    assert "hand tiny_gripper of left_arm, right_arm opens 0.0577 m" in line
    assert f"pc:maxOpening at {opening_at}" in line
    assert "problem(s)" in err


def test_lint_passes_the_same_scene_with_the_packaged_hand(user: tuple[Path, Path], tmp_path: Path) -> None:
    folder, scene = user
    only_objects = tmp_path / "objects"
    only_objects.mkdir()
    (only_objects / "objects.ttl").write_text(OBJECTS)
    packaged = tmp_path / "packaged.yaml"  # justin as shipped: its hand opens 120 mm
    packaged.write_text(scene.read_text().replace("robot: tiny_justin", "robot: justin"))
    out, _ = cli("lint", "-O", str(only_objects), "--scene", str(packaged))
    assert "fat_bottle" not in out and out.rstrip().endswith("predicates")


def test_the_run_reports_no_grasp_fits_and_writes_no_fact(user: tuple[Path, Path]) -> None:
    from grounding.trace import schema

    folder, scene = user
    kb = load_kb([folder], use_env=False)
    load_scene(kb, scene)
    before = sorted(kb.world.facts())
    res = run_task(kb, "(on fat_bottle tray)", seed=0, settings={"execute": False})
    assert not res.success and res.ending == "no_grasp_fits"
    assert res.failures == () and sorted(kb.world.facts()) == before
    assert not list(kb.world.facts("unreachable")) and not list(kb.world.facts("obstructs"))
    plan = res.trace.plans[0]
    assert plan.attempts == ()  # nothing was simulated
    failure = plan.failure
    assert failure is not None and failure["kind"] == "no_grasp_fits" and failure["fact"] == ""
    cause = failure["cause"]
    assert cause["kind"] == "no_grasp_fits" and cause["object"] == "fat_bottle" and cause["status"] == "too_wide"
    assert cause["value"] == pytest.approx(0.06)
    assert "no grasp of fat_bottle fits the hand of" in res.message
    jsonschema.validate(res.trace.to_json(), schema())


def test_a_box_with_only_a_shape_is_picked_and_placed(tmp_path: Path) -> None:
    """No grasp is written for ``plain_box`` and its class states none: the default's box grasps ground."""
    folder = tmp_path / "objects"
    folder.mkdir()
    (folder / "objects.ttl").write_text(OBJECTS)
    scene = tmp_path / "box.yaml"
    scene.write_text(SCENE.replace("fat_bottle", "plain_box").replace("robot: tiny_justin", "robot: justin"))
    kb = load_kb([folder], use_env=False)
    load_scene(kb, scene)
    res = run_task(kb, "(on plain_box tray)", seed=0, settings={"execute": False})
    assert res.success, res.message
    assert [str(s).split()[:2] for s in res.steps] == [["_object.pick", "plain_box"], ["_object.place", "plain_box"]]
    picked = [a for a in res.trace.plans[-1].attempts if a.template == "_object.pick" and a.outcome == "ok"]
    assert picked and str(picked[-1].params["grasp"]).startswith("box_")
    assert ("on", "plain_box", "tray") in set(kb.world.facts("on"))
