"""A run's film and its HTML page: deterministic animation, and the report loaded in a real headless Chromium."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Iterator

import imageio.v3 as iio
import numpy as np
import pytest
from browser import Browser

from grounding.animate import animate
from grounding.report import write_report
from kb import GroundingError, KnowledgeBase, load_kb, load_scene
from reasoner.run import run_task

ROOT = Path(__file__).resolve().parents[2]
PNP = ROOT / "scenes" / "pick_and_place.yaml"


@pytest.fixture(scope="module")
def pnp(tmp_path_factory: pytest.TempPathFactory) -> tuple[KnowledgeBase, dict[str, Any], Path]:
    """The pick-and-place run (grounded, not executed: the motion is the same), its trace and the trace file.

    Without filter-first a failed attempt is found out after its earlier motions were planned, so the trace
    holds the motion one of them planned (the same attempts and the same executed motion otherwise)."""
    kb = load_kb(use_env=False)
    sc = load_scene(kb, PNP)
    res = run_task(kb, sc.goal or "", seed=0, scene=sc.name, settings={"execute": False, "filter_first": False})
    assert res.success, res.message
    data = json.loads(json.dumps(res.trace.to_json()))
    path = tmp_path_factory.mktemp("trace") / "trace.json"
    path.write_text(json.dumps(data))
    return kb, data, path


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    """One headless Chromium for the page tests of this module (each opens its own page)."""
    with Browser() as b:
        yield b


def test_animation_is_deterministic_and_moves(pnp: tuple[KnowledgeBase, dict[str, Any], Path],
                                              tmp_path: Path) -> None:
    kb, data, _ = pnp
    a = animate(kb, data, tmp_path / "a.gif", max_frames=4, size=(96, 72))
    b = animate(kb, data, tmp_path / "b.gif", max_frames=4, size=(96, 72))
    assert a.read_bytes() == b.read_bytes()
    frames = iio.imread(a, index=None)
    assert frames.shape[0] == 4 and frames.shape[1:3] == (72, 96)
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).max() > 50  # the robot moved


def test_same_seed_same_motion_same_film(pnp: tuple[KnowledgeBase, dict[str, Any], Path], tmp_path: Path) -> None:
    """A second run with the same seed records the same motion, so its film has the same bytes."""
    kb, data, _ = pnp
    again = load_kb(use_env=False)
    sc = load_scene(again, PNP)
    res = run_task(again, sc.goal or "", seed=0, scene=sc.name, settings={"execute": False, "filter_first": False})
    other = json.loads(json.dumps(res.trace.to_json()))
    assert other["motion"] == data["motion"]
    a = animate(kb, data, tmp_path / "a.gif", max_frames=3, size=(64, 48))
    b = animate(again, other, tmp_path / "b.gif", max_frames=3, size=(64, 48))
    assert a.read_bytes() == b.read_bytes()


def test_animation_mp4_and_bad_suffix(pnp: tuple[KnowledgeBase, dict[str, Any], Path], tmp_path: Path) -> None:
    kb, data, _ = pnp
    out = animate(kb, data, tmp_path / "run.mp4", max_frames=3, size=(96, 72))
    assert out.read_bytes()[4:8] == b"ftyp"
    with pytest.raises(GroundingError, match="suffix must be one of .gif, .mp4"):
        animate(kb, data, tmp_path / "run.avi")


def test_report_loads_in_chromium_and_shows_the_tree(pnp: tuple[KnowledgeBase, dict[str, Any], Path],
                                                     tmp_path: Path, browser: Browser) -> None:
    kb, data, trace = pnp
    film = animate(kb, data, tmp_path / "run.gif", max_frames=3, size=(96, 72))
    page = write_report(trace, tmp_path / "run.html", animation=film, images=[film])
    attempts = [a for p in data["plans"] for a in p["attempts"]]
    failed = [a for a in attempts if a["outcome"] == "failed"]
    browser.open(page)
    assert browser.errors == []
    assert browser.evaluate("document.querySelectorAll('li.attempt').length") == len(attempts)
    assert browser.evaluate("document.querySelectorAll('li.attempt[data-outcome=failed]').length") == len(failed)
    executed = browser.evaluate("[...document.querySelectorAll('li.attempt[data-executed]')]"
                                ".map(e => e.dataset.id)")
    assert executed == [x["attempt"] for x in data["learned"]]
    assert browser.evaluate("document.getElementById('count').textContent") == \
        f"{len(attempts)} attempts, {len(failed)} failed"  # the page's script ran
    first = failed[0]
    sel = f"li.attempt[data-id={first['id']}]>details"
    assert browser.evaluate(f"document.querySelector('{sel}').open") is False
    browser.evaluate(f"document.querySelector('{sel}>summary').click()")
    assert browser.evaluate(f"document.querySelector('{sel}').open") is True
    assert browser.evaluate(f"document.querySelector('{sel} .why p').textContent") == first["reason"]["text"]
    assert first["reason"]["text"] in browser.evaluate(f"document.querySelector('{sel}>summary').title")
    # the tree: every attempt's node sits under its parent's node
    for a in attempts:
        parent = browser.evaluate(f"(n => n && n.dataset.id)(document.querySelector('li.attempt[data-id={a['id']}]')"
                                  ".parentElement.closest('li.attempt'))")
        assert parent == a["parent"]
    sources = browser.evaluate("[...document.querySelectorAll('[src],link[href]')].map(e => e.src || e.href)")
    assert len(sources) == 2 and all(s.startswith("data:") for s in sources)  # nothing from the network
    assert browser.errors == []


def test_the_browser_harness_sees_errors(tmp_path: Path, browser: Browser) -> None:
    bad = tmp_path / "bad.html"
    bad.write_text("<!DOCTYPE html><html><body><script>console.error('oops'); throw new Error('boom');</script>"
                   "</body></html>")
    browser.open(bad)
    assert any("oops" in e for e in browser.errors) and any("boom" in e for e in browser.errors)


def test_report_rejects_a_trace_that_is_not_one(tmp_path: Path) -> None:
    bad = tmp_path / "t.json"
    bad.write_text('{"format": "pragmata-trace", "version": 3}')  # a version not known: checked as the newest
    with pytest.raises(GroundingError, match="t.json: not a valid pragmata trace v2 at"):
        write_report(bad, tmp_path / "r.html")
    bad.write_text("{\n  nope")
    with pytest.raises(GroundingError, match=r"t.json:2:3: not JSON"):
        write_report(bad, tmp_path / "r.html")
    assert not (tmp_path / "r.html").exists()


def test_3d_view_plays_the_motion_and_the_failed_attempts_in_chromium(
        pnp: tuple[KnowledgeBase, dict[str, Any], Path], tmp_path: Path, browser: Browser) -> None:
    """The executed motion plays; chosen from the attempt list, a failed attempt's reason is shown and what it
    planned before it failed is played."""
    from grounding.replay import frames_at, replay
    from grounding.view3d import ATTEMPT_FRAMES, scene_data, write_view

    kb, data, _ = pnp
    page = write_view(kb, data, tmp_path / "run3d.html", max_frames=20)
    scene = scene_data(kb, data, max_frames=20)
    final = data["motion"]["final"]["objects"]["small_bottle"]["p"]
    start = data["motion"]["start"]["objects"]["small_bottle"]["p"]
    failed = [a for p in data["plans"] for a in p["attempts"] if a["outcome"] == "failed"]
    moved = [a for a in failed if a.get("motion")]
    still = [a for a in failed if not a.get("motion")]
    assert moved and still  # place_4 planned its way to the tray before its retreat collided
    a = moved[0]
    n = len(frames_at(replay({"motion": a["motion"]}, step=0.05), 10.0, max_frames=ATTEMPT_FRAMES))
    end = a["motion"]["final"]["objects"]["small_bottle"]["p"]
    browser.open(page)
    assert browser.errors == []
    assert browser.evaluate("[pragmataViewer.meshes, pragmataViewer.frames]") == [len(scene["meshes"]), 20]
    for k, expect in ((0, start), (19, final)):
        browser.evaluate(f"pragmataViewer.show({k})")
        x, y, z, visible = browser.evaluate("pragmataViewer.pose('small_bottle')")
        assert visible and np.allclose([x, y, z], expect, atol=1e-4)
    colours = browser.evaluate("""(() => { const c = document.createElement('canvas'); c.width = 200;
        c.height = 150; const g = c.getContext('2d'); g.drawImage(pragmataViewer.canvas, 0, 0, 200, 150);
        const d = g.getImageData(0, 0, 200, 150).data; const s = new Set();
        for (let i = 0; i < d.length; i += 4) s.add(d[i] + ',' + d[i + 1] + ',' + d[i + 2]);
        return s.size; })()""")
    assert colours > 20  # WebGL drew the scene, not an empty canvas
    assert browser.evaluate("pragmataViewer.attempts") == [x["id"] for x in failed]
    assert browser.evaluate("[...document.querySelectorAll('#attempt option')].map(o => o.value)") == \
        ["run", *(x["id"] for x in failed)]
    assert browser.evaluate("[pragmataViewer.chosen, pragmataViewer.frames, "
                            "document.getElementById('reason').textContent]") == ["run", 20, ""]
    pick = "(id => { const s = document.getElementById('attempt'); s.value = id; " \
           "s.dispatchEvent(new Event('change')); })"
    browser.evaluate(f"{pick}('{a['id']}')")  # as a user choosing it from the list
    chosen, frames, reason = browser.evaluate("[pragmataViewer.chosen, pragmataViewer.frames, "
                                              "document.getElementById('reason').textContent]")
    assert chosen == a["id"] and frames == n > 1
    assert reason.startswith(f"{a['id']} failed at {a['op']}: ") and a["reason"]["text"] in reason
    assert "what it planned before it failed" in reason
    browser.evaluate(f"pragmataViewer.show({n - 1})")
    x, y, z, visible = browser.evaluate("pragmataViewer.pose('small_bottle')")
    assert visible and np.allclose([x, y, z], end, atol=1e-4)  # where the attempt had set it down
    browser.evaluate(f"{pick}('{still[0]['id']}')")
    chosen, frames, reason = browser.evaluate("[pragmataViewer.chosen, pragmataViewer.frames, "
                                              "document.getElementById('reason').textContent]")
    assert chosen == still[0]["id"] and frames == 20  # nothing of its own to play: the executed motion stays
    assert still[0]["reason"]["text"] in reason and "planned no motion" in reason
    browser.evaluate(f"{pick}('run')")
    assert browser.evaluate("[pragmataViewer.chosen, pragmataViewer.frames]") == ["run", 20]
    assert browser.errors == []


def test_3d_view_of_a_run_without_executed_motion_shows_its_failed_attempts(
        pnp: tuple[KnowledgeBase, dict[str, Any], Path]) -> None:
    """A run that grounded no plan still has its failed attempts' planned motions to show; with none either,
    there is nothing to draw and the error says so."""
    from grounding.view3d import scene_data

    kb, data, _ = pnp
    failed = {**data, "success": False, "motion": None}
    scene = scene_data(kb, failed, max_frames=5)
    assert scene["frames"] == []
    shown = {a["id"]: len(a["frames"]) for a in scene["attempts"]}
    planned = [a["id"] for p in data["plans"] for a in p["attempts"] if a.get("motion")]
    assert planned and all(shown[i] > 1 for i in planned) and set(shown) - set(planned)
    bare = json.loads(json.dumps(failed))
    for a in (a for p in bare["plans"] for a in p["attempts"]):
        a.pop("motion", None)
    with pytest.raises(GroundingError, match="has no motion to replay"):
        scene_data(kb, bare)
