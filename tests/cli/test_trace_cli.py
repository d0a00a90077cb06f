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
    _, err = run("replay", str(trace), "--animate", str(gif), "--max-frames", "3")  # the scene the trace holds
    assert iio.imread(gif, index=None).shape[0] == 3 and "animation written to" in err
    old = tmp_path / "old.json"  # a trace written before traces held their scene
    old.write_text(json.dumps({k: v for k, v in json.loads(trace.read_text()).items() if k != "scene_file"}))
    _, err = run("replay", str(old), "--animate", str(gif), code=1)
    assert f"error: {old}: cannot film the run: the trace records no scene" in err


def pictures(page: Path) -> list[Any]:
    """The PNG pictures a report page embeds."""
    import base64
    import io
    import re

    return [iio.imread(io.BytesIO(base64.b64decode(b))) for b in
            re.findall(r'src="data:image/png;base64,([^"]+)"', page.read_text())]


def test_report_draws_its_own_pictures(trace: Path, tmp_path: Path) -> None:
    """One self-contained page with every attempt and, from the scene the trace holds, the start, the end,
    the motion sheet and the attempt tree."""
    data = json.loads(trace.read_text())
    rec = data["scene_file"]
    assert rec["path"] == PNP and rec["text"] == Path(PNP).read_text() and rec["bytes"] == len(Path(PNP).read_bytes())
    page = tmp_path / "run.html"
    _, err = run("report", str(trace), "-o", str(page))
    text = page.read_text()
    assert text.count('<li class="attempt"') == sum(len(p["attempts"]) for p in data["plans"])
    assert "http://" not in text and "https://" not in text
    shown = pictures(page)
    assert [p.shape for p in shown[:2]] == [(720, 960, 4)] * 2 and len(shown) == 4  # start, final, sheet, tree
    assert (shown[0] != shown[1]).any()  # the robot and the bottle moved
    assert "picture-note" not in page.read_text() and err == f"report written to {page}\n"


def test_report_without_its_scene_says_why(trace: Path, tmp_path: Path) -> None:
    """No scene to draw from: the attempt tree only, and the page and stderr say why; a wrong scene is refused."""
    from grounding.trace_scene import open_trace_scene
    from kb import load_kb

    data = json.loads(trace.read_text())
    rec = data["scene_file"]
    cases = {"not_recorded": ({k: v for k, v in data.items() if k != "scene_file"},
                              "the trace records no scene (it was written before traces held their scene)"),
             "does_not_load": ({**data, "scene_file": {**rec, "text": rec["text"].replace("class: tray", "class: trayy")}},
                               f"the scene {PNP} (as the trace holds it):15 does not load: object 'tray': unknown "
                               "class 'trayy'"),
             "changed": ({**data, "scene_file": {**rec, "text": None, "sha256": "0" * 64}},
                         f"the scene file {PNP} has changed since the run")}
    kb = load_kb(use_env=False)
    for kind, (doc, why) in cases.items():  # the library says why, as data; the world stays empty
        missing = open_trace_scene(kb, doc)
        assert missing is not None and missing.kind == kind and missing.text.startswith(why), missing
        assert not kb.world.instances()
    assert open_trace_scene(kb, {**data, "scene_file": {**rec, "text": None}}) is None  # the file, as recorded
    src, page = tmp_path / "old.json", tmp_path / "old.html"
    src.write_text(json.dumps(cases["not_recorded"][0]))
    _, err = run("report", str(src), "-o", str(page))
    assert len(pictures(page)) == 1  # the attempt tree
    why = cases["not_recorded"][1]
    assert why in err and f'<p class="picture-note meta">no pictures of the start, the end or the motion: {why}' in \
        page.read_text()
    other = str(ROOT / "scenes" / "kitchen.yaml")
    _, err = run("report", str(trace), "-o", str(tmp_path / "wrong.html"), "--scene", other, code=1)
    assert f"{other} is not the scene this trace was made from" in err and not (tmp_path / "wrong.html").exists()
    _, err = run("view", str(src), "-o", str(tmp_path / "v.html"), code=1)
    assert "cannot draw the 3D view: the trace records no scene" in err and not (tmp_path / "v.html").exists()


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
    _, err = run("view", str(trace), "-o", str(page), "--max-frames", "5")  # the scene the trace holds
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
    del data["scene_file"]  # added within version 2, as a failed attempt's planned motion
    for a in (a for p in data["plans"] for a in p["attempts"]):
        a.pop("motion", None)
    for s in paths:
        del s["trajectory"]
    v1.write_text(json.dumps(data))
    _, err = run("export-bag", str(v1), "-o", str(tmp_path / "old_bag"), code=1)
    assert "a version 1 trace has no timed trajectories" in err and not (tmp_path / "old_bag").exists()


def test_report_without_the_sim_extra_draws_the_tree_and_says_why(trace: Path, tmp_path: Path) -> None:
    """The page needs no simulator; its pictures of the motion do (the robot model): it says which extra."""
    from test_extras_cli import _pragmata_without

    page = tmp_path / "run.html"
    out = _pragmata_without("sapien,mplib,ompl,coacd", "report", str(trace), "-o", str(page), cwd=tmp_path)
    assert out.returncode == 0 and "Traceback" not in out.stderr, out.stderr
    said = "drawing the start, the end and the motion needs sapien, which is part of pragmata's optional 'sim' part"
    assert said in out.stderr and said in page.read_text().replace("&#x27;", "'")
    assert len(pictures(page)) == 1  # the attempt tree
