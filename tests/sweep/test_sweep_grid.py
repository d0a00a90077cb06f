"""What a sweep runs, from the command line's pieces and from a YAML file; bad input refused before any task."""

from __future__ import annotations

from pathlib import Path

import pytest

from reasoner.sweep import Problem, Sweep, SweepError, parse_seeds, sweep_from_yaml


def test_seeds_as_range_list_and_count() -> None:
    assert parse_seeds("0-4") == (0, 1, 2, 3, 4)
    assert parse_seeds("1,5,7-8") == (1, 5, 7, 8)
    assert parse_seeds(3) == (0, 1, 2)
    with pytest.raises(SweepError, match="'4-2' is not seeds"):
        parse_seeds("4-2")


def test_runs_are_the_product_in_table_order_with_unique_keys() -> None:
    sw = Sweep((Problem("a", "a.yaml"), Problem("b", "b.yaml", {"placement": "packing"})), ("justin", "pr2"), (0, 1),
               ({}, {"motion_budget": 500}))
    runs = list(sw.runs())
    assert len(runs) == 2 * 2 * 2 * 2
    assert [(r.robot, r.label, r.seed, dict(r.settings)) for r in runs[:4]] == [
        ("justin", "a", 0, {}), ("justin", "a", 1, {}), ("justin", "a", 0, {"motion_budget": 500}),
        ("justin", "a", 1, {"motion_budget": 500})]
    assert runs[4].settings == {"placement": "packing"} and runs[6].settings == {"placement": "packing",
                                                                                 "motion_budget": 500}
    assert len({r.key for r in runs}) == len(runs)


def test_unknown_setting_is_refused_naming_the_scene() -> None:
    with pytest.raises(SweepError, match="a.yaml: unknown setting 'no_such'"):
        Sweep((Problem("a", "a.yaml"),), variants=({"no_such": 1},))


def test_yaml_file(tmp_path: Path) -> None:
    f = tmp_path / "s.yaml"
    f.write_text("problems:\n  - {scene: scenes/packed.yaml, label: packed, set: {placement: packing}}\n"
                 "scenes: [scenes/tower.yaml]\nrobots: [justin]\nseeds: 0-2\nrun: {max_replans: 1}\n")
    sw = sweep_from_yaml(f)
    assert [p.label for p in sw.problems] == ["packed", "tower"]
    assert sw.problems[0].scene == str(tmp_path / "scenes" / "packed.yaml")
    assert sw.seeds == (0, 1, 2) and sw.robots == ("justin",) and sw.max_replans == 1
    f.write_text("scenes: [a.yaml]\nseed: 3\n")
    with pytest.raises(SweepError, match=r"s.yaml: unknown keys \['seed'\]"):
        sweep_from_yaml(f)
    f.write_text("scenes: [a.yaml\n")
    with pytest.raises(SweepError, match=r"s.yaml:2: not YAML"):
        sweep_from_yaml(f)


def test_the_tamp_table_is_a_sweep_file() -> None:
    sw = sweep_from_yaml(Path(__file__).resolve().parents[2] / "bench" / "tamp.yaml")
    runs = list(sw.runs())
    assert len(runs) == 9 * 3 * 20 == len({r.key for r in runs})
    assert all(Path(p.scene).is_file() for p in sw.problems)
    assert {p.label: dict(p.settings) for p in sw.problems}["packed"] == {"placement": "packing"}


def test_the_mobile_table_is_a_sweep_file_and_the_peer_sits_beside_its_own_problems() -> None:
    import importlib.util

    root = Path(__file__).resolve().parents[2]
    sw = sweep_from_yaml(root / "bench" / "tamp_mobile.yaml")
    runs = list(sw.runs())
    assert len(runs) == 5 * 2 * 20 == len({r.key for r in runs}) and sw.robots == ("justin_mobile", "pr2_mobile")
    assert sorted(Path(p.scene).name for p in sw.problems) == [
        "blocked_mobile.yaml", "blocked_mobile_spare.yaml", "kitchen_mobile.yaml", "packed_mobile.yaml",
        "two_rooms.yaml"]
    spec = importlib.util.spec_from_file_location("tamp_bench", root / "bench" / "tamp_bench.py")
    assert spec is not None and spec.loader is not None
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    # PDDLStream ran packed and blocked without spare targets: its numbers sit beside those rows only
    assert {p.label: bench.peer_of(p.label) for p in sw.problems} == {
        "packed-mobile": "packed", "blocked-mobile": "blocked", "blocked-mobile-spare": None,
        "kitchen-mobile": None, "two-rooms": None}


def test_experience_makes_chains_in_seed_order_per_problem_robot_and_variant(tmp_path: Path) -> None:
    f = tmp_path / "s.yaml"
    f.write_text("scenes: [a.yaml, b.yaml]\nrobots: [justin]\nseeds: [3, 1, 2]\nexperience: true\n")
    sw = sweep_from_yaml(f)
    assert sw.experience
    chains = sw.chains()
    assert [[(r.label, r.seed, r.prior_runs, r.learn) for r in c] for c in chains] == [
        [("a", 3, 0, True), ("a", 1, 1, True), ("a", 2, 2, True)], [("b", 3, 0, True), ("b", 1, 1, True),
                                                                     ("b", 2, 2, True)]]
    assert list(sw.runs()) == [r for c in chains for r in c]
    assert len({r.run_id for r in sw.runs()}) == 6 and all(len(r.run_id) == 12 for r in sw.runs())
    plain = Sweep(sw.problems, sw.robots, sw.seeds)
    assert [len(c) for c in plain.chains()] == [1] * 6 and not any(r.learn or r.prior_runs for r in plain.runs())
    assert [r.key for r in plain.runs()] == [r.key for r in sw.runs()]
    assert not any(r.start for r in sw.runs())
    f.write_text("scenes: [a.yaml]\nseeds: 2\nexperience: true\nexperience_from: old/learned.nq\n")
    assert [r.start for r in sweep_from_yaml(f).runs()] == [str(tmp_path / "old" / "learned.nq"), None]
    f.write_text("scenes: [a.yaml]\nseeds: 2\nexperience_from: old/learned.nq\n")  # no chains: every run
    assert [r.start for r in sweep_from_yaml(f).runs()] == [str(tmp_path / "old" / "learned.nq")] * 2
    f.write_text("scenes: [a.yaml]\nexperience: yes please\n")
    with pytest.raises(SweepError, match="s.yaml: experience is true or false, not 'yes please'"):
        sweep_from_yaml(f)
