"""The same scene gives the same plan in every process, whatever Python's hash salt."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def plan_in_process(scene: str, hash_seed: str, planner: str) -> str:
    env = {**os.environ, "PYTHONHASHSEED": hash_seed, "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, "-m", "reasoner.cli", "plan", str(ROOT / "scenes" / scene),
                          "--planner", planner], capture_output=True, text=True, env=env, cwd=ROOT, check=True)
    return out.stdout


@pytest.mark.parametrize("planner", ["pyperplan", "fd"])
def test_plan_does_not_depend_on_the_hash_salt(planner: str) -> None:
    # with both a squeeze bottle and a dispenser two different plans are valid:
    # which one the planner returns must not change between processes
    plans = {plan_in_process("serve_ketchup_both.yaml", seed, planner) for seed in ("1", "2", "3", "4")}
    assert len(plans) == 1, plans
    assert "serve" in plans.pop()
