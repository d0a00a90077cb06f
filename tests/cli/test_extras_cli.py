"""A command whose optional part (a pip extra) is not installed says which extra to install, before any work.

Each case runs ``pragmata`` in a subprocess in which the extra's modules are
hidden from the import system (every finder on ``sys.meta_path`` is wrapped
so that it does not find them): imports fail with
:class:`ModuleNotFoundError` and :func:`importlib.util.find_spec` answers
``None``, exactly as when the distribution is not installed.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent.parent
SCENE = ROOT / "scenes" / "pick_and_place.yaml"

HIDE = """
import sys

HIDDEN = set(sys.argv[1].split(","))


class Without:
    def __init__(self, finder):
        self.finder = finder

    def __getattr__(self, name):  # find_distributions, invalidate_caches, ...
        return getattr(self.finder, name)

    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in HIDDEN:
            return None
        return self.finder.find_spec(name, path, target)


sys.meta_path[:] = [Without(f) for f in sys.meta_path]
from reasoner.cli import main

sys.exit(main(sys.argv[2:]))
"""


def _pragmata_without(hidden: str, *args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PRAGMATA_ONTOLOGY_PATH", "PRAGMATA_KB")}
    env.update(PYTHONPATH=str(ROOT), PRAGMATA_QUIET="1")
    return subprocess.run([sys.executable, "-c", HIDE, hidden, *args], capture_output=True, text=True, cwd=cwd,
                          env=env)


@pytest.mark.parametrize(("hidden", "args", "extra", "module"), [
    ("sapien,mplib,ompl,coacd", ("run", str(SCENE)), "sim", None),
    ("imageio,imageio_ffmpeg,matplotlib", ("run", str(SCENE), "--animate", "film.gif"), "films", "imageio"),
    ("owlready2", ("check",), "owl", "owlready2"),
])
def test_a_command_missing_an_extra_names_it_and_exits_1(hidden: str, args: tuple[str, ...], extra: str,
                                                        module: str | None, tmp_path: Path) -> None:
    out = _pragmata_without(hidden, *args, cwd=tmp_path)
    assert out.returncode == 1, out.stdout + out.stderr
    assert "Traceback" not in out.stderr
    (line,) = out.stderr.splitlines()  # refused before any work: no progress, no other output
    assert line.startswith("error: this command needs ") or line.startswith(f"error: --animate film.gif needs ")
    assert line.endswith(f"part of pragmata's optional '{extra}' part and is not installed: "
                         f"pip install 'pragmata[{extra}]'"), line
    if module is not None:
        assert f" needs {module}, " in line
    assert not (tmp_path / "film.gif").exists()


def test_the_fast_downward_planner_missing_names_the_fd_extra(tmp_path: Path) -> None:
    out = _pragmata_without("up_fast_downward", "plan", str(SCENE), "--planner", "fd", cwd=tmp_path)
    assert out.returncode == 1, out.stdout + out.stderr
    assert out.stderr.strip().endswith("fd: Fast Downward (up-fast-downward) is not installed "
                                       "(install it with: pip install 'pragmata[fd]')"), out.stderr
    ok = _pragmata_without("up_fast_downward", "plan", str(SCENE), cwd=tmp_path)  # pyperplan is in the core
    assert ok.returncode == 0, ok.stderr
    assert "_object.place small_bottle tray right_arm" in ok.stdout
