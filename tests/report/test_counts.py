"""One source for a run's counts: the summary line, the trace, the report page and the attempt tree agree."""

from __future__ import annotations

import json
import re
from pathlib import Path

from grounding.plots import parse_trace
from grounding.report import html_report
from grounding.trace import attempt_count, plan_label
from kb import load_kb, load_scene
from reasoner.run import run_task

ROOT = Path(__file__).resolve().parents[2]


def test_a_replanned_run_counts_every_plans_attempts_in_every_view() -> None:
    kb = load_kb(use_env=False)
    sc = load_scene(kb, ROOT / "scenes" / "pick_and_place_unreachable.yaml")
    res = run_task(kb, sc.goal or "", seed=0, scene=sc.name, settings={"execute": False})
    assert res.success and len(res.trace.plans) >= 2, res.message  # a replan: two plans' attempts to count
    data = json.loads(json.dumps(res.trace.to_json()))
    total = sum(len(p["attempts"]) for p in data["plans"])
    assert total > len(data["plans"][-1]["attempts"])  # the last plan's attempts alone would be fewer
    said = int(re.search(r"grounded with (\d+) attempt\(s\)", res.message).group(1))
    assert said == total == len(res.trace.attempts) == attempt_count(parse_trace(data)[1])
    page = html_report(data)
    assert "success: success" not in page
    outcome = re.search(r'<p id="outcome" class="success">(.*?)</p>', page).group(1)
    assert outcome.startswith("success: ") and f"with {total} attempt(s)" in outcome
    headings = re.findall(r'<section class="plan" data-replan="(\d+)"><h3>(.*?): <span', page)
    assert [h for _, h in headings] == [plan_label(int(r)) for r, _ in headings]
    assert headings[0][1] == "plan 1" and headings[1][1] == "plan 2 (replan 1)"
    assert page.count('class="attempt"') == total
    tree = res.trace.tree()  # the text tree 'pragmata run' prints names the plans alike
    assert [ln.split(":")[0] for ln in tree.splitlines() if ln.startswith("plan ")] == \
        [plan_label(p["replan"]) for p in data["plans"]]
