"""The commands that do not simulate import nothing of the simulator, and print no library warnings.

Each command runs in a fresh process through the same entry point as the
``pragmata`` script; afterwards the process lists the top-level packages it
imported. None of the simulator's may be among them. The processes are forked
from one interpreter that has only imported that entry point (what every fresh
interpreter does first), so each command starts from exactly that state without
paying for a new interpreter; what the import itself prints is checked too.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import owlready2
import pytest

ROOT = Path(__file__).resolve().parent.parent.parent
PNP = str(ROOT / "scenes" / "pick_and_place.yaml")

#: top-level packages of the simulator and motion stack (and what only they pull in)
SIMULATOR = ("sapien", "mplib", "toppra", "matplotlib", "ompl", "trimesh", "coacd", "imageio", "grounding.sim",
             "grounding.engine", "scipy")

#: one interpreter that imports the entry point and then, for each request (a JSON line on stdin naming the
#: arguments and the files to write), forks a process that runs the command with its stdout and stderr in files
#: of its own and lists what it imported; the interpreter answers each request with a line once that process ended
_SERVER = """
import json, os, sys, threading
from reasoner.cli import main
if threading.active_count() != 1:
    sys.exit('the entry point started threads: forking from it is not a fresh interpreter')
sys.stdout.flush(); sys.stderr.flush()
for line in iter(sys.stdin.readline, ''):
    req = json.loads(line)
    pid = os.fork()
    if pid == 0:
        try:
            for fd, name in ((1, 'stdout'), (2, 'stderr')):
                os.dup2(os.open(req[name], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644), fd)
            try:
                code = main(req['args'])
            except SystemExit as e:
                code = e.code
            sys.stdout.flush(); sys.stderr.flush()
            mods = sorted(m for m in sys.modules if m.split('.')[0] in {tops!r} or m in {full!r})
            with open(req['result'], 'w') as f:
                json.dump({{'code': code, 'modules': mods}}, f)
        finally:
            os._exit(0)
    os.waitpid(pid, 0)
    print('done', flush=True)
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


@dataclass(frozen=True)
class Probed:
    """What one command's process did: its exit code, the simulator modules it imported, its stderr."""

    code: int
    modules: list[str]
    stderr: str


class Forker:
    """The forking interpreter of :data:`_SERVER`; :meth:`probe` runs one command in a process of its own."""

    def __init__(self, folder: Path) -> None:
        tops = tuple(sorted({m.split(".")[0] for m in SIMULATOR if "." not in m}))
        full = tuple(sorted(m for m in SIMULATOR if "." in m))
        env = {k: v for k, v in os.environ.items() if k not in ("PRAGMATA_ONTOLOGY_PATH", "PYTHONWARNINGS")}
        env["PYTHONPATH"] = str(ROOT)
        self.folder, self.count = folder, 0
        self.import_stderr = folder / "import.stderr"
        with self.import_stderr.open("w") as err:
            self.proc = subprocess.Popen([sys.executable, "-c", _SERVER.format(tops=tops, full=full)], cwd=ROOT,
                                         env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=err,
                                         text=True)

    def probe(self, args: list[str]) -> Probed:
        self.count += 1
        files = {k: str(self.folder / f"{self.count}.{k}") for k in ("stdout", "stderr", "result")}
        assert self.proc.stdin is not None and self.proc.stdout is not None
        self.proc.stdin.write(json.dumps({"args": args, **files}) + "\n")
        self.proc.stdin.flush()
        assert self.proc.stdout.readline() == "done\n", self.import_stderr.read_text()
        err = Path(files["stderr"]).read_text()
        assert Path(files["result"]).is_file(), err
        data = json.loads(Path(files["result"]).read_text())
        return Probed(data["code"], data["modules"], err)

    def close(self) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.close()
        self.proc.wait()


@pytest.fixture(scope="module")
def forker(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Forker]:
    f = Forker(tmp_path_factory.mktemp("forked"))
    yield f
    f.close()


def _probe(args: list[str], forker: Forker) -> Probed:
    """Run ``pragmata *args`` in a fresh process; the import of the entry point printed no warning."""
    probed = forker.probe(args)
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
    assert probed.code == 0, probed.stderr
    allowed = GEOMETRY.get(args[0], ())
    modules = [m for m in probed.modules if m.split(".")[0] not in allowed]
    assert modules == [], f"pragmata {args[0]} imported {modules}"
    assert "Warning" not in probed.stderr and "warn" not in probed.stderr.lower(), probed.stderr


@needs_java
def test_check_imports_no_simulator(forker: Forker) -> None:
    probed = _probe(["check"], forker)
    assert probed.code == 0, probed.stderr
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
