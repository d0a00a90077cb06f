"""Outcomes are a function of the inputs and the seed, not of the machine's speed.

The same scene, goal and seed give byte-identical traces (the ``times`` aside)
whether the machine is idle or both cores are kept busy by other processes:
every search is bounded by work (RRT-Connect by collision checks, IK by
restarts, placements by samples), never by the clock. Each compared run is a
fresh ``pragmata run`` process, so nothing a process did before can hide a
difference; grounding only (``--no-execute``), since execution is replay in
the physics and not a search.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any, Iterator

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENES = ("pick_and_place.yaml", "pick_and_place_unreachable.yaml", "serve_ketchup_dispenser.yaml")
BURNERS = 2  # the machine kind has two cores


def start(scene: str, trace: Path) -> subprocess.Popen[str]:
    """Start ``pragmata run SCENE --seed 0 --no-execute --trace FILE`` in a fresh process."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen([sys.executable, "-m", "reasoner.cli", "run", str(ROOT / "scenes" / scene), "--seed", "0",
                             "--no-execute", "--trace", str(trace)], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)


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
    """Both cores kept busy by other processes while the test body runs (killed afterwards)."""
    burners = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(BURNERS)]
    try:
        yield
    finally:
        for p in burners:
            p.kill()
        for p in burners:
            p.wait()


def test_same_trace_idle_and_under_load(tmp_path: Path, request: pytest.FixtureRequest) -> None:
    idle = {}
    for s in SCENES:  # one at a time: as idle as the machine is
        idle.update(traces({s: (start(s, tmp_path / f"idle_{s}.json"), tmp_path / f"idle_{s}.json")}))
    request.getfixturevalue("busy_cores")  # from here on both cores are busy ...
    loaded = traces({s: (start(s, tmp_path / f"loaded_{s}.json"), tmp_path / f"loaded_{s}.json")
                     for s in SCENES})  # ... and the three runs compete with the burners and each other
    for s in SCENES:
        assert idle[s]["success"], f"{s}: {idle[s]['message']}"
        assert idle[s]["counts"]["motion_checks"] > 0  # motion plans ran and their work was counted
        assert timeless(loaded[s]) == timeless(idle[s]), f"{s}: the trace differs under load"
    unreachable = idle["pick_and_place_unreachable.yaml"]
    assert unreachable["replans"] == 1 and unreachable["plans"][0]["failure"]["fact"].startswith("(unreachable ")
