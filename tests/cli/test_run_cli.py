"""``pragmata run``: progress on stderr, the summary with the attempt tree, the JSON trace, the saved world."""

from __future__ import annotations

import json
from pathlib import Path

import pyoxigraph as ox
import pytest
from cli_run import run

from kb import load_kb, load_scene

ROOT = Path(__file__).resolve().parent.parent.parent
PNP = str(ROOT / "scenes" / "pick_and_place.yaml")
OUT_OF_REACH = str(ROOT / "tests" / "fixtures" / "grounding" / "out_of_reach.yaml")


# pnp_run (tests/cli/conftest.py): the run of PNP, seed 0, with --trace and --save-world


def test_summary_shows_plan_tree_counts_and_times(pnp_run: tuple[str, str, Path, Path]) -> None:
    out, err, _, _ = pnp_run
    assert "plan:\n  1. _object.pick small_bottle right_arm table\n  2. _object.place small_bottle tray right_arm" in out
    assert "pick_1 [grasp ring_180] ok" in out and "├─ place_1 [sample 1 at" in out and "└─ place_3" in out
    assert "backtracks: 1   replans: 0" in out
    for row in ("planning", "IK", "collision checks", "motion planning", "execution", "total"):
        assert f"\n{row} " in out
    assert out.rstrip().splitlines()[-1].startswith("success: 2 step(s) grounded")


def test_the_trace_gets_the_permissions_of_the_saved_world(pnp_run: tuple[str, str, Path, Path]) -> None:
    _, _, trace, saved = pnp_run
    assert trace.stat().st_mode & 0o777 == saved.stat().st_mode & 0o777


def test_progress_goes_to_stderr(pnp_run: tuple[str, str, Path, Path]) -> None:
    _, err, trace, saved = pnp_run
    assert err.startswith("planning (on small_bottle tray)\nplan: _object.pick small_bottle right_arm table;")
    assert "step 2 (_object.place small_bottle tray right_arm): place_1 [sample 1 at" in err
    assert "no alternative left; back to step 1" in err
    assert f"trace written to {trace}" in err or "trace written to" in err


def test_quiet_turns_progress_off(monkeypatch: pytest.MonkeyPatch) -> None:
    out, err = run("-q", "run", PNP, "--seed", "0", "--no-execute")
    assert "planning (on small_bottle tray)" not in err and "place_1 [sample 1 at" not in err
    assert "success: 2 step(s) grounded" in out  # the summary is unchanged
    # the environment variable, on a run whose goal holds already (its only progress line is the planning one)
    holds = ("run", PNP, "--goal", "(on small_bottle table)", "--no-execute")
    assert run(*holds)[1] == "planning (on small_bottle table)\n"
    monkeypatch.setenv("PRAGMATA_QUIET", "1")
    out, err = run(*holds)
    assert err == "" and "the goal holds already" in out


def test_trace_json_and_saved_world(pnp_run: tuple[str, str, Path, Path]) -> None:
    _, _, trace, saved = pnp_run
    data = json.loads(trace.read_text())
    assert data["success"] is True and data["backtracks"] == 1 and data["scene"] == "pick_and_place"
    assert [a["id"] for a in data["plans"][0]["attempts"]][:4] == ["pick_1", "place_1", "place_2", "place_3"]
    kb = load_kb(use_env=False)
    kb.world.load(saved)
    assert ("on", "small_bottle", "tray") in kb.world.facts()
    assert kb.world.robot() == "justin" and kb.world.has_pose("small_bottle")


def test_a_goal_out_of_reach_exits_1_with_the_reason(tmp_path: Path) -> None:
    # beyond both arms' kinematic reach: refused before planning, and no failure fact is saved
    saved = tmp_path / "world.nq"
    out, err = run("run", OUT_OF_REACH, "--save-world", str(saved), "--save-on-failure", code=1)
    assert "small_bottle is out of reach" in err and "right_arm" in err and "left_arm" in err
    assert "refused before planning" in err
    kb = load_kb(use_env=False)
    kb.world.load(saved)
    assert list(kb.world.failures()) == []


def test_bad_input_is_an_error_not_a_traceback(tmp_path: Path) -> None:
    _, err = run("run", str(tmp_path / "nope.yaml"), code=1)
    assert "no such scene file" in err
    _, err = run("run", PNP, "--planner", "astar", code=2)
    assert "unknown planner 'astar'" in err
    out, err = run("run", PNP, "--save-world", str(tmp_path / "world.json"), code=1)
    assert "world.json: a saved world is .trig or .nq (every graph) or .ttl (the world graph only)" in err
    assert "planning" not in err and out == ""  # refused before the run started


