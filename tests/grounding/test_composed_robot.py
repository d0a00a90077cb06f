"""An arm and a hand from two URDFs, composed in Turtle: the worked example of docs/robots.md, run end to end.

The Turtle and the scene are read out of ``docs/robots.md`` itself, so the
documentation cannot drift from what runs: a UR5 (example-robot-data) with
the Panda's hand mounted on its flange. Checked: the composed URDF and SRDF
(cache folder, content-keyed, hand subtree only, meshes found, SRDF pairs of
both robots), the measured hand, ``lint``, and a pick and place grounded and
executed in physics at seed 0; and the mount errors at their Turtle line.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path

import pytest
from click.testing import CliRunner

from grounding.robots.measure import measure_hand
from kb import KnowledgeBase, OntologyError, Pose, load_kb, load_scene
from kb.compose import composed
from reasoner.cli import app
from reasoner.run import run_task

DOC = Path(__file__).resolve().parents[2] / "docs" / "robots.md"
PREFIXES = "\n".join(f"@prefix {p}: <{iri}> ." for p, iri in (
    ("pc", "https://w3id.org/pragmata/core#"), ("p", "https://w3id.org/pragmata/object#"),
    ("owl", "http://www.w3.org/2002/07/owl#"), ("rdfs", "http://www.w3.org/2000/01/rdf-schema#"))) + "\n\n"


def _example(kind: str) -> str:
    """The first ``kind`` code block of the worked arm-plus-hand example in docs/robots.md."""
    text = DOC.read_text()
    section = text[text.index("## Worked example: an arm and a hand from two URDFs"):]
    section = section[:section.index("\n## ", 10)]
    found = re.search(rf"```{kind}\n(.*?)```", section, re.S)
    assert found is not None, f"no {kind} block in the example"
    return found.group(1)


@pytest.fixture(scope="module")
def example(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    onto = tmp_path_factory.mktemp("ur5_panda")
    (onto / "ur5_panda.ttl").write_text(PREFIXES + _example("turtle"))
    scene = onto.parent / "ur5_panda_scene.yaml"
    scene.write_text(_example("yaml"))
    return onto, scene


@pytest.fixture(scope="module")
def kb(example: tuple[Path, Path]) -> KnowledgeBase:
    return load_kb([example[0]], use_env=False)


def test_the_composed_files(kb: KnowledgeBase, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PRAGMATA_CACHE", str(tmp_path))
    desc = kb.robot("ur5_panda")
    (mount,) = desc.mounts
    assert (mount.root, mount.link, mount.urdf.name) == ("panda_hand", "tool0", "panda.urdf")
    one = composed(desc)
    assert one.mounts == () and one.urdf.is_relative_to(tmp_path) and one.srdf is not None
    root = ET.parse(one.urdf).getroot()
    links = {el.get("name") for el in root.findall("link")}
    assert {"base_link", "wrist_3_link", "tool0", "panda_hand", "panda_leftfinger", "panda_rightfinger"} <= links
    assert not {n for n in links if n and n.startswith("panda_link")}  # only the hand's subtree of panda.urdf
    joint = next(j for j in root.findall("joint") if j.get("name") == "pragmata_mount_panda_hand")
    assert (joint.get("type"), joint.find("parent").get("link"), joint.find("child").get("link")) == (  # type: ignore[union-attr]
        "fixed", "tool0", "panda_hand")
    finger2 = next(j for j in root.findall("joint") if j.get("name") == "panda_finger_joint2")
    assert finger2.find("mimic") is not None  # the hand's joints as its URDF has them
    for mesh in root.iter("mesh"):
        assert Path(mesh.get("filename", "")).is_absolute() and Path(mesh.get("filename", "")).is_file()
    pairs = {frozenset((el.get("link1"), el.get("link2"))) for el in ET.parse(one.srdf).getroot()}
    assert frozenset(("base_link", "shoulder_link")) in pairs  # the UR5's SRDF
    assert frozenset(("panda_leftfinger", "panda_rightfinger")) in pairs  # the Panda's, among the hand's links
    assert frozenset(("panda_hand", "wrist_3_link")) in pairs  # the flange the hand is bolted to
    assert not any(n.startswith("panda_link") for p in pairs for n in p)  # none of the Panda arm's
    # cached by content: the same inputs give the same files untouched; another mount pose other files
    stamp = one.urdf.stat().st_mtime_ns
    assert composed(desc).urdf == one.urdf and one.urdf.stat().st_mtime_ns == stamp
    lower = replace(desc, mounts=(replace(mount, pose=Pose((0.0, 0.0, 0.01))),))
    assert composed(lower).urdf.parent != one.urdf.parent


def test_the_hand_is_the_pandas(kb: KnowledgeBase) -> None:
    ur5, panda = measure_hand(kb.robot("ur5_panda")), measure_hand(kb.robot("panda"))
    assert (ur5.opening, ur5.closed_gap, ur5.finger_depth, ur5.tcp_inset, ur5.curve) == (
        panda.opening, panda.closed_gap, panda.finger_depth, panda.tcp_inset, panda.curve)
    assert ur5.joints == ("panda_finger_joint1", "panda_finger_joint2") and ur5.tcp_between


def test_lint_passes(example: tuple[Path, Path]) -> None:
    res = CliRunner().invoke(app, ["lint", "-O", str(example[0])])
    assert res.exit_code == 0, (res.stdout, res.stderr)
    assert res.stdout.splitlines()[-1].startswith("ok:")


def test_pick_and_place_grounded_and_executed(example: tuple[Path, Path]) -> None:
    kb = load_kb([example[0]], use_env=False)
    scene = load_scene(kb, example[1])
    result = run_task(kb, scene.goal or "", seed=0)
    assert result.success, result.message
    assert [str(s) for s in result.steps] == ["_object.pick small_bottle arm table", "_object.place small_bottle tray arm"]
    assert result.execution is not None and result.execution.ok, result.execution
    assert kb.world.holds("on", "small_bottle", "tray")


UR5_URDF = "ur_description/urdf/ur5_joint_limited_robot.urdf"


@pytest.mark.parametrize("changes, message", [
    ((("tool0", "tool9"),), r"the arm's URDF ur5_joint_limited_robot\.urdf has no link 'tool9' \(pc:mountLink\)"),
    ((('pc:root "panda_hand"', 'pc:root "panda_palm"'),), r"the hand's URDF panda\.urdf has no link 'panda_palm'"),
    (((UR5_URDF, "panda_description/urdf/panda.urdf"), ("tool0", "panda_link8")),  # the Panda's hand on a Panda
     r"the hand's 'panda_finger_joint1', .*'panda_hand'.* already name parts of the arm's URDF panda\.urdf"),
])
def test_mount_errors_name_the_line(tmp_path: Path, changes: tuple[tuple[str, str], ...], message: str) -> None:
    text = PREFIXES + _example("turtle")
    for old, new in changes:
        text = text.replace(old, new)
    (tmp_path / "bad.ttl").write_text(text)
    kb = load_kb([tmp_path], use_env=False)
    with pytest.raises(OntologyError, match=message) as err:
        composed(kb.robot("ur5_panda"))
    line = next(i for i, t in enumerate(text.splitlines(), 1) if "pc:mountedHand" in t)
    assert (Path(err.value.path or "").name, err.value.line) == ("bad.ttl", line)


def test_a_mount_without_its_arm_link_names_what_it_needs(tmp_path: Path) -> None:
    text = PREFIXES + _example("turtle").replace(' pc:mountLink "tool0" ;', "")
    (tmp_path / "bad.ttl").write_text(text)
    with pytest.raises(OntologyError, match=r"robot ur5_panda: pc:mountedHand needs pc:mountLink \(the hand's URDF, "
                       r"its first link, and the arm link it is mounted on") as err:
        load_kb([tmp_path], use_env=False).robot("ur5_panda")
    assert err.value.line == next(i for i, t in enumerate(text.splitlines(), 1) if "pc:mountedHand" in t)


def test_the_shoulder_is_derived_from_the_arms_urdf(example: tuple[Path, Path]) -> None:
    """The chain ends in the hand's URDF; the shoulder is the arm's first joint (the UR5's shoulder pan)."""
    arm = load_kb([example[0]], use_env=False).robot("ur5_panda").arm("arm")
    assert arm.shoulder == pytest.approx((0.0, 0.0, 0.089159))
