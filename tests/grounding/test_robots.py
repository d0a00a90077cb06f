"""Robot files and models: reproducible generation, one loading path from Turtle, naming by name, conventions."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from grounding.robots import ROBOT_DIR, build
from grounding.sim import CollisionWorld, RobotModel
from grounding.world_scene import load_robot
from kb import load_kb
from kb.errors import GroundingError, OntologyError, RobotError
from kb.typedform import new_turtle


@pytest.mark.parametrize("name", sorted(build.ROBOT_SPECS))
def test_generated_files_are_reproducible(name: str, tmp_path: Path) -> None:
    urdf, srdf = build.build(name, tmp_path)
    assert urdf.read_text() == (ROBOT_DIR / f"{name}.urdf").read_text()
    assert srdf.read_text() == (ROBOT_DIR / f"{name}.srdf").read_text()
    assert urdf.read_text().count("<visual") == urdf.read_text().count("<collision")


def test_every_robot_is_described_in_turtle_and_loads_through_one_path() -> None:
    kb = load_kb(use_env=False)
    assert {"justin", "single_arm"} <= set(kb.robots())
    desc = kb.robot("justin")
    assert desc.urdf == ROBOT_DIR / "justin.urdf"  # package://grounding/robots/justin.urdf
    model = load_robot(kb, "justin")
    assert model.description == desc and model.arms == ("right_arm", "left_arm")
    assert model.arm("right_arm").home == desc.arm("right_arm").home
    # the generated URDF has visuals; the loaded one has none (no render device), and a tool frame link
    text = model.urdf.read_text()
    assert "<visual" not in text and 'link name="right_arm_tcp"' in text
    assert not model.urdf.is_relative_to(ROBOT_DIR)


def test_unknown_robot_names_it() -> None:
    with pytest.raises(GroundingError, match=r"robot 'r2d2'.*unknown robot"):
        load_robot(load_kb(use_env=False), "r2d2")
    with pytest.raises(GroundingError, match=r"unknown robot 'r2d2'"):
        RobotModel("r2d2")


_ROBOT = """
p:bad_{n} a owl:Class ; rdfs:subClassOf p:_robot ; rdfs:label "bad_{n}" ;
    pc:urdf "{urdf}" ;
    pc:srdf "package://grounding/robots/single_arm.srdf" ;
    pc:manipulator [ a pc:Manipulator ; pc:name "arm" ; pc:class p:lwr_arm ; pc:rank 0 ;
                     pc:root "{root}" ; pc:tip "{tip}" ; pc:tcp [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.095 ] ;
                     pc:gripperJoint [ a pc:GripperJoint ; pc:joint "{finger}" ; pc:open 0.06 ; pc:closed 0.0 ] ,
                                     [ a pc:GripperJoint ; pc:joint "arm_finger_joint2" ; pc:open 0.06 ; pc:closed 0.0 ] ;
                     pc:fingerLink "arm_finger1" , "arm_finger2" ;
                     pc:home {home} ] .
"""


def _home(values: str) -> str:
    """A home configuration of the single arm's first joints in the typed form (one pc:JointValue per joint)."""
    words = values.split()
    return new_turtle("home", values, joints=[f"arm_joint{i}" for i in range(1, len(words) + 1)])


_GOOD = dict(urdf="package://grounding/robots/single_arm.urdf", root="arm_link0", tip="arm_palm",
             finger="arm_finger_joint1", home=_home("0 0 0 0 0 0 0"))
_BAD = {  # robot -> (what differs from a good description, the statement the error names, message)
    "missing_file": ({"urdf": "no_such_robot.urdf"}, "pc:urdf", r"URDF file .*no_such_robot\.urdf not found"),
    "unknown_link": ({"root": "arm_link99"}, "pc:root", r"has no link 'arm_link99'"),
    "not_a_chain": ({"root": "arm_palm", "tip": "arm_link3"}, "pc:tip",
                    r"pc:root 'arm_palm' is not an ancestor of pc:tip 'arm_link3'"),
    "no_gripper_joint": ({"finger": "arm_thumb_joint"}, '"arm_thumb_joint"',
                         r"gripper joint 'arm_thumb_joint' does not exist"),
    "short_home": ({"home": _home("0 0 0")}, "pc:home",
                   r"pc:home must give one pc:JointValue for each joint of the chain .*missing: arm_joint4"),
    "home_outside_limits": ({"home": _home("0 0 0 3.0 0 0 0")}, "pc:home",
                            r"pc:home value 3 of joint 'arm_joint4' is outside its limits"),
}


