"""A command whose optional part (a pip extra) is not installed says which extra to install, before any work.

Each case runs ``pragmata`` in a process in which the extra's modules are
hidden from the import system (every finder on ``sys.meta_path`` is wrapped
so that it does not find them): imports fail with
:class:`ModuleNotFoundError` and :func:`importlib.util.find_spec` answers
``None``, exactly as when the distribution is not installed. The cases' processes
are forked from one interpreter that has imported the entry point (which imports
none of the hidden modules: the forked process checks that before it hides them),
so each starts as a fresh ``pragmata`` would without paying for a new interpreter;
:func:`_pragmata_without` runs a new interpreter, for the tests elsewhere.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Callable, Iterator

import pytest

ROOT = Path(__file__).resolve().parent.parent.parent
SCENE = ROOT / "scenes" / "pick_and_place.yaml"

#: the finder wrapper, and what a new interpreter runs with it (the hidden names, then pragmata's arguments)
WITHOUT = """
import sys


class Without:
    def __init__(self, finder, hidden):
        self.finder, self.hidden = finder, hidden

    def __getattr__(self, name):  # find_distributions, invalidate_caches, ...
        return getattr(self.finder, name)

    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in self.hidden:
            return None
        return self.finder.find_spec(name, path, target)
"""
HIDE = WITHOUT + """
sys.meta_path[:] = [Without(f, set(sys.argv[1].split(","))) for f in sys.meta_path]
from reasoner.cli import main

sys.exit(main(sys.argv[2:]))
"""
#: one interpreter that imports the entry point, then forks a process for each request (a JSON line: hidden
#: names, arguments, folder, output files) that hides the names and runs pragmata; it answers with the exit code
SERVER = WITHOUT + """
import json, os, threading
from reasoner.cli import main
if threading.active_count() != 1:
    sys.exit('the entry point started threads: forking from it is not a fresh interpreter')
sys.stdout.flush(); sys.stderr.flush()
for line in iter(sys.stdin.readline, ''):
    req = json.loads(line)
    pid = os.fork()
    if pid == 0:
        code = 99
        try:
            os.chdir(req['cwd'])
            for fd, name in ((1, 'stdout'), (2, 'stderr')):
                os.dup2(os.open(req[name], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644), fd)
            hidden = set(req['hidden'])
            early = sorted(m for m in sys.modules if m.split('.')[0] in hidden)
            if early:
                print(f'imported before they were hidden: {early}', file=sys.stderr)
            else:
                sys.meta_path[:] = [Without(f, hidden) for f in sys.meta_path]
                try:
                    code = main(req['args'])
                except SystemExit as e:
                    code = e.code if isinstance(e.code, int) else 1
        finally:
            sys.stdout.flush(); sys.stderr.flush()
            os._exit(code)
    print(os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]), flush=True)
"""


def _env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PRAGMATA_ONTOLOGY_PATH", "PRAGMATA_KB")}
    env.update(PYTHONPATH=str(ROOT), PRAGMATA_QUIET="1")
    return env


def _pragmata_without(hidden: str, *args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """``pragmata *args`` in a new interpreter in ``cwd`` with the comma-separated ``hidden`` modules hidden."""
    return subprocess.run([sys.executable, "-c", HIDE, hidden, *args], capture_output=True, text=True, cwd=cwd,
                          env=_env())


Without = Callable[..., "subprocess.CompletedProcess[str]"]


@pytest.fixture(scope="module")
def without(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Without]:
    """``without(hidden, *args, cwd=folder)``: as :func:`_pragmata_without`, in a process forked from
    :data:`SERVER`."""
    folder = tmp_path_factory.mktemp("without")
    with (folder / "import.stderr").open("w") as err:
        server = subprocess.Popen([sys.executable, "-c", SERVER], cwd=ROOT, env=_env(), stdin=subprocess.PIPE,
                                  stdout=subprocess.PIPE, stderr=err, text=True)
    count = 0
    assert server.stdin is not None and server.stdout is not None
    ask, answers = server.stdin, server.stdout

    def run(hidden: str, *args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
        nonlocal count
        count += 1
        files = {k: str(folder / f"{count}.{k}") for k in ("stdout", "stderr")}
        req = {"hidden": hidden.split(","), "args": list(args), "cwd": str(cwd), **files}
        ask.write(json.dumps(req) + "\n")
        ask.flush()
        answer = answers.readline()
        assert answer.strip().lstrip("-").isdigit(), (folder / "import.stderr").read_text()
        return subprocess.CompletedProcess(list(args), int(answer), Path(files["stdout"]).read_text(),
                                           Path(files["stderr"]).read_text())

    yield run
    ask.close()
    server.wait()
    assert (folder / "import.stderr").read_text() == ""  # the import printed nothing


@pytest.mark.parametrize(("hidden", "args", "extra", "module"), [
    ("sapien,mplib,ompl,coacd", ("run", str(SCENE)), "sim", None),
    ("imageio,imageio_ffmpeg,matplotlib", ("run", str(SCENE), "--animate", "film.gif"), "films", "imageio"),
    ("owlready2", ("check",), "owl", "owlready2"),
])
def test_a_command_missing_an_extra_names_it_and_exits_1(hidden: str, args: tuple[str, ...], extra: str,
                                                        module: str | None, tmp_path: Path,
                                                        without: Without) -> None:
    out = without(hidden, *args, cwd=tmp_path)
    assert out.returncode == 1, out.stdout + out.stderr
    assert "Traceback" not in out.stderr
    (line,) = out.stderr.splitlines()  # refused before any work: no progress, no other output
    assert line.startswith("error: this command needs ") or line.startswith(f"error: --animate film.gif needs ")
    assert line.endswith(f"part of pragmata's optional '{extra}' part and is not installed: "
                         f"pip install 'pragmata[{extra}]'"), line
    if module is not None:
        assert f" needs {module}, " in line
    assert not (tmp_path / "film.gif").exists()


def test_the_fast_downward_planner_missing_names_the_fd_extra(tmp_path: Path, without: Without) -> None:
    out = without("up_fast_downward", "plan", str(SCENE), "--planner", "fd", cwd=tmp_path)
    assert out.returncode == 1, out.stdout + out.stderr
    assert out.stderr.strip().endswith("fd: Fast Downward (up-fast-downward) is not installed "
                                       "(install it with: pip install 'pragmata[fd]')"), out.stderr
    ok = without("up_fast_downward", "plan", str(SCENE), cwd=tmp_path)  # pyperplan is in the core
    assert ok.returncode == 0, ok.stderr
    assert "_object.place small_bottle tray right_arm" in ok.stdout
