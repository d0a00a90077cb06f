"""The attempt tree of a run (the paper's Fig. 5) as a PNG, and clear errors for malformed traces."""

from __future__ import annotations

import copy
import json
import struct
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from grounding.plots import _executed, _layout, parse_trace, plot_attempt_tree
from kb import GroundingError

STEPS = ["_object.pick small_bottle right_arm table", "_object.place small_bottle tray right_arm"]


def attempt(aid: str, step: int, outcome: str, parent: str | None, alternative: str = "",
            reason: str = "") -> dict[str, Any]:
    kind = aid.split("_")[0]
    return {"id": aid, "step": step, "template": f"_object.{kind}", "alternative": alternative, "params": {},
            "outcome": outcome, "reason": reason, "op": "", "parent": parent}


def fig5_trace() -> dict[str, Any]:
    """The paper's Fig. 5: pick_1 → place_1..3 failed; pick_2 failed; pick_3 → place_4..6 failed;
    pick_4 → place_7 failed, place_8 ok."""
    a = [attempt("pick_1", 0, "ok", None, "grasp ring_180")]
    a += [attempt(f"place_{n}", 1, "failed", "pick_1", f"sample {n}", "collides with big_bottle") for n in (1, 2, 3)]
    a += [attempt("pick_2", 0, "failed", None, "grasp top_0", "no IK solution")]
    a += [attempt("pick_3", 0, "ok", None, "grasp ring_90")]
    a += [attempt(f"place_{n}", 1, "failed", "pick_3", f"sample {n}", "collides with tray rim") for n in (4, 5, 6)]
    a += [attempt("pick_4", 0, "ok", None, "grasp ring_270"),
          attempt("place_7", 1, "failed", "pick_4", "sample 7", "collides with big_bottle"),
          attempt("place_8", 1, "ok", "pick_4", "sample 8")]
    return {"scene": "pick_and_place", "goal": "(on small_bottle tray)", "seed": 0, "robot": "justin",
            "success": True, "backtracks": 3, "replans": 0,
            "plans": [{"replan": 0, "steps": STEPS, "result": "success", "attempts": a}]}


def png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


def test_fig5_tree_png(tmp_path: Path) -> None:
    out = plot_attempt_tree(fig5_trace(), tmp_path / "tree.png")
    w, h = png_size(out)
    assert w > 300 and h > w, "two columns, twelve attempts: a tall picture"
    from matplotlib.image import imread

    img = np.asarray(imread(out))[..., :3]
    assert img.std() > 0.05
    # both outcome colours are drawn
    for hex_colour in ("#bfe6b5", "#f6c1ba"):
        rgb = np.array([int(hex_colour[i:i + 2], 16) for i in (1, 3, 5)]) / 255.0
        assert np.count_nonzero(np.abs(img - rgb).max(axis=-1) < 0.02) > 500


def test_fig5_layout_and_executed_path() -> None:
    _, plans = parse_trace(fig5_trace())
    (plan,) = plans
    pos, rows = _layout(plan)
    assert rows == 9  # eight places and the childless pick_2
    assert {a: pos[a][0] for a in ("pick_1", "pick_2", "pick_3", "pick_4")} == dict.fromkeys(
        ("pick_1", "pick_2", "pick_3", "pick_4"), 0.0)
    assert all(pos[f"place_{n}"][0] == 1.0 for n in range(1, 9))
    assert pos["pick_1"][1] == pos["place_2"][1]  # a parent sits level with the middle of its followers
    assert pos["pick_4"][1] == (pos["place_7"][1] + pos["place_8"][1]) / 2
    assert [a.id for a in sorted(plan.attempts, key=lambda a: pos[a.id][1]) if a.step == 0] == [
        "pick_1", "pick_2", "pick_3", "pick_4"]
    assert _executed(plan) == {"pick_4", "place_8"}


def test_replans_make_panels_and_json_file_input(tmp_path: Path) -> None:
    trace = fig5_trace()
    failed = {"replan": 0, "steps": [STEPS[0].replace("right", "left"), STEPS[1].replace("right", "left")],
              "result": "failed",
              "attempts": [attempt("pick_1", 0, "failed", None, "grasp ring_0", "no IK solution")]}
    second = copy.deepcopy(trace["plans"][0])
    second["replan"] = 1
    trace["plans"] = [failed, second, {"replan": 2, "steps": [], "result": "failed", "attempts": []}]
    trace["replans"] = 2
    one = plot_attempt_tree(fig5_trace(), tmp_path / "one.png")
    path = tmp_path / "trace.json"
    path.write_text(json.dumps(trace))
    three = plot_attempt_tree(path, tmp_path / "three.png")
    assert png_size(three)[1] > png_size(one)[1]
    empty = plot_attempt_tree({"plans": []}, tmp_path / "empty.png")
    assert png_size(empty)[0] > 0


def test_deterministic(tmp_path: Path) -> None:
    a = plot_attempt_tree(fig5_trace(), tmp_path / "a.png")
    b = plot_attempt_tree(fig5_trace(), tmp_path / "b.png")
    assert a.read_bytes() == b.read_bytes()


def _broken(change: str) -> dict[str, Any]:
    t = fig5_trace()
    atts = t["plans"][0]["attempts"]
    if change == "missing parent":
        atts.append(attempt("place_9", 1, "failed", "pick_7"))
    elif change == "parent later":
        atts.insert(0, attempt("place_0", 1, "failed", "pick_1"))
    elif change == "duplicate":
        atts.append(attempt("pick_1", 0, "ok", None))
    elif change == "outcome":
        atts[0]["outcome"] = "maybe"
    elif change == "step":
        atts[0]["step"] = 2
    elif change == "same step":
        atts.append(attempt("pick_5", 0, "ok", "pick_4"))
    elif change == "no plans":
        del t["plans"]
    return t


@pytest.mark.parametrize("change, message", [
    ("missing parent", r"trace plans\[0\] \(replan 0\), attempt 'place_9': parent 'pick_7' does not exist"),
    ("parent later", r"attempt 'place_0': parent 'pick_1' does not exist \(it comes later"),
    ("duplicate", r"attempt id 'pick_1' appears twice"),
    ("outcome", r"attempt 'pick_1': outcome 'maybe' must be one of ok, failed"),
    ("step", r"attempt 'pick_1': step 2 is not an index into the plan's 2 steps"),
    ("same step", r"attempt 'pick_5' \(step 0\): parent 'pick_4' is at step 0"),
    ("no plans", r"trace has no 'plans' list"),
])
def test_bad_trace_is_named(tmp_path: Path, change: str, message: str) -> None:
    with pytest.raises(GroundingError, match=message):
        plot_attempt_tree(_broken(change), tmp_path / "bad.png")
    assert not (tmp_path / "bad.png").exists()


def test_unreadable_trace_file(tmp_path: Path) -> None:
    bad = tmp_path / "trace.json"
    bad.write_text("{not json")
    with pytest.raises(GroundingError, match="trace.json: cannot read a trace"):
        plot_attempt_tree(bad, tmp_path / "x.png")