@pytest.fixture(scope="module")
def bad_robots(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, object]:
    onto = tmp_path_factory.mktemp("bad_robots")
    text = "\n".join(f"@prefix {p}: <{iri}> ." for p, iri in (
        ("pc", "https://w3id.org/pragmata/core#"), ("p", "https://w3id.org/pragmata/object#"),
        ("owl", "http://www.w3.org/2002/07/owl#"), ("rdfs", "http://www.w3.org/2000/01/rdf-schema#")))
    for n, (change, _, _) in _BAD.items():
        text += _ROBOT.format(n=n, **{**_GOOD, **change})
    (onto / "bad.ttl").write_text(text)
    return onto / "bad.ttl", load_kb([onto], use_env=False)


@pytest.mark.parametrize("case", sorted(_BAD))
def test_a_bad_description_names_the_turtle_file_and_line(case: str, bad_robots: tuple[Path, object]) -> None:
    ttl, kb = bad_robots
    _, needle, message = _BAD[case]
    lines = ttl.read_text().splitlines()
    start = lines.index(next(line for line in lines if line.startswith(f"p:bad_{case} ")))
    line = next(i for i in range(start, len(lines)) if needle in lines[i]) + 1
    with pytest.raises(OntologyError, match=message) as err:
        load_robot(kb, f"bad_{case}")  # type: ignore[arg-type]
    assert (Path(err.value.path or "").name, err.value.line) == (ttl.name, line)


def test_broken_urdf_names_the_file(tmp_path: Path) -> None:
    bad = tmp_path / "broken.urdf"
    bad.write_text("<robot name='broken'><link name='a'/><joint name='j' type='revolute'>")
    onto = tmp_path / "onto"
    onto.mkdir()
    (onto / "broken.ttl").write_text(
        "@prefix pc: <https://w3id.org/pragmata/core#> .\n@prefix p: <https://w3id.org/pragmata/object#> .\n"
        "@prefix owl: <http://www.w3.org/2002/07/owl#> .\n@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .\n"
        + _ROBOT.format(n="xml", **{**_GOOD, "urdf": str(bad)}))
    with pytest.raises(OntologyError, match=r"broken\.urdf is not a readable URDF") as err:
        load_robot(load_kb([onto], use_env=False), "bad_xml")
    assert err.value.line == 7


def test_an_unreadable_collision_mesh_names_the_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # the single arm's URDF with its base's collision cylinder replaced by a mesh file that is no mesh: the hull
    # step refuses it as a RobotError of kind unreadable_file naming the file (trimesh reads it as an empty mesh,
    # whose hull raised a bare ValueError before)
    from grounding.robots.prepare import prepare
    from grounding.world_scene import robot_description

    monkeypatch.setenv("PRAGMATA_CACHE", str(tmp_path / "cache"))
    source = Path(__file__).resolve().parents[2] / "grounding" / "robots" / "single_arm.urdf"
    text = source.read_text()
    cylinder = '<cylinder radius="0.1" length="0.94" />'
    assert text.count(cylinder) == 2  # the base's visual and collision
    at = text.index(cylinder, text.index("<collision>"))
    (tmp_path / "bad.stl").write_bytes(b"not a mesh at all")
    urdf = tmp_path / "single_arm_mesh.urdf"
    urdf.write_text(text[:at] + '<mesh filename="bad.stl" />' + text[at + len(cylinder):])
    onto = tmp_path / "onto"
    onto.mkdir()
    (onto / "mesh.ttl").write_text(
        "@prefix pc: <https://w3id.org/pragmata/core#> .\n@prefix p: <https://w3id.org/pragmata/object#> .\n"
        "@prefix owl: <http://www.w3.org/2002/07/owl#> .\n@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .\n"
        + _ROBOT.format(n="mesh", **{**_GOOD, "urdf": str(urdf)}))
    with pytest.raises(RobotError, match=r"bad\.stl: cannot read this collision mesh") as err:
        prepare(robot_description(load_kb([onto], use_env=False), "bad_mesh"))
    assert (err.value.kind, err.value.robot) == ("unreadable_file", "bad_mesh")


