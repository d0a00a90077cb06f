"""A command whose optional part (a pip extra) is not installed says which extra to install, before any work.

Each case runs ``pragmata`` in a process in which the extra's modules are
hidden from the import system (every finder on ``sys.meta_path`` is wrapped
so that it does not find them): imports fail with
:class:`ModuleNotFoundError` and :func:`importlib.util.find_spec` answers
``None``, exactly as when the distribution is not installed. The cases' processes
are forked from one interpreter that has imported the entry point (:mod:`forked`;
it imports none of the hidden modules, which the forked process checks before it
hides them), so each starts as a new ``pragmata`` would; :func:`_pragmata_without`
runs a new interpreter, for the test elsewhere.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Callable, Iterator

import pytest
from forked import WITHOUT, Forked, Forker

ROOT = Path(__file__).resolve().parent.parent.parent
SCENE = ROOT / "scenes" / "pick_and_place.yaml"

#: what a new interpreter runs: the finder wrapper over every finder, then pragmata (the hidden names, then
#: pragmata's arguments)
HIDE = WITHOUT + """
sys.meta_path[:] = [Without(f, set(sys.argv[1].split(","))) for f in sys.meta_path]
from reasoner.cli import main

sys.exit(main(sys.argv[2:]))
"""


def _env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PRAGMATA_ONTOLOGY_PATH", "PRAGMATA_KB")}
    env.update(PYTHONPATH=str(ROOT), PRAGMATA_QUIET="1")
    return env


def _pragmata_without(hidden: str, *args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """``pragmata *args`` in a new interpreter in ``cwd`` with the comma-separated ``hidden`` modules hidden."""
    return subprocess.run([sys.executable, "-c", HIDE, hidden, *args], capture_output=True, text=True, cwd=cwd,
                          env=_env())


Hiding = Callable[..., Forked]


@pytest.fixture(scope="module")
def without(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Hiding]:
    """``without(hidden, *args, cwd=folder)``: as :func:`_pragmata_without`, in a process forked from one
    interpreter that imported the entry point (:mod:`forked`)."""
    forker = Forker(tmp_path_factory.mktemp("without"), _env())

    def run(hidden: str, *args: str, cwd: Path) -> Forked:
        return forker.run(*args, cwd=cwd, hidden=tuple(hidden.split(",")))

    yield run
    forker.close()
    assert forker.import_stderr.read_text() == ""  # the import printed nothing


@pytest.mark.parametrize(("hidden", "args", "extra", "module"), [
    ("sapien,mplib,ompl,coacd", ("run", str(SCENE)), "sim", None),
    ("imageio,imageio_ffmpeg,matplotlib", ("run", str(SCENE), "--animate", "film.gif"), "films", "imageio"),
    ("owlready2", ("check",), "owl", "owlready2"),
])
def test_a_command_missing_an_extra_names_it_and_exits_1(hidden: str, args: tuple[str, ...], extra: str,
                                                        module: str | None, tmp_path: Path,
                                                        without: Hiding) -> None:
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


def test_the_fast_downward_planner_missing_names_the_fd_extra(tmp_path: Path, without: Hiding) -> None:
    out = without("up_fast_downward", "plan", str(SCENE), "--planner", "fd", cwd=tmp_path)
    assert out.returncode == 1, out.stdout + out.stderr
    assert out.stderr.strip().endswith("fd: Fast Downward (up-fast-downward) is not installed "
                                       "(install it with: pip install 'pragmata[fd]')"), out.stderr
    ok = without("up_fast_downward", "plan", str(SCENE), cwd=tmp_path)  # pyperplan is in the core
    assert ok.returncode == 0, ok.stderr
    assert "_object.place small_bottle tray right_arm" in ok.stdout
