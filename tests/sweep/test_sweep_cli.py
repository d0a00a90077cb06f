"""``pragmata sweep`` end to end: a two-run chain with experience on a one-worker local cluster writes the table,
the traces, the merged learning, the plots and the page, with a progress line per run (stderr is no terminal
here); bad input is a usage error before any cluster starts."""

from __future__ import annotations

import csv
import re
from pathlib import Path
from typing import Callable

import pytest

from kb import KnowledgeBase
from reasoner.cli import main
from reasoner.sweep import RunSpec, run_one

ROOT = Path(__file__).resolve().parents[2]
PNP = str(ROOT / "scenes" / "pick_and_place.yaml")


def test_sweep_writes_table_traces_learning_plots_and_page(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                           fresh_kb: Callable[..., KnowledgeBase]) -> None:
    out = tmp_path / "out"
    code = main(["sweep", "-s", PNP, "--seeds", "0-1", "--no-execute", "--experience", "-w", "1", "-o", str(out)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert "[1/2] 1 done, 0 failed, 1 remaining: pick_and_place (justin) seed 0: ok" in captured.err
    assert "[2/2] 2 done, 0 failed, 0 remaining: pick_and_place (justin) seed 1: ok" in captured.err
    assert "| pick_and_place | justin | 2/2 |" in captured.out
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert [(r["seed"], r["prior_runs"], r["success"], r["ending"], r["plan_length"]) for r in rows] == [
        ("0", "0", "True", "solved", "2"), ("1", "1", "True", "solved", "2")]
    assert rows[0]["settings"] == '{"execute": false}' and int(rows[1]["attempts"]) < int(rows[0]["attempts"])
    digest = next((out / "traces").iterdir()).name.split("-")[-1]
    assert sorted(p.name for p in (out / "traces").iterdir()) == [f"pick_and_place-scene-{s}-{digest}" for s in "01"]
    for name in ("success.png", "time.png", "learning.png", "index.html", "summary.md", "learned.nq"):
        assert (out / name).stat().st_size > 0, name
    page = (out / "index.html").read_text()
    assert "Learning across runs" in page and 'src="learning.png"' in page
    assert f"<td>{rows[0]['attempts']}, {rows[1]['attempts']}</td>" in page
    kb = fresh_kb("pick_and_place")
    assert not kb.world.experience()
    kb.world.load(out / "learned.nq")  # what the chain learned loads into the scene's world like a saved one
    chain_runs = {r.run for r in kb.world.experience()}
    assert chain_runs and all(r.seed in (0, 1) for r in kb.world.experience())
    # a later sweep's run starts with that learning (--experience-from): here one run, in this process
    later = run_one(RunSpec("pick_and_place", PNP, None, 2, {"execute": False}, start=str(out / "learned.nq")))
    assert later.row.success and later.row.attempts < int(rows[0]["attempts"]), later.row
    used = {m.group(1) for p in later.trace["plans"] for a in p["attempts"]  # type: ignore[index]
            if (m := re.match(r"experience_\d+_(\w+):", a["params"].get("ordered_by", "")))}
    assert used and used <= chain_runs
    if (out / "results.parquet").exists():
        import pyarrow.parquet as pq

        assert pq.read_table(out / "results.parquet").column("ending").to_pylist() == ["solved", "solved"]


def test_bad_input_is_a_usage_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sweep", "-o", str(tmp_path)]) == 2
    assert "give a sweep file or at least one --scene" in capsys.readouterr().err
    assert main(["sweep", "-s", PNP, "--set", "no_such=1", "-o", str(tmp_path)]) == 2
    assert "--set no_such=1: unknown setting 'no_such'" in capsys.readouterr().err
    assert main(["sweep", "-s", str(tmp_path / "none.yaml"), "-o", str(tmp_path)]) == 1
    assert "none.yaml not found" in capsys.readouterr().err
    assert main(["sweep", "-s", PNP, "--experience-from", str(tmp_path / "none.nq"), "-o", str(tmp_path)]) == 1
    assert f"experience file {tmp_path / 'none.nq'} not found" in capsys.readouterr().err
    bad = tmp_path / "learned.nq"
    bad.write_text("<urn:a> <urn:b> <urn:c> <urn:g> .\nnot a quad\n")
    assert main(["sweep", "-s", PNP, "--experience-from", str(bad), "-o", str(tmp_path / "out")]) == 1
    assert f"{bad}:2: world file does not parse" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()  # refused before any run: nothing written
