"""``pragmata migrate``: old text forms rewritten in place, checked, idempotent; the old form refused.

The fixture (``tests/fixtures/kb/migrate``: a class, a template and a robot in a user namespace, and a
scene) is in the old text form under a ``.old`` suffix; each test works on a copy.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from kb import load_kb, load_scene
from kb.errors import OldFormError, OldSceneFormError
from kb.migrate import find_old_forms, migrate, rewrite
from reasoner.cli import app

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "kb" / "migrate"


def _copy(tmp: Path) -> tuple[Path, Path]:
    """The fixture as ``onto/lab.ttl`` and ``scene.yaml`` under ``tmp``."""
    (tmp / "onto").mkdir()
    ttl, scene = tmp / "onto" / "lab.ttl", tmp / "scene.yaml"
    shutil.copy(FIXTURE / "lab.ttl.old", ttl)
    shutil.copy(FIXTURE / "scene.yaml.old", scene)
    return ttl, scene


@pytest.fixture(scope="module")
def migrated(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, dict[Path, str], object]:
    ttl, scene = _copy(tmp_path_factory.mktemp("migrated"))
    before = {p: p.read_text() for p in (ttl, scene)}
    report = migrate([ttl.parent, scene])
    return ttl, scene, before, report


def test_migrate_rewrites_only_the_values(migrated: tuple[Path, Path, dict[Path, str], object]) -> None:
    ttl, scene, before, report = migrated
    assert sorted(report.written) == sorted([ttl, scene]) and not report.refused and not report.left  # type: ignore[attr-defined]
    text = ttl.read_text()
    assert 'pc:size [ a pc:Extent ; pc:x 0.14 ; pc:y 0.055 ; pc:z 0.20 ] ; pc:offset [ a pc:Pose ; pc:x 0.0 ; ' \
           'pc:y 0.0 ; pc:z 0.1 ]' in text
    assert 'pc:pose [ a pc:Pose ; pc:x 0.05 ; pc:y 0.0 ; pc:z 0.2 ; pc:yaw 90.0 ]' in text
    assert "pc:hand p:two_finger" in text and "pc:body <https://w3id.org/pragmata/body#object.pick>" in text
    assert '[ a pc:GripperJoint ; pc:joint "arm_finger_joint1" ; pc:open 0.04 ; pc:closed 0.0 ] , ' \
           '[ a pc:GripperJoint ; pc:joint "arm_finger_joint2" ]' in text
    # comments and every line but the home's stay as they were; the home is one joint per line
    old_lines, new_lines = before[ttl].splitlines(), text.splitlines()
    assert [ln for ln in old_lines if ln.lstrip().startswith("#")] == [ln for ln in new_lines if ln.lstrip().startswith("#")]
    assert len(new_lines) == len(old_lines) + 6
    assert new_lines[-1].endswith('pc:value -0.33 ] ] .  # the shipped single arm\'s home')
    assert scene.read_text() == before[scene].replace('"0 0.05 0"', "{x: 0, y: 0.05, z: 0}") \
        .replace('"0.85 0 0"', "{x: 0.85, y: 0, z: 0}").replace('"0.6 -0.2 90"', "{x: 0.6, y: -0.2, yaw: 90}")


def test_the_migrated_files_read_as_the_old_ones_meant(migrated: tuple[Path, Path, dict[Path, str], object]) -> None:
    ttl, scene, _, _ = migrated
    kb = load_kb([ttl.parent], use_env=False)
    box = kb.get_prop("lab.carton", "shape")[0]
    assert box.size == (0.14, 0.055, 0.2) and box.offset.p == (0.0, 0.0, 0.1)
    assert [g.name for g in kb.get_prop("lab.carton", "graspSet", "two_finger")] == ["from_top"]
    assert next(t for t in kb.templates() if t.name == "lab.carton.pick").body == "object.pick"
    bot = kb.robot("lab.bot")
    assert bot.arms[0].home == (-1.93, 0.98, -1.21, 1.78, -0.32, 1.57, -0.33)  # in the chain's order
    assert [(g.name, g.open, g.closed) for g in bot.arms[0].gripper] == [("arm_finger_joint1", 0.04, 0.0),
                                                                         ("arm_finger_joint2", None, None)]
    assert bot.base.p == (0.0, 0.1, 0.0) and bot.arms[0].tcp.p == (0.0, 0.0, 0.095)
    load_scene(kb, scene)
    assert kb.world.pose("carton").p[:2] == (0.6, -0.2) and kb.world.robot_base().p == (0.0, 0.05, 0.0)


def test_migrate_again_changes_nothing(migrated: tuple[Path, Path, dict[Path, str], object]) -> None:
    ttl, scene, _, _ = migrated
    texts = {p: p.read_bytes() for p in (ttl, scene)}
    report = migrate([ttl.parent, scene])
    assert report.written == [] and report.found == []
    assert {p: p.read_bytes() for p in (ttl, scene)} == texts
    res = CliRunner().invoke(app, ["migrate", "--check", str(ttl.parent), str(scene)])
    assert (res.exit_code, res.stdout.strip()) == (0, "no old forms")


def test_check_lists_every_old_form_and_writes_nothing(tmp_path: Path) -> None:
    ttl, scene = _copy(tmp_path)
    texts = {p: p.read_bytes() for p in (ttl, scene)}
    res = CliRunner().invoke(app, ["migrate", "--check", str(tmp_path)])
    assert res.exit_code == 1
    lines = res.stdout.splitlines()
    assert f'{ttl}:13: pc:size "0.14 0.055 0.20" -> [ a pc:Extent ; pc:x 0.14 ; pc:y 0.055 ; pc:z 0.20 ]' in lines  # old form
    assert f'{scene}:6: at: "0.6 -0.2 90" -> {{x: 0.6, y: -0.2, yaw: 90}}' in lines  # the old form and the new
    assert lines[-1] == "15 old forms in 2 files"
    assert {p: p.read_bytes() for p in (ttl, scene)} == texts


def _only(path: Path, term: str) -> None:
    """Leave only the old forms of ``term`` in ``path`` (convert the others)."""
    text = path.read_text()
    path.write_text(rewrite(text, [f for f in find_old_forms(path, text) if f.term != term]))


def test_the_old_form_is_refused_at_its_line_with_the_new_form(tmp_path: Path) -> None:
    ttl, scene = _copy(tmp_path)
    _only(ttl, "size")
    _only(scene, "robot_pose")
    with pytest.raises(OldFormError) as err:
        load_kb([ttl.parent], use_env=False)
    e = err.value
    assert (e.kind, e.term, e.old, Path(e.path or "").name, e.line) == ("old_form", "size", "0.14 0.055 0.20",
                                                                         "lab.ttl", 13)
    assert e.new == "[ a pc:Extent ; pc:x 0.14 ; pc:y 0.055 ; pc:z 0.20 ]"
    assert 'use pc:size [ a pc:Extent ; pc:x 0.14 ; pc:y 0.055 ; pc:z 0.20 ]' in e.message
    assert "pragmata migrate" in e.message
    with pytest.raises(OldSceneFormError) as serr:
        load_scene(load_kb(use_env=False), scene)
    s = serr.value
    assert (s.kind, s.term, s.old, s.new, s.line) == ("old_form", "robot_pose", "0 0.05 0", "{x: 0, y: 0.05, z: 0}", 3)
    assert "pragmata migrate" in s.message
    res = CliRunner().invoke(app, ["classes", "-O", str(ttl.parent)])
    assert res.exit_code == 1 and f"{ttl}:13:" in res.stderr and "pragmata migrate" in res.stderr


def test_a_home_is_refused_with_its_joints_named(tmp_path: Path) -> None:
    ttl, _ = _copy(tmp_path)
    _only(ttl, "home")
    with pytest.raises(OldFormError) as err:
        load_kb([ttl.parent], use_env=False)
    assert err.value.term == "home" and err.value.line == 33
    assert err.value.new.startswith('[ a pc:JointValue ; pc:joint "arm_joint1" ; pc:value -1.93 ] , '
                                    '[ a pc:JointValue ; pc:joint "arm_joint2" ; pc:value 0.98 ]')


def test_a_rewrite_that_would_change_a_value_is_refused_and_the_file_left(tmp_path: Path) -> None:
    ttl, scene = _copy(tmp_path)
    texts = {p: p.read_bytes() for p in (ttl, scene)}

    def slipping(text: str, found: object) -> str:  # a converter that gets one number wrong
        return rewrite(text, found).replace("pc:y 0.055", "pc:y 0.056").replace("y: -0.2,", "y: -0.3,")  # type: ignore[arg-type]

    report = migrate([ttl.parent, scene], rewriter=slipping)
    assert report.written == [] and sorted(e.path for e in report.refused) == sorted([str(ttl), str(scene)])
    assert all(e.kind == "changed" for e in report.refused)
    assert "graph differs" in next(e.message for e in report.refused if e.path == str(ttl))
    assert "values differ" in next(e.message for e in report.refused if e.path == str(scene))
    assert {p: p.read_bytes() for p in (ttl, scene)} == texts
    assert not [p for p in tmp_path.rglob("*") if ".migrate" in p.name]  # no temporary file is left


def test_embedded_snippets_are_rewritten_line_by_line(tmp_path: Path) -> None:
    test = tmp_path / "test_x.py"
    test.write_text('TTL = """p:cup pc:shape [ a pc:Box ; pc:size "0.1 0.2 0.3" ] ; pc:hand "two_finger" ."""\n'  # old form
                    'SCENE = f"  cup: {{class: cup, on: table, at: \\"0.6 -0.2\\"}}"\n'
                    'ROBOT = \'pc:home "0 0 0"\'\n')  # old form
    res = CliRunner().invoke(app, ["migrate", "--embedded", str(tmp_path)])
    assert res.exit_code == 1 and f"left {test}:3: pc:home" in res.stdout  # a home needs its chain's joints
    assert test.read_text().splitlines() == [
        'TTL = """p:cup pc:shape [ a pc:Box ; pc:size [ a pc:Extent ; pc:x 0.1 ; pc:y 0.2 ; pc:z 0.3 ] ] ; '
        'pc:hand p:two_finger ."""',
        'SCENE = f"  cup: {{class: cup, on: table, at: {{x: 0.6, y: -0.2}}}}"',
        'ROBOT = \'pc:home "0 0 0"\'']  # the old form, left
