"""Robot lint: every check a run makes on a robot description, reported by ``lint`` at the Turtle line.

The robots are written here: the shipped ``single_arm`` description (and its
manipulator class) is copied out of ``ontology/robots.ttl`` under a name the
project does not ship, into a folder of its own, and one thing is broken per
robot. One knowledge base holds them all; lint is asked once, through the
library and through the CLI. No physics: the self-collision check is a
collision query of the home configuration.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner

from kb import RobotError, load_kb, load_scene
from kb.typedform import new_turtle
from reasoner import lint
from reasoner.cli import app
from reasoner.run import run_task

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "ontology" / "robots.ttl"
HEADER = """@prefix pc:   <https://w3id.org/pragmata/core#> .
@prefix p:    <https://w3id.org/pragmata/object#> .
@prefix owl:  <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .

"""


def _block(text: str, subject: str) -> str:
    """The Turtle block of ``subject`` (from its line to the line ending in `` .``)."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"{subject} a owl:Class"))
    end = next(i for i in range(start, len(lines)) if lines[i].rstrip().endswith(" ."))
    return "\n".join(lines[start:end + 1]) + "\n"


def robot_file(name: str, old: str = "", new: str = "") -> str:
    """The shipped single_arm with its arm class, renamed to ``name``, ``old`` replaced by ``new`` once."""
    text = SHIPPED.read_text(encoding="utf-8")
    arm = _block(text, "p:lwr_arm").replace("p:lwr_arm", f"p:{name}_arm").replace('"lwr_arm"', f'"{name}_arm"')
    robot = _block(text, "p:single_arm").replace("p:single_arm", f"p:{name}") \
        .replace('"single_arm"', f'"{name}"').replace("p:lwr_arm", f"p:{name}_arm")
    body = HEADER + arm + "\n" + robot
    if old:
        assert body.count(old) == 1, old
        body = body.replace(old, new)
    return body


def _home(values: str) -> str:
    """The shipped single arm's home as ontology/robots.ttl writes it: one pc:JointValue per joint and line."""
    return new_turtle("home", values, joints=[f"arm_joint{i}" for i in range(1, 8)],
                      sep=" ,\n" + " " * len("                     pc:home "))


#: robot name, text replaced, replacement, kind, text on the line the error must point at
CASES: list[tuple[str, str, str, str, str]] = [
    ("lab_missing_gripper", '"arm_finger_joint2"', '"arm_finger_joint9"', "unknown_gripper_joint", "arm_finger_joint9"),
    ("lab_fixed_gripper", '"arm_finger_joint2"', '"arm_palm_joint"', "no_movable_gripper_joint", "arm_palm_joint"),
    ("lab_link_typo", 'pc:tip "arm_palm"', 'pc:tip "arm_plam"', "unknown_link", "arm_plam"),
    ("lab_home_limits", '"arm_joint1" ; pc:value -1.93 ]', '"arm_joint1" ; pc:value -3.5 ]', "home_limits",
     'pc:home [ a pc:JointValue ; pc:joint "arm_joint1" ; pc:value -3.5 ]'),
    ("lab_home_joints", ' ,\n                             [ a pc:JointValue ; pc:joint "arm_joint7" ; pc:value -0.33 ]', '',
     "home_joints", "pc:home"),
    ("lab_closed_limits", 'pc:joint "arm_finger_joint1" ]', 'pc:joint "arm_finger_joint1" ; pc:open 0.06 ; pc:closed -0.01 ]',
     "gripper_limits", "pc:closed -0.01"),
    ("lab_hand_typo", 'pc:hand p:two_finger', 'pc:hand p:two_fingr', "unknown_hand", 'pc:hand p:two_fingr'),
    ("lab_home_collision", _home("-1.93 0.98 -1.21 1.78 -0.32 1.57 -0.33"), _home("0 0 0 2.5 0 0 0"), "home_collision",
     'pc:home [ a pc:JointValue ; pc:joint "arm_joint1"'),
    # beyond what a run checked before: forward kinematics of the hand, and the operations
    ("lab_tcp_outside", 'pc:tcp [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.095 ]', 'pc:tcp [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.3 ]', "tcp_not_between_pads", 'pc:tcp [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.3 ]'),
    ("lab_opening", 'pc:hand p:two_finger .', 'pc:hand p:lab_wide_hand .\n'
     'p:lab_wide_hand a owl:Class ; rdfs:subClassOf p:two_finger ; rdfs:label "lab_wide_hand" ;\n'
     '    pc:maxOpening 0.10 ; pc:fingerDepth 0.065 ; pc:fingerWidth 0.025 ; pc:tcpInset 0.02 .',
     "opening_mismatch", "pc:gripperJoint"),
    ("lab_operation_typo", 'pc:value -0.33 ] ] .', 'pc:value -0.33 ] ] ;\n    pc:operation "move_hand", "plan_too" .',
     "unknown_operation", 'pc:operation "move_hand", "plan_too"'),
]
IDS = [c[0] for c in CASES]


