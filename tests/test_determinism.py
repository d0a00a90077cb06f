"""Outcomes are a function of the inputs and the seed, not of the machine's speed.

The same scene, goal and seed give byte-identical traces (the ``times`` aside)
whether the machine is idle or both cores are kept busy by other processes:
every search is bounded by work (RRT-Connect by collision checks, IK by
restarts, placements by samples), never by the clock. The idle runs are
``pragmata run`` in this process, one after another; the loaded ones are fresh
``pragmata run`` processes, all at once, beside two busy processes. So no state
is shared between two compared runs (whatever this process did before cannot
hide a difference: it would show as one). Grounding only (``--no-execute``),
since execution is replay in the physics and not a search.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any, Iterator

import pytest

from reasoner.cli import main

ROOT = Path(__file__).resolve().parents[1]
SCENES = ("pick_and_place.yaml", "pick_and_place_unreachable.yaml", "serve_ketchup_dispenser.yaml")
BURNERS = 2  # the machine kind has two cores
#: loop turns of each busy process: about the work of one of the loaded runs, so that they are busy while the
#: runs are (it scales with the machine like the runs do); a bound on the burners, never a verdict
BURN = 10 ** 8


def args(scene: str, trace: Path) -> list[str]:
    """The arguments of ``pragmata run SCENE --seed 0 --no-execute --trace FILE``."""
    return ["run", str(ROOT / "scenes" / scene), "--seed", "0", "--no-execute", "--trace", str(trace)]


def start(scene: str, trace: Path) -> subprocess.Popen[str]:
    """Start ``pragmata run`` of ``scene`` (:func:`args`) in a fresh process."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen([sys.executable, "-m", "reasoner.cli", *args(scene, trace)], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def traces(runs: dict[str, tuple[subprocess.Popen[str], Path]]) -> dict[str, dict[str, Any]]:
    """Wait for the runs; their traces by scene."""
    errors = {scene: proc.communicate()[1] for scene, (proc, _) in runs.items()}  # all finish first
    for scene, (proc, _) in runs.items():
        assert proc.returncode == 0, f"{scene}: {errors[scene][-2000:]}"
    return {scene: json.loads(trace.read_text(encoding="utf-8")) for scene, (_, trace) in runs.items()}


def timeless(trace: dict[str, Any]) -> bytes:
    """The trace without its timing fields, as bytes."""
    return json.dumps({k: v for k, v in trace.items() if k != "times"}, sort_keys=True).encode()


@pytest.fixture()
def busy_cores() -> Iterator[None]:
    """Both cores kept busy by other processes (a bounded count of loop turns each) while the test body runs;
    killed afterwards if they are still busy."""
    burners = [subprocess.Popen([sys.executable, "-c", f"for _ in range({BURN}): pass"]) for _ in range(BURNERS)]
    try:
        yield
    finally:
        for p in burners:
            p.kill()
        for p in burners:
            p.wait()


def test_same_trace_idle_and_under_load(tmp_path: Path, request: pytest.FixtureRequest,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    idle = {}
    for s in SCENES:  # one at a time: as idle as the machine is
        assert main(args(s, tmp_path / f"idle_{s}.json")) == 0, capsys.readouterr().err[-2000:]
        idle[s] = json.loads((tmp_path / f"idle_{s}.json").read_text(encoding="utf-8"))
    request.getfixturevalue("busy_cores")  # from here on both cores are busy ...
    loaded = traces({s: (start(s, tmp_path / f"loaded_{s}.json"), tmp_path / f"loaded_{s}.json")
                     for s in SCENES})  # ... and the three runs compete with the burners and each other
    for s in SCENES:
        assert idle[s]["success"], f"{s}: {idle[s]['message']}"
        assert idle[s]["counts"]["motion_checks"] > 0  # motion plans ran and their work was counted
        assert timeless(loaded[s]) == timeless(idle[s]), f"{s}: the trace differs under load"
    unreachable = idle["pick_and_place_unreachable.yaml"]
    assert unreachable["replans"] == 1 and unreachable["plans"][0]["failure"]["fact"].startswith("(unreachable ")
