"""The README's task scripts run as they are and report the solved task."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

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


def test_a_task_script_refuses_a_bad_seed_before_any_work() -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    for args in (["-1"], ["abc"], ["0", "1"]):
        out = subprocess.run([sys.executable, str(ROOT / "scenes" / "pick_and_place.py"), *args],
                             capture_output=True, text=True, env=env, cwd=ROOT)
        assert out.returncode == 2, out.stderr[-2000:]
        assert out.stdout == "" and "usage: pick_and_place.py [SEED]" in out.stderr
        assert "planning" not in out.stderr and "Traceback" not in out.stderr
