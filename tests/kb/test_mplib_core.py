"""Packages entered lazily (:mod:`kb.lazy_import`): mplib's C++ core is imported without its Python planner
(toppra, matplotlib, scipy), and loading a robot's URDF without trimesh's body (and scipy); both still load on use."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from kb.lazy_import import lazy

ROOT = Path(__file__).resolve().parent.parent.parent

_PROBE = """
import json, sys
from grounding.sim.collision import CollisionWorld  # the collision layer: mplib.pymp
core = sorted(m for m in ('toppra', 'matplotlib', 'scipy', 'mplib.planner') if m in sys.modules)
from kb import load_kb
from grounding.world_scene import load_robot
load_robot(load_kb(use_env=False), 'justin')  # SAPIEN's URDF loader (urchin) imports trimesh
urdf = sorted(m for m in ('trimesh.base', 'scipy') if m in sys.modules)
import mplib
from mplib import Planner  # the rest of the package, on first use
import trimesh
box = trimesh.creation.box(extents=(0.1, 0.2, 0.3))  # trimesh's __init__, on first use
print(json.dumps({'core': core, 'urdf': urdf, 'planner': Planner.__module__, 'version': mplib.__version__,
                  'after': sorted(m for m in ('toppra', 'mplib.planner') if m in sys.modules),
                  'volume': round(float(box.volume), 6)}))
"""


def test_the_collision_layer_and_the_urdf_loader_import_neither_planner_nor_trimesh_which_load_on_use() -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, check=True)
    got = json.loads(done.stdout.strip().splitlines()[-1])
    assert got["core"] == []
    assert got["urdf"] == []
    assert got["planner"] == "mplib.planner" and got["version"].startswith("0.2")
    assert got["after"] == ["mplib.planner", "toppra"]
    assert got["volume"] == 0.006


def test_a_lazy_package_runs_its_init_at_the_first_name_it_defines(tmp_path: Path,
                                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    pkg = tmp_path / "lazy_probe_pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("import sys\nsys.lazy_probe_runs = getattr(sys, 'lazy_probe_runs', 0) + 1\n"
                                     "VALUE = 42\n")
    (pkg / "part.py").write_text("PART = 'part'\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "lazy_probe_pkg", raising=False)
    monkeypatch.delitem(sys.modules, "lazy_probe_pkg.part", raising=False)
    mod = lazy("lazy_probe_pkg")
    assert mod is sys.modules["lazy_probe_pkg"]
    import lazy_probe_pkg  # an import statement does not run it
    from lazy_probe_pkg.part import PART  # nor does a submodule
    assert PART == "part" and getattr(sys, "lazy_probe_runs", 0) == 0
    assert lazy_probe_pkg.VALUE == 42 and sys.lazy_probe_runs == 1  # type: ignore[attr-defined]
    assert lazy("lazy_probe_pkg") is mod and lazy_probe_pkg.VALUE == 42 and sys.lazy_probe_runs == 1  # type: ignore[attr-defined]
    assert lazy("no_such_package_here") is None
    monkeypatch.delattr(sys, "lazy_probe_runs")
