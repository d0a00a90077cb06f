"""``lint`` and template loading: every bad header is reported at its file and line.

Cases: ``tests/fixtures/reasoner/lint/cases.yaml``, one bad template per file of ``lint/bad/``.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path
from typing import Any

import pytest
import yaml
from reasoner_cases import FIXTURES, ROOT, scene_world

from kb import TemplateError, load_kb
from reasoner.domain import build_task
from reasoner.templates import lint, load_templates

BAD = FIXTURES / "lint" / "bad"
CASES: list[dict[str, Any]] = yaml.safe_load((FIXTURES / "lint" / "cases.yaml").read_text(encoding="utf-8"))
IDS = [c["file"].removesuffix(".ttl") for c in CASES]


@pytest.fixture(scope="module")
def bad_issues() -> list[Any]:
    return lint(load_kb([BAD], use_env=False))


def test_every_bad_file_has_a_case() -> None:
    assert sorted(c["file"] for c in CASES) == sorted(p.name for p in BAD.glob("*.ttl"))


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_lint_reports_file_and_line(case: dict[str, Any], bad_issues: list[Any]) -> None:
    mine = [i for i in bad_issues if i.file is not None and Path(i.file).name == case["file"]]
    assert len(mine) == 1, [str(i) for i in mine]
    issue = mine[0]
    assert issue.line == case["line"]
    text = str(issue)
    prefix = f"{case['file']}:{case['line']}: "
    assert prefix in text
    assert re.search(case["message"], text.split(prefix, 1)[1]), text


@pytest.mark.parametrize("case", [c for c in CASES if c["raises"]], ids=[i for i, c in zip(IDS, CASES) if c["raises"]])
def test_loading_raises_at_the_same_place(case: dict[str, Any], tmp_path: Path) -> None:
    shutil.copy(BAD / case["file"], tmp_path / case["file"])
    kb = load_kb([tmp_path], use_env=False)
    located = re.escape(f"{case['file']}:{case['line']}: ")
    with pytest.raises(TemplateError, match=located + case["message"]) as info:
        load_templates(kb)
    assert info.value.line == case["line"] and Path(str(info.value.path)).name == case["file"]
    kb2, sc = scene_world(ROOT / "scenes" / "pick_and_place.yaml", ontology=(tmp_path,))
    with pytest.raises(TemplateError, match=located):
        build_task(kb2, sc.goal)


def test_lint_issues_are_in_file_order(bad_issues: list[Any]) -> None:
    keys = [(str(i.file), i.line) for i in bad_issues]
    assert keys == sorted(keys) and len(bad_issues) == len(CASES)


def test_packaged_ontology_lints_clean() -> None:
    assert lint(load_kb(use_env=False)) == []


def test_paper_templates() -> None:
    """The paper's five templates, each owned by its class, with a registered body."""
    kb = load_kb(use_env=False)
    got = {t.name: (t.owner, t.action_name, t.body, t.action.variables) for t in load_templates(kb)
           if t.file is not None and t.file.name == "families.ttl"}
    assert got == {
        "_object.pick": ("_object", "pick", "object.pick", ("?o", "?m", "?t")),
        "_object.place": ("_object", "place", "object.place", ("?o", "?t", "?m")),
        "_squeeze_bottle.serve": ("_squeeze_bottle", "serve", "squeeze_bottle.serve", ("?s", "?g", "?l", "?m")),
        "_dispenser.serve": ("_dispenser", "serve", "dispenser.serve", ("?s", "?g", "?l", "?m1", "?m2")),
        "_shear.cut": ("_shear", "cut", "shear.cut", ("?s", "?r", "?m1", "?m2")),
    }
    serve_b, serve_d = (next(t for t in load_templates(kb) if t.name == n) for n in
                        ("_squeeze_bottle.serve", "_dispenser.serve"))
    assert serve_b.action.add_effects == serve_d.action.add_effects  # polymorphism: the same effect


def test_templates_follow_ontology_changes(tmp_path: Path) -> None:
    """Parsed templates are cached per knowledge base; another kb sees its own ontology."""
    plain = load_kb(use_env=False)
    shutil.copy(BAD / "first_param.ttl", tmp_path / "first_param.ttl")
    bad = load_kb([tmp_path], use_env=False)
    n = len(load_templates(plain))
    assert n >= 5
    with pytest.raises(TemplateError, match="lint_owner"):
        load_templates(bad)
    assert len(load_templates(plain)) == n
