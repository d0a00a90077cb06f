"""Execution that closes the loop: a seeded slip during transport is seen by the monitor, what was
observed is written into the world, and the run recovers (pick and place, real SAPIEN, seed 0)."""

from __future__ import annotations

from pathlib import Path

import json

from grounding import FaultModel
from grounding.trace import validate
from kb import load_kb, load_scene
from kb.pose import Pose
from reasoner.run import run_task

SCENES = Path(__file__).resolve().parents[2] / "scenes"


def test_fault_draws_are_a_function_of_the_seed_and_bounded() -> None:
    def draws(seed: int) -> list[object]:
        m = FaultModel(0.5, seed, limit=4)
        poses = {"a": Pose((0.0, 0.0, 0.0)), "b": Pose((0.5, 0.0, 0.0))}
        out: list[object] = []
        for _ in range(10):
            out.append(m.slips())
            d = m.displacement(poses, {"a": 0.03, "b": 0.03}, poses, lambda o, p: True)
            out.append(None if d is None else (d.obj, tuple(round(x, 6) for x in d.after.p)))
        return out

    assert draws(0) == draws(0) and draws(0) != draws(1)
    assert sum(1 for x in draws(0) if x not in (False, None)) == 4  # bounded by max_faults
    assert not any(FaultModel(0.0, 3).slips() for _ in range(50))


def test_a_slip_during_transport_is_detected_and_recovered(tmp_path: Path) -> None:
    kb = load_kb(use_env=False)
    load_scene(kb, SCENES / "pick_and_place.yaml")
    res = run_task(kb, "(on small_bottle tray)", seed=0, scene="pick_and_place",
                   settings={"faults": 1.0, "displace_probability": 0.0, "max_faults": 1})
    assert res.success, res.message
    (rec,) = res.recoveries
    (dev,) = rec["deviations"]
    assert (dev["kind"], dev["object"], dev["arm"]) == ("slipped", "small_bottle", "right_arm")
    assert dev["distance"] > 0.1  # it lay on the table, not on the tray where the plan expected it
    assert [f["kind"] for f in rec["faults"]] == ["slipped"] and rec["step"] == 2 and rec["steps_done"] == 1
    assert {"fact": "(bound small_bottle right_arm)", "change": "retracted"} in rec["observed"]
    assert {"fact": "(on small_bottle table)", "change": "asserted"} in rec["observed"]
    assert "1 recovery(ies)" in res.message and len(res.trace.plans) == 2  # replanned from the observed state
    data = res.trace.to_json()
    assert data["execution"]["recoveries"][0]["deviations"][0]["kind"] == "slipped"
    validate(json.loads(json.dumps(data)))  # the trace schema knows recoveries and faults
    paths = [s for s in data["motion"]["segments"] if s["kind"] == "path"]
    assert paths and all(s["measured"]["times"] and s["measured"]["max_error"] < 0.2 for s in paths)  # the last plan
    assert kb.world.holds("on", "small_bottle", "tray") and kb.world.holds("free", "right_arm")
    assert res.execution is not None and res.execution.ok