def run(*args: str, code: int) -> tuple[str, str]:
    """``(stdout, stderr)`` of ``pragmata *args`` in-process; asserts the exit code."""
    res = CliRunner().invoke(app, list(args))
    assert res.exit_code == code, (res.stdout, res.stderr, res.exception)
    return res.stdout, res.stderr


def _line(path: Path, needle: str) -> int:
    return next(i for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1) if needle in line)


@pytest.fixture(scope="module")
def robots(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder with one file per broken robot and one robot that is fine (``lab_ok``)."""
    folder = tmp_path_factory.mktemp("robots")
    for name, old, new, _kind, _needle in CASES:
        (folder / f"{name}.ttl").write_text(robot_file(name, old, new), encoding="utf-8")
    (folder / "lab_ok.ttl").write_text(robot_file("lab_ok"), encoding="utf-8")
    return folder


@pytest.fixture(scope="module")
def issues(robots: Path) -> list[Any]:
    return lint(load_kb([robots], use_env=False))


@pytest.mark.parametrize("name, old, new, kind, needle", CASES, ids=IDS)
def test_lint_names_the_broken_statement(name: str, old: str, new: str, kind: str, needle: str, robots: Path,
                                         issues: list[Any]) -> None:
    path = robots / f"{name}.ttl"
    mine = [i for i in issues if i.file is not None and Path(i.file) == path]
    assert [(i.kind, i.severity, i.line) for i in mine] == [(kind, "error", _line(path, needle))], \
        [str(i) for i in mine]
    assert mine[0].subject == f"robot {name}"


def test_only_the_broken_robots_have_issues(robots: Path, issues: list[Any]) -> None:
    """One issue per broken robot and none elsewhere: a misspelt hand type is one error at the robot's
    class, not one per object class that has grasp sets; the robot the project does not ship passes."""
    errors = [i for i in issues if i.severity == "error"]
    assert sorted(Path(i.file).name for i in errors) == sorted(f"{c[0]}.ttl" for c in CASES)


def test_a_misspelt_hand_gets_the_nearest_names(issues: list[Any]) -> None:
    (typo,) = [i for i in issues if i.kind == "unknown_hand"]
    assert "did you mean 'two_finger'" in typo.message
    assert typo.message.endswith("known hand types: lab_wide_hand, panda_hand, pr2_gripper, two_finger")


def test_the_cli_exits_non_zero_with_each_place(robots: Path) -> None:
    out, err = run("lint", "-O", str(robots), code=1)
    for name, _old, _new, _kind, needle in CASES:
        path = robots / f"{name}.ttl"
        assert re.search(rf"{re.escape(name)}\.ttl:{_line(path, needle)}: robot {name}: ", out), out
    # the misspelt hand is also the SHACL shapes' violation at its statement (a hand type is a p:_hand subclass)
    typo = robots / "lab_hand_typo.ttl"
    assert re.search(rf"lab_hand_typo\.ttl:{_line(typo, 'pc:hand p:two_fingr')}: .* pc:hand: p:two_fingr is not a "
                     r"hand type: .*\[wrong_reference\]", out), out
    assert "lab_ok" not in out and f"{len(CASES) + 1} problem(s)" in err


def test_a_robot_the_project_does_not_ship_passes(tmp_path: Path) -> None:
    (tmp_path / "lab_ok.ttl").write_text(robot_file("lab_ok"), encoding="utf-8")
    out, _ = run("lint", "-O", str(tmp_path), code=0)
    assert out.splitlines()[-1].startswith("ok: ")


def test_run_refuses_a_home_in_collision_before_planning(robots: Path) -> None:
    """A home in collision is the robot's error before any planning, never an ``unreachable`` fact about an
    object."""
    kb = load_kb([robots], use_env=False)
    scene = load_scene(kb, ROOT / "scenes" / "pick_and_place.yaml", robot="lab_home_collision")
    with pytest.raises(RobotError) as err:
        run_task(kb, scene.goal or "", seed=0)
    assert err.value.kind == "home_collision" and Path(str(err.value.path)).name == "lab_home_collision.ttl"
    assert kb.world.facts("unreachable") == [] and kb.world.facts("obstructs") == []


def test_a_misspelt_hand_is_one_error_at_the_robot(robots: Path) -> None:
    """Putting the robot into a world refuses it at its own class's line, not at each grasp set."""
    kb = load_kb([robots], use_env=False)
    with pytest.raises(RobotError) as err:
        load_scene(kb, ROOT / "scenes" / "pick_and_place.yaml", robot="lab_hand_typo")
    path = robots / "lab_hand_typo.ttl"
    assert (err.value.kind, Path(str(err.value.path)), err.value.line) == \
        ("unknown_hand", path, _line(path, 'pc:hand p:two_fingr'))