def test_manipulators_by_name(justin: RobotModel, single_arm: RobotModel) -> None:
    assert justin.arms == ("right_arm", "left_arm")
    assert single_arm.arms == ("arm",)
    right = justin.arm("right_arm")
    assert right.joints == tuple(f"right_arm_joint{i}" for i in range(1, 8))
    assert right.tcp_link == "right_arm_tcp"
    assert right.finger_joints == ("right_arm_finger_joint1", "right_arm_finger_joint2")
    assert right.max_opening == pytest.approx(0.12)
    assert right.fingers_for(0.08) == pytest.approx((0.04, 0.04)) and right.opening_of((0.04, 0.04)) == pytest.approx(0.08)
    with pytest.raises(GroundingError, match="has no manipulator 'arm'; it has right_arm, left_arm"):
        justin.arm("arm")


def test_joint_order_differs_between_libraries_but_names_map(justin: RobotModel) -> None:
    # SAPIEN interleaves the two arms (breadth-first), mplib does not: only names are shared
    assert justin.joint_names[:2] == ("right_arm_joint1", "left_arm_joint1")
    world = CollisionWorld(justin)
    assert list(world.robot_values())[:2] == ["left_arm_joint1", "left_arm_joint2"]
    values = {j: 0.1 * k for k, j in enumerate(justin.arm("left_arm").joints)}
    world.set_robot_values(values)
    got = world.robot_values()
    assert all(got[j] == pytest.approx(v) for j, v in values.items())
    q = justin.full_qpos(values)
    assert justin.values_of(q)["left_arm_joint3"] == pytest.approx(0.2)


def test_arms_sit_on_their_sides(justin: RobotModel) -> None:
    for arm, sign in (("right_arm", -1), ("left_arm", 1)):
        shoulder = justin.link_pose(f"{arm}_link2", {})
        assert sign * shoulder.p[1] == pytest.approx(0.22)
        assert 1.05 <= shoulder.p[2] <= 1.15
        assert sign * justin.fk(arm, justin.arm(arm).home).p[1] > 0.2


def test_tool_frame_axes(justin: RobotModel) -> None:
    arm = justin.arm("right_arm")
    values = dict(zip(arm.joints, arm.home))
    values.update(zip(arm.finger_joints, (0.04, 0.04)))
    tcp = justin.link_pose(arm.tcp_link, values)
    palm = tcp.inv() * justin.link_pose(arm.hand_links[0], values)
    finger1 = tcp.inv() * justin.link_pose(arm.finger_links[0], values)
    finger2 = tcp.inv() * justin.link_pose(arm.finger_links[1], values)
    assert palm.p[2] < -0.05  # +z points out of the palm
    assert finger1.p[1] == pytest.approx(0.04, abs=1e-6)  # +y is the opening direction
    assert finger2.p[1] == pytest.approx(-0.04, abs=1e-6)


@pytest.mark.parametrize("name", ["justin", "single_arm"])
def test_home_is_within_limits_and_collision_free(name: str) -> None:
    robot = RobotModel(name)
    for m in robot.manipulators.values():
        assert m.within_limits(m.home)
    world = CollisionWorld(robot)
    assert world.check(robot.home_values()).ok


def test_wrap_into_limits(justin: RobotModel) -> None:
    m = justin.arm("right_arm")
    q = np.array(m.home) + np.array([2 * np.pi, 0, -2 * np.pi, 0, 0, 4 * np.pi, 0])
    wrapped = m.wrap(q)
    assert wrapped is not None and np.allclose(wrapped, m.home)
    assert m.wrap([0, 0, 0, 3.0, 0, 0, 0]) is None  # joint 4 cannot reach 3 rad however wrapped


def test_a_scene_may_stand_the_robot_elsewhere(tmp_path: Path) -> None:
    from kb import SceneError, load_scene

    scene = tmp_path / "moved.yaml"
    scene.write_text('robot: single_arm\nrobot_pose: {x: 0.1, y: 0.2, z: 0, yaw: 90}\nobjects:\n  table: {class: table, pose: {x: 0.85, y: 0, z: 0}}\n')
    kb = load_kb(use_env=False)
    load_scene(kb, scene)
    model = load_robot(kb, "single_arm")
    assert model.description.base == kb.world.robot_base() != kb.robot("single_arm").base
    assert model.link_pose("base_link", {}).distance(kb.world.robot_base())[0] < 1e-6  # type: ignore[arg-type]
    assert CollisionWorld(model).check(model.home_values()).ok
    bad = tmp_path / "bad.yaml"
    bad.write_text('robot: single_arm\nobjects: {}\nrobot_pose: "here"\n')
    with pytest.raises(SceneError, match=r"bad\.yaml:3: robot_pose"):
        load_scene(load_kb(use_env=False), bad)
