"""Template requirements (``pc:requires``) checked by ``lint``, ``plan`` and ``run`` before any simulation.

Fixtures: ``tests/fixtures/reasoner/requirements/bad`` (a squeeze bottle without an
``outlet`` frame, a rimmed tray without a support area) and ``good`` (the same
families extended correctly).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Iterator

import pytest

from kb import load_kb, load_scene
from kb.errors import RequirementError
from reasoner.run import run_task
from reasoner.templates import lint

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "cli"))
from cli_run import run as cli  # noqa: E402

FIXTURES = Path(__file__).resolve().parent.parent / "fixtures"
REQ = FIXTURES / "reasoner" / "requirements"
PLUGINS = FIXTURES / "plugins"


def test_lint_reports_each_class_that_lacks_what_a_template_needs() -> None:
    issues = [i for i in lint(load_kb([REQ / "bad"], use_env=False)) if i.severity == "error"]
    assert {(Path(str(i.file)).name, i.line, i.subject, i.kind) for i in issues} == {
        ("extensions.ttl", 11, "class mayo_bottle", "missing_task_frame"),
        ("extensions.ttl", 16, "class rimmed_tray", "missing_support_area"),
    }
    mayo = next(i for i in issues if i.subject == "class mayo_bottle")
    assert "_squeeze_bottle.serve" in mayo.message and "task frame 'outlet'" in mayo.message
    assert "families.ttl:" in mayo.message  # where the requirement is declared
    tray = next(i for i in issues if i.subject == "class rimmed_tray")
    assert "_object.place" in tray.message and "4 of its shapes share the highest top" in tray.message


def test_lint_cli_fails_with_file_and_line() -> None:
    out, err = cli("lint", "-O", str(REQ / "bad"), code=1)
    assert "extensions.ttl:11: class mayo_bottle: binds ?s of _squeeze_bottle.serve" in out
    assert "extensions.ttl:16: class rimmed_tray: binds ?t of _object.place" in out
    assert "2 problem(s)" in err


def test_correct_extension_passes_lint() -> None:
    assert [i for i in lint(load_kb([REQ / "good"], use_env=False)) if i.severity == "error"] == []
    out, _ = cli("lint", "-O", str(REQ / "good"))
    assert out.strip().endswith("ok: 13 templates, 13 predicates")


def test_plan_and_run_stop_before_planning() -> None:
    _, err = cli("plan", str(REQ / "mayo.yaml"), "-O", str(REQ / "bad"), code=1)
    assert "extensions.ttl:11: class mayo_bottle" in err and "outlet" in err
    kb = load_kb([REQ / "bad"], use_env=False)
    sc = load_scene(kb, REQ / "mayo.yaml")
    before = kb.world.snapshot()
    with pytest.raises(RequirementError) as info:
        run_task(kb, sc.goal or "", seed=0)
    assert info.value.kind == "missing_task_frame" and info.value.subject == "mayo_bottle"
    assert info.value.line == 11
    assert kb.world.snapshot() == before


def test_lint_with_a_scene_checks_its_classes_and_warns_of_what_cannot_take_part() -> None:
    scene = Path(__file__).resolve().parents[2] / "scenes" / "pick_and_place.yaml"
    out, _ = cli("lint", "--scene", str(scene), "-O", str(REQ / "bad"))
    # the world holds neither the mayo bottle nor the rimmed tray: no error; the table cannot be picked
    assert "mayo_bottle" not in out and "rimmed_tray" not in out
    assert "warning: class table: binds ?o of _object.pick" in out and "it has no grasps" in out


def test_malformed_requirement(tmp_path: Path) -> None:
    (tmp_path / "t.ttl").write_text(
        "@prefix pc: <https://w3id.org/pragmata/core#> .\n@prefix p: <https://w3id.org/pragmata/object#> .\n"
        "p:_object.pick pc:requires [ pc:parameter \"?x\" ; pc:taskFrame \"grip\" ] ,\n"
        "                           [ pc:parameter \"?o\" ] .\n")
    issues = [i for i in lint(load_kb([tmp_path], use_env=False)) if i.kind == "bad_requirement"]
    messages = sorted(i.message for i in issues)
    assert len(messages) == 2 and all(Path(str(i.file)).name == "t.ttl" and i.line == 3 for i in issues)
    assert any("exactly one of" in m for m in messages)
    assert any("parameter ?x that the header does not have" in m for m in messages)


@pytest.fixture
def plugins_on_path(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> Iterator[Path]:
    from grounding.bodies import BODIES
    from reasoner.pddl import PLANNERS

    monkeypatch.syspath_prepend(str(PLUGINS / "site"))
    broken = tmp_path / "site"
    (broken / "broken_lab-1.0.dist-info").mkdir(parents=True)
    (broken / "broken_lab-1.0.dist-info" / "METADATA").write_text("Metadata-Version: 2.1\nName: broken-lab\n"
                                                                  "Version: 1.0\n")
    (broken / "broken_lab-1.0.dist-info" / "entry_points.txt").write_text(
        "[pragmata.bodies]\nbroken.body = no_such_module_anywhere:body\nobject.pick = no_such_module_anywhere:x\n")
    monkeypatch.syspath_prepend(str(broken))
    yield broken
    BODIES.forget_entry_points()
    PLANNERS.forget_entry_points()


def test_lint_lists_bodies_and_planners_from_entry_points(plugins_on_path: Path) -> None:
    out, _ = cli("lint", "-O", str(PLUGINS / "ontology"))
    assert "lab.pick_high (pragmata-lab 0.1.0)" in out and "object.pick," in out
    assert "planners: fd, lab_first (pragmata-lab 0.1.0), pyperplan" in out
    # a broken plugin is a warning, not a failure; a clash with a built-in name is ignored
    assert "warning: entry point 'broken.body' of broken-lab 1.0 (pragmata.bodies)" in out
    assert "no_such_module_anywhere:body cannot be loaded: ModuleNotFoundError" in out
    assert "entry point 'object.pick' of broken-lab 1.0 (pragmata.bodies): the name is taken by pragmata" in out
    assert out.strip().endswith("ok: 14 templates, 13 predicates")
