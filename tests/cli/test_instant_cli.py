"""The commands that do not simulate import nothing of the simulator, and print no library warnings.

Each command runs in a fresh process through the same entry point as the
``pragmata`` script; afterwards the process lists the top-level packages it
imported. None of the simulator's may be among them. The processes are forked
from one interpreter that has only imported that entry point (:mod:`forked`),
so each command starts as a new interpreter would; what the import itself
prints is checked too.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Iterator

import owlready2
import pytest
from forked import Forked, Forker

ROOT = Path(__file__).resolve().parent.parent.parent
PNP = str(ROOT / "scenes" / "pick_and_place.yaml")

#: top-level packages of the simulator and motion stack (and what only they pull in)
SIMULATOR = ("sapien", "mplib", "toppra", "matplotlib", "ompl", "trimesh", "coacd", "imageio", "grounding.sim",
             "grounding.engine", "scipy")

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


@pytest.fixture(scope="module")
def forker(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Forker]:
    env = {k: v for k, v in os.environ.items() if k not in ("PRAGMATA_ONTOLOGY_PATH", "PYTHONWARNINGS")}
    env["PYTHONPATH"] = str(ROOT)
    f = Forker(tmp_path_factory.mktemp("forked"), env)
    yield f
    f.close()


def _probe(args: list[str], forker: Forker) -> Forked:
    """``pragmata *args`` in a fresh process (:mod:`forked`); the import of the entry point printed no warning."""
    probed = forker.run(*args, listed=SIMULATOR)
    imported = forker.import_stderr.read_text()
    assert "Warning" not in imported and "warn" not in imported.lower(), imported
    return probed


def _checked_robots() -> None:
    """Check every packaged robot once in this process (``lint`` checks each robot's home configuration with
    the collision library the first time it sees that description and caches the outcome; a robot it has
    checked before costs it no simulator import)."""
    from grounding.robots.check import lint_robots
    from kb import load_kb

    lint_robots(load_kb(use_env=False))


@pytest.mark.parametrize("args", COMMANDS, ids=[" ".join(a[:1] + a[2:]) for a in COMMANDS])
def test_command_imports_no_simulator(args: list[str], forker: Forker) -> None:
    if args[0] == "lint":
        _checked_robots()
    probed = _probe(args, forker)
    assert probed.returncode == 0, probed.stderr
    allowed = GEOMETRY.get(args[0], ())
    modules = [m for m in probed.modules if m.split(".")[0] not in allowed]
    assert modules == [], f"pragmata {args[0]} imported {modules}"
    assert "Warning" not in probed.stderr and "warn" not in probed.stderr.lower(), probed.stderr


@needs_java
def test_check_imports_no_simulator(forker: Forker) -> None:
    probed = _probe(["check"], forker)
    assert probed.returncode == 0, probed.stderr
    assert probed.modules == []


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
