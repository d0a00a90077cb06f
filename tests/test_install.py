"""pragmata installed from its wheel, anywhere: the commands find their files in the installed packages.

The wheel is built from a copy of the repository's packaging inputs with the
environment's setuptools (``pip wheel --no-deps --no-build-isolation``),
installed without dependencies into a temporary target folder, and the
installed ``pragmata`` runs from a folder outside the repository with only
that target on ``PYTHONPATH`` (the dependencies come from this environment).
Every pragmata module it loads must come from the target, never from the
source tree.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tomllib
import zipfile
from email.parser import Parser
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
#: the top-level packages of the distribution (``ontology`` holds data only)
PACKAGES = ("kb", "reasoner", "grounding", "ontology")
SCENE = ROOT / "scenes" / "pick_and_place.yaml"


class Installed:
    """A built wheel, its install target and a folder outside the repository to run commands in."""

    def __init__(self, wheel: Path, target: Path, work: Path, cache: Path) -> None:
        self.wheel = wheel
        self.target = target
        self.work = work
        self.env = {k: v for k, v in os.environ.items() if k not in ("PRAGMATA_ONTOLOGY_PATH", "PRAGMATA_KB")}
        # processed robot files keyed by the installed copy's paths go to the test's folder, not the user's cache
        self.env.update(PYTHONPATH=str(target), PRAGMATA_QUIET="1", PRAGMATA_CACHE=str(cache))

    def pragmata(self, *args: str) -> subprocess.CompletedProcess[str]:
        """The installed console script, run in :attr:`work`."""
        return subprocess.run([str(self.target / "bin" / "pragmata"), *args], capture_output=True, text=True,
                              cwd=self.work, env=self.env)

    def python(self, code: str) -> subprocess.CompletedProcess[str]:
        """``python -c code`` in :attr:`work` with the same environment."""
        return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=self.work,
                              env=self.env)


def _pip(*args: str) -> None:
    out = subprocess.run([sys.executable, "-m", "pip", *args, "--no-index", "--no-deps", "--quiet"],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Installed:
    base = tmp_path_factory.mktemp("install")
    assert not base.resolve().is_relative_to(ROOT)
    source = base / "source"  # what a source distribution holds: no tests, no build leftovers in the repository
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        source.mkdir(exist_ok=True)
        shutil.copy2(ROOT / name, source / name)
    for name in PACKAGES:
        shutil.copytree(ROOT / name, source / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    _pip("wheel", "--no-build-isolation", "--wheel-dir", str(base / "dist"), str(source))
    (wheel,) = (base / "dist").glob("pragmata-*.whl")
    target = base / "target"
    _pip("install", "--target", str(target), str(wheel))
    work = base / "work"
    work.mkdir()
    shutil.copy2(SCENE, work / SCENE.name)  # a user's scene file in a folder of their own
    return Installed(wheel, target, work, base / "cache")


def _data_files() -> set[str]:
    """Every file of the packages that is not Python source: what the wheel must carry as package data."""
    out = set()
    for name in PACKAGES:
        for f in (ROOT / name).rglob("*"):
            if f.is_file() and f.suffix not in (".py", ".pyc") and "__pycache__" not in f.parts:
                out.add(f.relative_to(ROOT).as_posix())
    return out


def test_the_wheel_carries_every_file_the_commands_read_and_the_metadata(installed: Installed) -> None:
    with zipfile.ZipFile(installed.wheel) as z:
        names = set(z.namelist())
        (meta_name,) = [n for n in names if n.endswith(".dist-info/METADATA")]
        meta = Parser().parsestr(z.read(meta_name).decode())
        assert any(n.endswith(".dist-info/LICENSE") or "/licenses/LICENSE" in n for n in names)
    missing = _data_files() - names
    assert not missing, f"package data missing from the wheel: {sorted(missing)}"
    assert "ontology/pragmata.ttl" in names and "ontology/objects/ycb.ttl" in names
    assert "grounding/robots/justin.urdf" in names and "grounding/vendor/three/three.module.min.js" in names
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert meta["Version"] == project["version"]
    assert "License :: OSI Approved :: MIT License" in meta.get_all("Classifier")
    assert meta.get_content_type() and "pragmata" in meta.get_payload()  # the README is the long description
    requires = meta.get_all("Requires-Dist")
    assert not [r for r in requires if r.startswith("opencv")]  # nothing imports it
    assert [r.split(";")[1].strip() for r in requires if r.startswith("rdflib")] == ['extra == "dev"']  # tests only
    core = {re.split(r"[<>=!~ ;\[]", r)[0] for r in requires if "extra ==" not in r}
    heavy = {"sapien", "mplib", "ompl", "coacd", "example-robot-data", "up-fast-downward", "imageio-ffmpeg",
             "oxigraph", "owlready2", "matplotlib"}
    assert not core & heavy, core & heavy


def test_the_installed_packages_and_their_files_come_from_the_target(installed: Installed) -> None:
    out = installed.python(
        "import json, sys, kb, reasoner.cli, reasoner.run, grounding.session, grounding.view3d, ontology\n"
        "from kb.ontology import PACKAGED_ONTOLOGY\n"
        "from grounding.trace import SCHEMA_PATH\n"
        "from grounding.robots import ROBOT_DIR\n"
        "from grounding.view3d import VENDOR\n"
        "mods = {n: getattr(m, '__file__', None) for n, m in list(sys.modules.items())\n"
        f"        if n.split('.')[0] in {PACKAGES!r}}}\n"
        "print(json.dumps({'modules': mods, 'files': [str(p) for p in (PACKAGED_ONTOLOGY, SCHEMA_PATH, ROBOT_DIR,"
        " VENDOR)]}))")
    assert out.returncode == 0, out.stderr[-3000:]
    data = json.loads(out.stdout)
    target = str(installed.target.resolve())
    assert len(data["modules"]) > 50
    elsewhere = {n: f for n, f in data["modules"].items() if f is None or not str(Path(f).resolve()).startswith(target)}
    assert not elsewhere, elsewhere
    for f in data["files"]:
        assert f.startswith(target) and Path(f).exists(), f


def test_version_query_lint_and_plan_from_a_folder_outside_the_repository(installed: Installed) -> None:
    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    out = installed.pragmata("--version")
    assert (out.returncode, out.stdout) == (0, f"pragmata {version}\n"), out.stderr
    out = installed.pragmata("query", "SELECT ?c WHERE { ?c rdfs:subClassOf+ p:_container } ORDER BY ?c")
    assert out.returncode == 0, out.stderr
    assert "p:_bottle" in out.stdout.split() and "p:small_bottle" in out.stdout.split()
    out = installed.pragmata("lint")  # every packaged ontology file, as installed (the YCB meshes included)
    assert out.returncode == 0, out.stdout + out.stderr
    assert out.stdout.splitlines()[-1].startswith("ok: ")
    out = installed.pragmata("plan", SCENE.name)
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines()[:2] == ["_object.pick small_bottle right_arm table",
                                           "_object.place small_bottle tray right_arm"]


def test_run_grounds_and_executes_a_scene_from_the_installed_wheel(installed: Installed) -> None:
    out = installed.pragmata("run", SCENE.name, "--trace", "trace.json")
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    assert "success: 2 step(s) grounded" in out.stdout
    trace = json.loads((installed.work / "trace.json").read_text())
    assert trace["success"] is True and trace["robot"] == "justin"
    assert trace["execution"]  # executed in the physics scene, with the robot files of the installed package


def test_no_module_finds_its_files_relative_to_its_own_source_file() -> None:
    """Package data is found through :mod:`importlib.resources` (:mod:`kb.resources`), not from ``__file__``."""
    users = [f.relative_to(ROOT).as_posix() for name in PACKAGES for f in (ROOT / name).rglob("*.py")
             if "__file__" in f.read_text(encoding="utf-8")]
    assert not users, users
