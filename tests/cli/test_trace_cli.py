"""``pragmata replay`` and ``pragmata report`` over a trace written by ``pragmata run --trace``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import imageio.v3 as iio
import pytest
import yaml
from cli_run import run

from grounding.trace import validate

ROOT = Path(__file__).resolve().parent.parent.parent
PNP = str(ROOT / "scenes" / "pick_and_place.yaml")


@pytest.fixture
def trace(pnp_run: tuple[str, str, Path, Path]) -> Path:
    """The trace of ``pragmata run --trace`` on PNP, seed 0 (shared: tests only read it)."""
    return pnp_run[2]


def test_the_written_trace_validates(trace: Path) -> None:
    data = json.loads(trace.read_text())
    validate(data)
    assert data["motion"]["segments"] and data["motion"]["robot"] == "justin"


def test_replay_ends_where_the_run_did(trace: Path) -> None:
    out, _ = run("replay", str(trace))
    assert out.startswith("replayed ") and "small_bottle" in out
    rows = [line.split() for line in out.splitlines()[3:]]
    assert rows and all(r[-1] == "0.000" for r in rows)


def test_replay_of_a_tampered_trace_fails(trace: Path, tmp_path: Path) -> None:
    data = json.loads(trace.read_text())
    data["motion"]["final"]["objects"]["small_bottle"]["p"][0] += 0.05
    bad = tmp_path / "tampered.json"
    bad.write_text(json.dumps(data))
    _, err = run("replay", str(bad), code=1)
    assert "error: the replay does not end where the run did: small_bottle" in err


def test_replay_animates_with_the_scene(trace: Path, tmp_path: Path) -> None:
    gif = tmp_path / "run.gif"
    _, err = run("replay", str(trace), "--animate", str(gif), "--scene", PNP, "--max-frames", "3")
    assert iio.imread(gif, index=None).shape[0] == 3 and "animation written to" in err
    _, err = run("replay", str(trace), "--animate", str(gif), code=2)
    assert "--animate needs --scene" in err


def test_report_writes_one_page(trace: Path, tmp_path: Path) -> None:
    page = tmp_path / "run.html"
    _, err = run("report", str(trace), "-o", str(page))
    text = page.read_text()
    data = json.loads(trace.read_text())
    assert text.count('<li class="attempt"') == sum(len(p["attempts"]) for p in data["plans"])
    assert "http://" not in text and "https://" not in text and "report written to" in err


def test_report_draws_its_own_pictures(trace: Path, tmp_path: Path) -> None:
    """Alone, the report has the attempt tree; with the scene also the start, the end and the motion sheet."""
    import base64
    import io
    import re

    def pictures(page: Path) -> list[tuple[int, int, int]]:
        shapes = []
        for b64 in re.findall(r'src="data:image/png;base64,([^"]+)"', page.read_text()):
            shapes.append(iio.imread(io.BytesIO(base64.b64decode(b64))).shape)
        return shapes

    alone, full = tmp_path / "alone.html", tmp_path / "full.html"
    _, err = run("report", str(trace), "-o", str(alone))
    assert len(pictures(alone)) == 1 and "--scene SCENE adds" in err  # the attempt tree
    _, err = run("report", str(trace), "-o", str(full), "--scene", PNP)
    shapes = pictures(full)
    assert len(shapes) == 4 and shapes[0] == shapes[1] == (720, 960, 4)  # start, final, motion sheet, tree
    assert "--scene SCENE adds" not in err
    start, final = [iio.imread(io.BytesIO(base64.b64decode(b))) for b in
                    re.findall(r'src="data:image/png;base64,([^"]+)"', full.read_text())[:2]]
    assert (start != final).any()  # the robot and the bottle moved


def test_bad_traces_and_options_are_errors(tmp_path: Path) -> None:
    bad = tmp_path / "t.json"
    bad.write_text('{"format": "pragmata-trace", "version": 1}')
    for cmd in ("replay", "report"):
        _, err = run(cmd, str(bad), code=1)
        assert f"{bad}: not a valid pragmata trace v1 at (top level)" in err
    _, err = run("replay", str(tmp_path / "missing.json"), code=1)
    assert f"{tmp_path / 'missing.json'}: no such trace file" in err
    _, err = run("run", PNP, "--animate", str(tmp_path / "run.avi"), code=2)
    assert "must end in .gif or .mp4" in err


def test_view_writes_a_3d_page(trace: Path, tmp_path: Path) -> None:
    page = tmp_path / "run3d.html"
    _, err = run("view", str(trace), "--scene", PNP, "-o", str(page), "--max-frames", "5")
    text = page.read_text()
    assert '<script type="importmap">' in text and "pragmataViewer" in text and "3D view written to" in err
    assert "http://" not in text.replace("http://www.w3.org", "")


# --- tampered traces (the table in tests/fixtures/kb/inputs/cases.yaml) -------------------------------------

CASES = yaml.safe_load((ROOT / "tests" / "fixtures" / "kb" / "inputs" / "cases.yaml").read_text(encoding="utf-8"))


def _names(data: dict[str, Any]) -> dict[str, str]:
    motion = data["motion"]
    path = next(i for i, s in enumerate(motion["segments"]) if s["kind"] == "path")
    arm = motion["segments"][path]["arms"][0]
    joints = motion["arms"][arm]["joints"]
    return {"path": str(path), "arm": arm, "joint": joints[0], "joints": ", ".join(joints)}


def _fill(text: str, names: dict[str, str]) -> str:
    for k, v in names.items():
        text = text.replace("{" + k + "}", v)
    return text


def tamper(trace: Path, case: dict[str, Any], out: Path) -> dict[str, str]:
    """Write the case's tampered copy of ``trace`` to ``out``; the names its pointer and error use."""
    data = json.loads(trace.read_text())
    names = _names(data)
    if case.get("write") == "binary":
        out.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe")
        return names
    if case.get("write") == "deep":
        out.write_text("[" * 200_000 + "]" * 200_000)
        return names
    *parents, last = [p for p in _fill(case["pointer"], names).split("/") if p]
    node: Any = data
    for p in parents:
        node = node[int(p)] if isinstance(node, list) else node[p]
    key: Any = int(last) if isinstance(node, list) else last
    if "keep" in case:
        node[key] = node[key][: case["keep"]]
    elif "add" in case:
        node[key] += case["add"]
    else:
        value = case["value"]
        node[key] = _fill(value, names) * case.get("repeat", 1) if isinstance(value, str) else value
    out.write_text(json.dumps(data))  # json writes NaN and Infinity as Python reads them
    return names


