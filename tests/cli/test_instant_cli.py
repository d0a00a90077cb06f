"""The commands that do not simulate import nothing of the simulator, and print no library warnings.

Each command runs in a fresh interpreter (a subprocess), through the same
entry point as the ``pragmata`` script; afterwards the interpreter lists the
top-level packages it imported. None of the simulator's may be among them.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import owlready2
import pytest

ROOT = Path(__file__).resolve().parent.parent.parent
PNP = str(ROOT / "scenes" / "pick_and_place.yaml")

#: top-level packages of the simulator and motion stack (and what only they pull in)
SIMULATOR = ("sapien", "mplib", "toppra", "matplotlib", "ompl", "trimesh", "coacd", "imageio", "grounding.sim",
             "grounding.engine", "scipy")

_PROBE = """
import json, sys
from reasoner.cli import main
code = main(sys.argv[2:])
mods = sorted(m for m in sys.modules if m.split('.')[0] in {tops!r} or m in {full!r})
with open(sys.argv[1], 'w') as f:
    json.dump({{'code': code, 'modules': mods}}, f)
"""

COMMANDS = [
    ["query", "SELECT ?c WHERE { ?c rdfs:subClassOf* p:_container }", "--format", "json"],
    ["query", "ASK { ?s ?p ?o }", "-s", PNP],
    ["classes"],
    ["show", "small_bottle"],
    ["show", "small_bottle", "-s", PNP],
    ["lint"],
    ["domain", PNP],
    ["domain", PNP, "--portable"],
    ["problem", PNP],
    ["plan", PNP],
    ["plan", PNP, "--planner", "fd"],
]
#: ``lint`` builds every grasp set to check it, antipodal grasps of mesh objects included, so it may use
#: the mesh geometry libraries (never the simulator or the motion stack)
GEOMETRY = {"lint": ("trimesh", "scipy")}
needs_java = pytest.mark.skipif(shutil.which(owlready2.JAVA_EXE) is None, reason="HermiT needs Java")


def _probe(args: list[str], tmp_path: Path) -> tuple[dict[str, object], subprocess.CompletedProcess[str]]:
    tops = tuple(sorted({m.split(".")[0] for m in SIMULATOR if "." not in m}))
    full = tuple(sorted(m for m in SIMULATOR if "." in m))
    out = tmp_path / "probe.json"
    env = {k: v for k, v in os.environ.items() if k not in ("PRAGMATA_ONTOLOGY_PATH", "PYTHONWARNINGS")}
    env["PYTHONPATH"] = str(ROOT)
    proc = subprocess.run([sys.executable, "-c", _PROBE.format(tops=tops, full=full), str(out), *args],
                          capture_output=True, text=True, cwd=ROOT, env=env, check=False)
    assert out.is_file(), proc.stderr
    return json.loads(out.read_text()), proc


def _checked_robots() -> None:
    """Check every packaged robot once in this process (``lint`` checks each robot's home configuration with
    the collision library the first time it sees that description and caches the outcome; a robot it has
    checked before costs it no simulator import)."""
    from grounding.robots.check import lint_robots
    from kb import load_kb

    lint_robots(load_kb(use_env=False))


@pytest.mark.parametrize("args", COMMANDS, ids=[" ".join(a[:1] + a[2:]) for a in COMMANDS])
def test_command_imports_no_simulator(args: list[str], tmp_path: Path) -> None:
    if args[0] == "lint":
        _checked_robots()
    data, proc = _probe(args, tmp_path)
    assert data["code"] == 0, proc.stderr
    allowed = GEOMETRY.get(args[0], ())
    modules = [m for m in data["modules"] if m.split(".")[0] not in allowed]  # type: ignore[attr-defined]
    assert modules == [], f"pragmata {args[0]} imported {modules}"
    assert "Warning" not in proc.stderr and "warn" not in proc.stderr.lower(), proc.stderr


@needs_java
def test_check_imports_no_simulator(tmp_path: Path) -> None:
    data, proc = _probe(["check"], tmp_path)
    assert data["code"] == 0, proc.stderr
    assert data["modules"] == []


def test_query_prints_nothing_on_stderr() -> None:
    """A normal run of the console script: the answer on stdout, nothing on stderr (no library warnings)."""
    env = {k: v for k, v in os.environ.items() if k not in ("PRAGMATA_ONTOLOGY_PATH", "PYTHONWARNINGS")}
    env["PYTHONPATH"] = str(ROOT)
    proc = subprocess.run([sys.executable, "-m", "reasoner.cli", "query", "ASK { ?s ?p ?o }"], capture_output=True,
                          text=True, cwd=ROOT, env=env, check=False)
    assert proc.returncode == 0 and proc.stdout.strip() == "true"
    assert proc.stderr == ""


def test_simulator_import_prints_no_vulkan_warning() -> None:
    """Importing the simulator layer (what ``run`` does) no longer prints SAPIEN's libvulkan fallback warning."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONWARNINGS"}
    env["PYTHONPATH"] = str(ROOT)
    proc = subprocess.run([sys.executable, "-W", "default", "-c", "import grounding.sim, sapien"], capture_output=True,
                          text=True, cwd=ROOT, env=env, check=False)
    assert proc.returncode == 0, proc.stderr
    assert "libvulkan" not in proc.stderr
