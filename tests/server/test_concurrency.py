"""Several robots (processes) on one shared world: no lost update, knowledge flows between them."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pyoxigraph as ox
from server_cases import unreachable

from kb.namespaces import WORLD
from kb.remote import state_quads
from reasoner.solve import plan_goal
from server_cases import TOKENS, client, reason_texts

ROOT = Path(__file__).resolve().parents[2]
WORKER = Path(__file__).with_name("worker.py")
POLLS = 6000  # a robot process gets at most this many polls, 0.1 s apart


def _start(*args: str) -> subprocess.Popen[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "PRAGMATA_KB_TOKEN": TOKENS[args[1]]}
    env.pop("PRAGMATA_ONTOLOGY_PATH", None)
    return subprocess.Popen([sys.executable, str(WORKER), *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env)


def _result(proc: subprocess.Popen[str]) -> dict:  # noqa: ANN001
    for _ in range(POLLS):
        if proc.poll() is not None:
            break
        time.sleep(0.1)
    else:
        proc.kill()
    out, err = proc.communicate()
    assert proc.returncode == 0, err[-3000:]
    return json.loads(out.strip().splitlines()[-1])


def _state(url: str) -> frozenset[ox.Quad]:
    return state_quads(client(url).dataset())


def _parse(lines: list[str]) -> set[ox.Quad]:
    return set(ox.parse("\n".join(f"{line} ." for line in lines), format=ox.RdfFormat.N_QUADS)) if lines else set()


def test_concurrent_writers_lose_no_update(served, robot) -> None:  # noqa: ANN001
    srv = served("pick_and_place")
    start = _state(srv.url)
    n_clients, n_each = 3, 3
    commits_each = 2 * n_each  # a failure fact and an experience record per round
    # each conflict means another client committed, so this many attempts always suffice
    attempts = (n_clients - 1) * commits_each + 1  # (records merge: none is needed in fact)
    procs = [_start("records", srv.url, f"robot{i}", str(n_each), str(attempts)) for i in range(n_clients)]
    results = [_result(p) for p in procs]
    commits = [c for r in results for c in r["commits"]]
    assert len(commits) == n_clients * commits_each
    expected = set(start)
    for c in sorted(commits, key=lambda c: c["version"]):
        expected = (expected - _parse(c["removed"])) | _parse(c["added"])
    final = _state(srv.url)
    assert final == expected  # the final graph is the start plus the committed transactions
    kb, shared = robot(srv.url, "checker")
    reasons = reason_texts(kb)  # every robot's node is there ...
    (fact,) = kb.world.failures()  # ... and they are one fact (the same fact, holding now), with all as evidence
    assert len(fact.evidence) == n_clients * n_each
    assert reasons == sorted(f"robot{i} {k}" for i in range(n_clients) for k in range(n_each))
    alts = kb.query("SELECT ?a WHERE { GRAPH w:experience { ?e pc:alternative ?a } }").column("a")
    assert sorted(alts) == reasons  # every experience record is there too
    log = shared.log()
    assert {c["tx"] for c in commits} == {t["tx"] for t in log[1:]}  # every commit is in the log, no other
    versions = [t["version"] for t in log]
    assert versions == list(range(1, 2 + len(commits)))  # no version twice, none skipped
    assert sorted(c["version"] for c in commits) == versions[1:]


def test_concurrent_world_changes_lose_no_update(served, robot, tmp_path: Path) -> None:  # noqa: ANN001
    """Each client increments one world fact under transact(): the end count is the number of commits.

    The server keeps its database on disk (the fixture's ``--location``); it applies commits one at a
    time, each a compare-and-set of the counter's version. The test asserts only that nothing is lost,
    whether or not the clients collided.
    """
    srv = served("pick_and_place")
    assert srv.location is not None  # on disk, where the race is real
    kb, shared = robot(srv.url, "setup")
    shared.transact(lambda k: k.update("INSERT DATA { w:counter pc:count 0 }"))
    start = _state(srv.url)
    n_clients, n_each = 3, 10
    attempts = (n_clients - 1) * n_each + 1  # every conflict is another client's commit
    go = tmp_path / "go"
    procs = [_start("counter", srv.url, f"robot{i}", str(n_each), str(attempts), str(go)) for i in range(n_clients)]
    for p in procs:  # every client has loaded its knowledge base: start them together
        assert p.stdout is not None and p.stdout.readline().strip() == "ready"
    go.touch()
    results = [_result(p) for p in procs]
    commits = sorted((c for r in results for c in r["commits"]), key=lambda c: c["version"])
    total = n_clients * n_each
    assert len(commits) == total
    kb, shared = robot(srv.url, "checker")
    final = kb.query("SELECT ?n WHERE { w:counter pc:count ?n }").column("n")
    assert final == [str(total)]  # no increment lost
    # each commit wrote the count one above the previous commit's: they were serialized
    assert [c["wrote"] for c in commits] == list(range(1, total + 1))
    versions = [t["version"] for t in shared.log()]
    assert versions == list(range(1, 3 + total))  # the scene, the setup, then one version per commit
    assert [c["version"] for c in commits] == versions[2:]
    expected = set(start)
    for c in commits:
        expected = (expected - _parse(c["removed"])) | _parse(c["added"])
    assert _state(srv.url) == expected  # the final graph is the start plus the committed transactions


def test_identical_failure_facts_of_robots_that_fail_at_once_are_one_fact_with_each_ones_evidence(
        served, robot) -> None:  # noqa: ANN001
    srv = served("pick_and_place_unreachable")
    procs = [_start("fails", srv.url, name) for name in ("A", "B", "C")]
    results = [_result(p) for p in procs]
    for r in results:  # each ran on version 1, failed and committed its failure fact at the first try
        assert not r["success"] and r["failures"] == [["unreachable", "small_bottle", "right_arm"]]
        assert r["commit"] and r["versions"] == [1]
    kb, shared = robot(srv.url, "checker")
    facts = kb.world.failures()
    assert [(f.fact, f.expired) for f in facts] == [(("unreachable", "small_bottle", "right_arm"), False)]
    assert len(facts[0].evidence) == 3 and facts[0].weight == 3  # one fact, three independent runs
    assert kb.world.facts("unreachable") == [("unreachable", "small_bottle", "right_arm")]
    clients = [t["client"] for t in shared.log()]
    assert clients[0] == "pragmata serve" and sorted(clients[1:]) == ["A", "B", "C"]
    # and the next robot plans with the left arm at once
    plan = plan_goal(kb, "(on small_bottle tray)")
    assert plan.solved and all("right_arm" not in str(s) for s in plan.steps)


def test_a_robot_that_succeeds_while_another_fails_commits_without_a_conflict(served, robot) -> None:  # noqa: ANN001
    srv = served("pick_and_place_unreachable")
    start = _state(srv.url)
    b = _start("waits", srv.url, "B")
    a = _start("fails", srv.url, "A")
    ra, rb = _result(a), _result(b)
    assert not ra["success"] and ra["commit"] and ra["versions"] == [1]
    (first,) = rb["attempts"]  # B's write came after A's, but A only added a record: no conflict
    assert first["version"] == 1 and first["success"] and rb["commit"]
    assert ["unreachable", "small_bottle", "right_arm"] in first["failures"]  # B found it out itself too
    kb, shared = robot(srv.url, "checker")
    assert [t["client"] for t in shared.log()] == ["pragmata serve", "A", "B"]
    assert kb.world.holds("on", "small_bottle", "tray")
    (fact,) = kb.world.failures()  # A's and B's identical fact: one, with both runs' evidence; expired now
    assert fact.fact == ("unreachable", "small_bottle", "right_arm") and fact.expired and len(fact.evidence) == 2
    assert _state(srv.url) != start


def test_a_failure_fact_written_by_one_robot_changes_the_next_plan_of_another(served, robot) -> None:  # noqa: ANN001
    srv = served("pick_and_place_unreachable")
    kb_a, a = robot(srv.url, "A")
    kb_b, b = robot(srv.url, "B")
    before = plan_goal(kb_b, "(on small_bottle tray)")
    kb_a.world.add_failure(unreachable(why="no grasp reachable"))
    a.push()
    assert b.refresh()
    after = plan_goal(kb_b, "(on small_bottle tray)")
    assert any("right_arm" in str(s) for s in before.steps)
    assert after.solved and all("right_arm" not in str(s) for s in after.steps)


def test_experience_recorded_by_one_robot_reorders_the_alternatives_of_another(served, robot) -> None:  # noqa: ANN001
    from kb.world import Snapshot
    from reasoner.shared import run_shared

    srv = served("pick_and_place")
    kb_a, a = robot(srv.url, "A")
    start = [q for q in kb_a.world.snapshot().quads if isinstance(q.graph_name, ox.DefaultGraph)]
    first = run_shared(a, "(on small_bottle tray)", settings={"execute": False}).result
    assert first.success
    worked = [x for x in first.trace.attempts if x.template == "_object.pick" and x.id in first.trace.final_attempts()]
    assert len(worked) == 1 and worked[0].id != "pick_1"  # A had to backtrack to find it

    def put_back(kb) -> None:  # noqa: ANN001 - someone puts the bottle back where it stood; the experience stays
        kept = [q for q in kb.world.snapshot().quads if not isinstance(q.graph_name, ox.DefaultGraph)]
        kb.world.restore(Snapshot((*start, *kept)))

    _, h = robot(srv.url, "human")
    h.transact(put_back)
    kb_b, b = robot(srv.url, "B")
    second = run_shared(b, "(on small_bottle tray)", settings={"execute": False}).result
    assert second.success
    assert second.trace.attempts[0].alternative == worked[0].alternative  # B tried A's grasp first
    assert len(second.trace.attempts) < len(first.trace.attempts)


def test_two_robots_on_different_objects_at_once_both_commit_and_on_the_same_object_one_replans(
        served, robot, tmp_path: Path) -> None:  # noqa: ANN001
    srv = served("sorting")
    ready = tmp_path / "ready"
    ready.mkdir()
    procs = [_start("together", srv.url, "A", "(on r1 red_mat)", "2", str(ready)),
             _start("together", srv.url, "B", "(on u1 blue_mat)", "2", str(ready))]
    ra, rb = (_result(p) for p in procs)
    # both read version 1, ran, and committed on their first attempt: they changed different objects
    assert [a["version"] for a in ra["attempts"]] == [1] and [a["version"] for a in rb["attempts"]] == [1]
    assert ra["attempts"][0]["success"] and rb["attempts"][0]["success"]
    assert sorted([ra["version"], rb["version"]]) == [2, 3]
    kb, shared = robot(srv.url, "checker")
    assert kb.world.holds("on", "r1", "red_mat") and kb.world.holds("on", "u1", "blue_mat")
    assert shared.versions[WORLD + "r1"] == ra["version"] and shared.versions[WORLD + "u1"] == rb["version"]

    # the same object at once: one commits, the other's commit is refused, it reads again and finds the goal held
    for f in ready.iterdir():
        f.unlink()
    procs = [_start("together", srv.url, "C", "(on r2 red_mat)", "2", str(ready)),
             _start("together", srv.url, "D", "(on r2 red_mat)", "2", str(ready))]
    rc, rd = (_result(p) for p in procs)
    first, second = sorted((rc, rd), key=lambda r: len(r["attempts"]))
    assert [a["version"] for a in first["attempts"]] == [3] and first["attempts"][0]["success"]
    assert first["version"] == 4
    assert [a["version"] for a in second["attempts"]] == [3, 4]
    assert second["attempts"][1]["ending"] == "holds" and second["commit"] is None
    kb, shared = robot(srv.url, "checker")
    assert kb.world.holds("on", "r2", "red_mat")
    assert [t["version"] for t in shared.log()] == [1, 2, 3, 4]
