"""The poisoning sequence on a shared world: one robot's false obstacle fact no longer ends every other
robot's tray run with "no plan": the next run re-examines it, refutes it, and its commit retracts it for all."""

from __future__ import annotations

import sys
from pathlib import Path

import pyoxigraph as ox

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "reasoner"))

from test_poisoning import GOAL, SETTINGS, poisoned  # noqa: E402  (the same poisoned state as without a server)

from kb.namespaces import FAILURES_GRAPH  # noqa: E402
from reasoner.shared import run_shared  # noqa: E402
from reasoner.solve import plan_goal  # noqa: E402


def test_a_false_fact_of_one_robot_is_refuted_by_the_next_run_and_retracted_for_the_fleet(served, robot) -> None:  # noqa: ANN001
    srv = served("pick_and_place")
    kb_p, p = robot(srv.url, "poisoner")
    poisoned(kb_p)
    p.push()
    kb_b, b = robot(srv.url, "B")
    assert not plan_goal(kb_b, GOAL).solved  # the fleet is poisoned: B would answer "no plan"
    kb_a, a = robot(srv.url, "A")
    run = run_shared(a, GOAL, settings=SETTINGS)
    assert run.result.success and run.attempts == 1 and run.commit is not None
    assert run.result.reexamined == ({"fact": "(obstructs big_bottle small_bottle table)", "outcome": "refuted"},)
    assert {q.graph_name.value for q in run.commit.removed if isinstance(q.graph_name, ox.NamedNode)} == {FAILURES_GRAPH}
    assert b.refresh()
    assert kb_b.world.failures() == []  # retracted on the server, for every robot
    assert kb_b.world.holds("on", "small_bottle", "tray")
