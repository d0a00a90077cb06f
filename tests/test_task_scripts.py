"""The README's task scripts run as they are and report the solved task."""

from __future__ import annotations

import os
import runpy
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_serve_ketchup_bottle_script_solves_and_reports() -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, str(ROOT / "scenes" / "serve_ketchup_bottle.py"), "0"],
                         capture_output=True, text=True, env=env, cwd=ROOT)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "_squeeze_bottle.serve ketchup_bottle bowl ketchup right_arm" in out.stdout
    assert "(filled bowl ketchup)" in out.stdout.split("final facts:")[1]
    # progress of every long step on stderr as it happens, no library warnings
    assert out.stderr.startswith("planning (filled bowl ketchup)\n"), out.stderr[:500]
    assert "executing the plan in the physics scene\n  executing step 1 (1/2): pick_1, " in out.stderr
    assert "\n  executing step 2 (2/2): serve_1, " in out.stderr
    assert "libvulkan" not in out.stderr and "Warning" not in out.stderr


def test_a_task_script_refuses_a_bad_seed_before_any_work(capsys: pytest.CaptureFixture[str],
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    """The script as a process once (its exit code), then the script itself run in this interpreter for the
    other bad arguments (the same file as ``__main__``, without paying for a new interpreter)."""
    script = ROOT / "scenes" / "pick_and_place.py"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, str(script), "-1"], capture_output=True, text=True, env=env, cwd=ROOT)
    assert out.returncode == 2, out.stderr[-2000:]
    said = [(out.stdout, out.stderr)]
    monkeypatch.setattr(sys, "path", list(sys.path))  # the script puts the repository first on it
    for args in (["abc"], ["0", "1"]):
        monkeypatch.setattr(sys, "argv", [str(script), *args])
        with pytest.raises(SystemExit) as exited:
            runpy.run_path(str(script), run_name="__main__")
        assert exited.value.code == 2
        said.append(capsys.readouterr())
    for stdout, stderr in said:
        assert stdout == "" and "usage: pick_and_place.py [SEED]" in stderr
        assert "planning" not in stderr and "Traceback" not in stderr
