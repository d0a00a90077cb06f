"""The same scene gives the same plan in every process, whatever Python's hash salt.

One fresh process per salt plans the scene with each planner in turn (``pragmata plan``, the CLI's own entry
point, called once per planner); the plans of one planner are compared across the salts.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PLANNERS = ("pyperplan", "fd")
#: run in the fresh process: ``pragmata plan SCENE --planner P`` for each planner, each output ended by a line
#: naming the planner and its exit code
PLAN_WITH_EACH = """import sys
from reasoner.cli import main
for planner in sys.argv[2:]:
    code = main(["plan", sys.argv[1], "--planner", planner])
    print(f"== {planner} {code}", flush=True)
"""


def plans_in_process(scene: str, hash_seed: str) -> dict[str, str]:
    """The printed plan of each planner, from one process whose hash salt is ``hash_seed``."""
    env = {**os.environ, "PYTHONHASHSEED": hash_seed, "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, "-c", PLAN_WITH_EACH, str(ROOT / "scenes" / scene), *PLANNERS],
                         capture_output=True, text=True, env=env, cwd=ROOT, check=True)
    plans: dict[str, str] = {}
    text: list[str] = []
    for line in out.stdout.splitlines(keepends=True):
        if line.startswith("== "):
            _, planner, code = line.split()
            assert code == "0", (planner, out.stderr[-2000:])
            plans[planner], text = "".join(text), []
        else:
            text.append(line)
    assert tuple(plans) == PLANNERS, out.stdout
    return plans


def test_plan_does_not_depend_on_the_hash_salt() -> None:
    # with both a squeeze bottle and a dispenser two different plans are valid:
    # which one each planner returns must not change between processes
    runs = [plans_in_process("serve_ketchup_both.yaml", seed) for seed in ("1", "2", "3", "4")]
    for planner in PLANNERS:
        plans = {run[planner] for run in runs}
        assert len(plans) == 1, (planner, plans)
        assert "serve" in plans.pop()
