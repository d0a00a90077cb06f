"""mplib's C++ core is imported without its Python planner (toppra, matplotlib, scipy), which still loads on use."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent.parent

_PROBE = """
import json, sys
from grounding.sim.collision import CollisionWorld  # the collision layer: mplib.pymp
core = sorted(m for m in ('toppra', 'matplotlib', 'scipy', 'mplib.planner') if m in sys.modules)
import mplib
from mplib import Planner  # the rest of the package, on first use
print(json.dumps({'core': core, 'planner': Planner.__module__, 'version': mplib.__version__,
                  'after': sorted(m for m in ('toppra', 'mplib.planner') if m in sys.modules)}))
"""


def test_the_collision_layer_imports_no_planner_and_the_whole_package_still_loads_on_use() -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, check=True)
    got = json.loads(done.stdout.strip().splitlines()[-1])
    assert got["core"] == []
    assert got["planner"] == "mplib.planner" and got["version"].startswith("0.2")
    assert got["after"] == ["mplib.planner", "toppra"]
