"""Worlds that cannot be, through the command line: ``lint --scene``, ``plan`` and ``run`` exit 1 with
the file, line and message (tests/fixtures/kb/physical/cases.yaml), and no traceback."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml
from cli_run import run

from kb.errors import where

ROOT = Path(__file__).resolve().parent.parent.parent
PHYSICAL = ROOT / "tests" / "fixtures" / "kb" / "physical"
CASES = yaml.safe_load((PHYSICAL / "cases.yaml").read_text(encoding="utf-8"))["worlds"]
ON_LOAD = [pytest.param(c, id=c["id"]) for c in CASES if not c.get("start")]


def _line(case: dict[str, Any]) -> str:
    return f"error: {where(PHYSICAL / case['file'], case['line'])}: {case['error']}\n"


@pytest.mark.parametrize("case", ON_LOAD)
def test_plan_refuses_it(case: dict[str, Any]) -> None:
    out, err = run("plan", str(PHYSICAL / case["file"]), code=1)
    assert (out, err) == ("", _line(case))


@pytest.mark.parametrize("case", ON_LOAD)
def test_lint_with_the_scene_refuses_it(case: dict[str, Any]) -> None:
    out, err = run("lint", "--scene", str(PHYSICAL / case["file"]), code=1)
    assert (out, err) == ("", _line(case))


@pytest.mark.parametrize("case", [pytest.param(c, id=c["id"]) for c in CASES if c.get("start")])
def test_run_refuses_a_robot_inside_an_object_before_planning(case: dict[str, Any], tmp_path: Path) -> None:
    saved = tmp_path / "after.trig"
    out, err = run("-q", "run", str(PHYSICAL / case["file"]), "--no-execute", "--save-world", str(saved), code=1)
    assert (out, err) == ("", _line(case))
    assert not saved.exists()  # nothing was written


def test_the_tolerance_is_an_option_and_a_setting() -> None:
    hovering = str(PHYSICAL / "scenes" / "hovering.yaml")  # 2 cm above the table
    run("plan", hovering, "--contact-tolerance", "0.03")
    _, err = run("plan", hovering, "--contact-tolerance", "0.5", code=2)
    assert "setting contact_tolerance must be a positive number of metres up to 0.05, got 0.5" in err
    _, err = run("run", hovering, "--set", "contact_tolerance=-1", code=2)
    assert err == "error: setting contact_tolerance must be a positive number of metres up to 0.05, got -1.0\n"