def test_a_save_over_a_file_another_run_wrote_meanwhile_exits_1(tmp_path: Path,
                                                               monkeypatch: pytest.MonkeyPatch) -> None:
    """While this run works, another run saves the same file: this run's save is refused, that file kept."""
    import reasoner.run as run_module  # the command imports run_task from here when it runs

    target = tmp_path / "world.trig"
    real = run_module.run_task

    def and_another_run_saves(*args, **kwargs):  # type: ignore[no-untyped-def]
        result = real(*args, **kwargs)
        target.write_text("# the other run's world\n")
        return result

    monkeypatch.setattr(run_module, "run_task", and_another_run_saves)
    _, err = run("run", PNP, "--goal", "(on small_bottle table)", "--save-world", str(target), code=1)
    assert "world.trig was created since this run read it (another run saved it?); not overwritten" in err
    assert target.read_text() == "# the other run's world\n"


def test_saved_world_keeps_what_worked(pnp_run: tuple[str, str, Path, Path]) -> None:
    """The experience graph (the parameters that worked) is saved and comes back into its own graph."""
    _, _, _, saved = pnp_run
    kb = load_kb(use_env=False)
    kb.world.load(saved)
    rows = kb.query("SELECT ?tmpl ?alt WHERE { GRAPH w:experience { ?e a pc:Experience ; pc:template ?tmpl ; "
                    "pc:alternative ?alt FILTER NOT EXISTS { ?e pc:outcome ?o } } } ORDER BY ?tmpl").values()
    assert [r["tmpl"] for r in rows] == ["p:_object.pick", "p:_object.place"]
    assert rows[0]["alt"].startswith("grasp ring_")
    in_world = [q for q in kb.store.quads(None, None, None, ox.DefaultGraph()) if "experience_" in str(q.subject)]
    assert in_world == []  # not mixed into the world graph


def test_set_gives_a_body_setting_that_reaches_the_place_body(tmp_path: Path) -> None:
    trace = tmp_path / "trace.json"
    # the lattice's spots from the far corner: with the first grasp none works for justin on this tray, with the
    # third grasp the third spot does (from another IK solution of its approach than the first): exit 0
    run("-q", "run", PNP, "--no-execute", "--max-replans", "0", "--set", "placement=packing",
        "--set", "packing_gap=0.02", "--trace", str(trace), code=0)
    places = [a for p in json.loads(trace.read_text())["plans"] for a in p["attempts"]
              if a["template"] == "_object.place"]
    kb = load_kb([], use_env=False)
    load_scene(kb, PNP)
    area, mine = kb.get_prop("tray", "supportArea"), kb.get_prop("small_bottle", "footprint")
    hx, hy = mine.half_extents()
    corner = (area.size[0] / 2 - hx, area.size[1] / 2 - hy)  # packing starts at the far corner of the free area
    assert places and [abs(c) for c in places[0]["params"]["offset"]] == pytest.approx(corner, abs=1e-3)


@pytest.mark.parametrize("text, message", [
    ("placement=pack", "setting placement is one of uniform, packing, not 'pack'"),
    ("placment=packing", "unknown setting 'placment' (did you mean 'placement'?); settings: "),
    ("motion_budget=lots", "setting motion_budget takes a whole number, not 'lots'"),
    ("use_experience=maybe", "setting use_experience takes true or false, not 'maybe'"),
    ("placement", "'placement' is not NAME=VALUE (e.g. placement=packing)"),
])
def test_set_refuses_an_unknown_setting_or_a_bad_value(text: str, message: str) -> None:
    _, err = run("run", PNP, "--set", text, code=2)
    assert err.startswith(f"error: --set {text}: {message}")


@pytest.mark.parametrize("args, message", [
    (["--faults", "5"], "setting faults must be a probability from 0 to 1, got 5.0"),
    (["--set", "max_attempts=-1"], "setting max_attempts must be a positive whole number of alternatives, at most "
                                   "10000, got -1"),
    (["--set", "place_samples=99999999999999999999999"], "setting place_samples must be a positive whole number of "
                                                         "samples, at most 1000, got 99999999999999999999999"),
    (["--set", "packing_gap=-0.05999"], "setting packing_gap must be a number of metres from 0 to 0.1, got -0.05999"),
    (["--set", "packing_gap=inf"], "setting packing_gap must be a number of metres from 0 to 0.1, got inf"),
])
def test_a_setting_out_of_range_is_a_usage_error_before_any_work(args: list[str], message: str) -> None:
    _, err = run("run", PNP, *args, code=2)
    assert err == f"error: {message}\n"


def test_the_saved_world_loads_as_a_scene_and_is_physically_true(pnp_run: tuple[str, str, Path, Path]) -> None:
    """The world a run saved passes the physical checks (kb.physical) when given back as a scene."""
    _, _, _, saved = pnp_run
    kb = load_kb(use_env=False)
    load_scene(kb, saved)
    assert kb.world.holds("on", "small_bottle", "tray")