def _trace_cases() -> list[Any]:
    return [pytest.param(c, id=c["id"]) for c in CASES["traces"]]


@pytest.mark.parametrize("case", _trace_cases())
def test_a_tampered_trace_is_refused_by_the_library(case: dict[str, Any], trace: Path, tmp_path: Path) -> None:
    from grounding.replay import final_robot_mismatch, replay
    from grounding.trace import read_trace
    from kb import GroundingError

    bad = tmp_path / "tampered.json"
    names = tamper(trace, case, bad)
    error = _fill(case["error"], names)
    if case["stage"] == "read":
        with pytest.raises(GroundingError) as err:
            read_trace(bad)
        assert str(err.value) == f"{bad}: {error}"
        return
    data = read_trace(bad)
    if case["stage"] == "replay":
        with pytest.raises(GroundingError) as err:
            replay(data)
        assert str(err.value) == error
    else:
        assert f"motion/final/robot: {', '.join(final_robot_mismatch(data, replay(data)))}" in error


@pytest.mark.parametrize("case", _trace_cases())
def test_a_tampered_trace_exits_1_with_a_clear_error(case: dict[str, Any], trace: Path, tmp_path: Path) -> None:
    bad = tmp_path / "tampered.json"
    names = tamper(trace, case, bad)
    error = _fill(case["error"], names)
    expected = f"error: {error}\n" if case["stage"] == "final" else f"error: {bad}: {error}\n"
    _, err = run("replay", str(bad), code=1)
    assert err == expected
    if case["stage"] == "replay":  # view replays the motion too
        _, err = run("view", str(bad), "--scene", PNP, "-o", str(tmp_path / "run3d.html"), code=1)
        assert err == expected and not (tmp_path / "run3d.html").exists()
    if case["stage"] == "read":  # every reader of traces refuses it the same way
        _, err = run("report", str(bad), "-o", str(tmp_path / "run.html"), code=1)
        assert err == expected and not (tmp_path / "run.html").exists()
        _, err = run("why", str(bad), "--attempt", "pick_1", code=1)
        assert err == expected
        _, err = run("view", str(bad), "--scene", PNP, "-o", str(tmp_path / "run3d.html"), code=1)
        assert err == expected and not (tmp_path / "run3d.html").exists()


def test_export_bag_writes_a_ros2_bag_once(trace: Path, tmp_path: Path) -> None:
    from rosbags.rosbag2 import Reader

    data = json.loads(trace.read_text())
    paths = [s for s in data["motion"]["segments"] if s["kind"] == "path"]
    bag = tmp_path / "run_bag"
    _, err = run("export-bag", str(trace), "-o", str(bag))
    assert f"{len(paths)} /joint_trajectory" in err and "(commanded joint states" in err  # not executed
    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts["/joint_trajectory"] == len(paths)
    assert counts["/joint_states"] == 1 + sum(s["kind"] == "hand" for s in data["motion"]["segments"]) + sum(
        len(s["trajectory"]["times"]) for s in paths)
    _, err = run("export-bag", str(trace), "-o", str(bag), code=1)
    assert "exists already" in err
    v1 = tmp_path / "v1.json"
    data["version"] = 1
    for s in paths:
        del s["trajectory"]
    v1.write_text(json.dumps(data))
    _, err = run("export-bag", str(v1), "-o", str(tmp_path / "old_bag"), code=1)
    assert "a version 1 trace has no timed trajectories" in err and not (tmp_path / "old_bag").exists()
