"""``pragmata sweep`` end to end: a one-run sweep on a one-worker local cluster writes the table, the trace,
the plots and the page, with a progress line; bad input is a usage error before any cluster starts."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from reasoner.cli import main

ROOT = Path(__file__).resolve().parents[2]
PNP = str(ROOT / "scenes" / "pick_and_place.yaml")


def test_sweep_writes_table_traces_plots_and_page(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    code = main(["sweep", "-s", PNP, "--seeds", "0", "--no-execute", "-w", "1", "-o", str(out)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert "[1/1] 1 done, 0 failed, 0 remaining: pick_and_place (justin) seed 0: ok" in captured.err
    assert "| pick_and_place | justin | 1/1 |" in captured.out
    (row,) = list(csv.DictReader((out / "results.csv").open()))
    assert row["success"] == "True" and row["ending"] == "solved" and row["plan_length"] == "2"
    assert row["settings"] == '{"execute": false}'
    assert [p.name for p in (out / "traces").iterdir()] == [f"pick_and_place-scene-0-{p}" for p in
                                                           [next((out / "traces").iterdir()).name.split("-")[-1]]]
    for name in ("success.png", "time.png", "index.html", "summary.md"):
        assert (out / name).stat().st_size > 0, name
    if (out / "results.parquet").exists():
        import pyarrow.parquet as pq

        assert pq.read_table(out / "results.parquet").column("ending").to_pylist() == ["solved"]


def test_bad_input_is_a_usage_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sweep", "-o", str(tmp_path)]) == 2
    assert "give a sweep file or at least one --scene" in capsys.readouterr().err
    assert main(["sweep", "-s", PNP, "--set", "no_such=1", "-o", str(tmp_path)]) == 2
    assert "--set no_such=1: unknown setting 'no_such'" in capsys.readouterr().err
    assert main(["sweep", "-s", str(tmp_path / "none.yaml"), "-o", str(tmp_path)]) == 1
    assert "none.yaml not found" in capsys.readouterr().err
