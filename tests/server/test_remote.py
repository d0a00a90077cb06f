"""The same kb API over a SPARQL server: one-query reads, one-update commits, conflicts, ontology checks.

The tests that only read (or are refused) share the module's ``pristine`` server; those that commit start their own.
"""

from __future__ import annotations

from pathlib import Path

import pyoxigraph as ox
import pytest

from kb import QueryError, load_kb, load_scene
from kb.errors import ConflictError, RemoteError
from kb.namespaces import FAILURES_GRAPH, WORLD
from kb.remote import SharedWorld, SparqlClient, state_quads
from kb.world import Snapshot
from reasoner.cli.serve_process import ServeProcess
from server_cases import client, reason_texts, shifted, unreachable

ROOT = Path(__file__).resolve().parents[2]
SCENES = ROOT / "scenes"

QUERY = "SELECT ?o ?s WHERE { ?o p:on ?s } ORDER BY ?o"


def test_a_served_world_reads_back_like_the_embedded_one(pristine: ServeProcess, robot) -> None:  # noqa: ANN001
    srv = pristine
    kb, shared = robot(srv.url)
    local = load_kb(use_env=False)
    load_scene(local, SCENES / "pick_and_place.yaml")
    assert set(kb.world.snapshot().quads) == set(local.world.snapshot().quads)
    assert kb.query(QUERY).values() == local.query(QUERY).values()
    assert kb.world.pose("small_bottle") == local.world.pose("small_bottle")
    assert shared.version == 1  # the scene went in as one transaction
    assert [t["client"] for t in shared.log()] == ["pragmata serve"]


def test_a_commit_is_one_update_and_others_see_it(served, robot) -> None:  # noqa: ANN001
    srv = served("pick_and_place")
    kb_a, a = robot(srv.url, "A")
    kb_b, b = robot(srv.url, "B")
    kb_a.world.add_failure(unreachable(why="test"))
    kb_a.world.retract_fact("free", "left_arm")
    before = a.client.requests
    commit = a.push()
    assert commit is not None and commit.version == 2 and not commit.replayed
    assert a.client.requests - before == 1  # one request: the server checks, writes and answers
    failure_graph = ox.NamedNode(FAILURES_GRAPH)
    assert set(commit.added) == {q for q in kb_a.world.snapshot().quads if q.graph_name == failure_graph}
    assert [str(q.subject) for q in commit.removed] == [f"<{WORLD}left_arm>"]
    assert not kb_b.world.holds("unreachable", "small_bottle", "right_arm")
    assert b.refresh() and b.version == 2
    assert kb_b.world.holds("unreachable", "small_bottle", "right_arm")
    assert not kb_b.world.holds("free", "left_arm")
    assert not b.refresh()  # nothing new: one small query, no pull


def test_a_write_on_a_changed_basis_is_refused_and_changes_nothing(served, robot) -> None:  # noqa: ANN001
    srv = served("pick_and_place")
    kb_a, a = robot(srv.url, "A")
    kb_b, b = robot(srv.url, "B")
    kb_a.world.retract_fact("free", "right_arm")
    a.push()
    on_server = client(srv.url).dataset()
    kb_b.world.remove_instance("big_bottle")
    kb_b.world.retract_fact("free", "right_arm")  # the object A changed since B read it
    with pytest.raises(ConflictError, match=r"changed since it was read: right_arm \(read at version 1, now 2\)") as e:
        b.push()
    assert (e.value.expected, e.value.found) == (1, 2)
    assert e.value.conflicts == ((f"{WORLD}right_arm", 1, 2),)
    assert client(srv.url).dataset() == on_server  # B wrote nothing, not even big_bottle's removal
    assert not b.committed(e.value.tx or "")


def test_transact_reads_again_and_redoes_the_work_on_a_conflict(served, robot) -> None:  # noqa: ANN001
    srv = served("pick_and_place")
    kb_a, a = robot(srv.url, "A")
    _, b = robot(srv.url, "B")
    seen: list[bool] = []

    def work(kb) -> None:  # noqa: ANN001 - take the left arm if it is free, else the right one
        seen.append(kb.world.holds("unreachable", "small_bottle", "right_arm"))
        if len(seen) == 1:  # A takes the left arm while B works on version 1
            kb_a.world.add_failure(unreachable(why="A"))
            kb_a.world.retract_fact("free", "left_arm")
            a.push()
        kb.world.retract_fact("free", "left_arm" if kb.world.holds("free", "left_arm") else "right_arm")

    _, commit = b.transact(work, attempts=2)
    assert seen == [False, True]  # the second attempt worked on A's knowledge
    assert commit is not None and commit.version == 3
    kb_c, _ = robot(srv.url, "C")
    assert kb_c.world.holds("unreachable", "small_bottle", "right_arm")
    assert not kb_c.world.holds("free", "left_arm") and not kb_c.world.holds("free", "right_arm")


def test_transact_gives_up_after_its_attempts(served, robot) -> None:  # noqa: ANN001
    srv = served("pick_and_place")
    kb_a, a = robot(srv.url, "A")
    _, b = robot(srv.url, "B")
    reasons = iter(["first", "second"])

    def work(kb) -> None:  # noqa: ANN001
        a.pull()
        kb_a.world.add_failure(unreachable(why=next(reasons)))
        kb_a.world.set_pose("small_bottle", shifted(kb_a.world.pose("small_bottle"), 0.001 * len(a.commits) + 0.001))
        a.push()  # someone else always changes the bottle first
        kb.world.set_pose("small_bottle", shifted(kb.world.pose("small_bottle"), -0.01))

    with pytest.raises(ConflictError, match="gave up after 2 attempt"):
        b.transact(work, attempts=2)
    kb_c, _ = robot(srv.url, "C")
    assert kb_c.world.pose("small_bottle") == kb_a.world.pose("small_bottle")  # A's pose: B never wrote


def test_work_that_raises_writes_nothing(served, robot) -> None:  # noqa: ANN001
    srv = served("pick_and_place")
    kb, shared = robot(srv.url)
    before = client(srv.url).dataset()

    def work(k) -> None:  # noqa: ANN001
        k.world.remove_instance("tray")
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError):
        shared.transact(work)
    assert kb.world.has("tray")  # the replica is back as read
    assert client(srv.url).dataset() == before


def test_a_client_with_another_ontology_is_refused(pristine: ServeProcess) -> None:
    srv = pristine
    other = load_kb([ROOT / "tests" / "fixtures" / "kb" / "ontology"], use_env=False)
    with pytest.raises(RemoteError, match="another ontology") as e:
        SharedWorld(other, client(srv.url)).pull()
    assert e.value.kind == "mismatch"


def test_the_ontology_is_on_the_server_too(pristine: ServeProcess) -> None:
    srv = pristine
    res = client(srv.url).query(
        "ASK { GRAPH ?g { p:small_bottle rdfs:subClassOf+ ?c } ?b a p:small_bottle }")
    assert res.boolean is True


def test_server_side_query_errors_are_query_errors(pristine: ServeProcess) -> None:
    with pytest.raises(QueryError, match="rejected the query"):
        client(pristine.url).query("SELECT ?x WHERE { ?x")
    with pytest.raises(RemoteError, match="must look like http"):
        SparqlClient("ftp://example.org")


def test_the_replica_answers_the_whole_kb_api(served, robot) -> None:  # noqa: ANN001
    srv = served("pick_and_place_unreachable")
    kb, _ = robot(srv.url)
    local = load_kb(use_env=False)
    load_scene(local, SCENES / "pick_and_place_unreachable.yaml")
    assert kb.world.instances("_container") == local.world.instances("_container") != []
    assert kb.world.classes() == local.world.classes()
    assert kb.get_prop("small_bottle", "graspSet", key="right_arm") == \
        local.get_prop("small_bottle", "graspSet", key="right_arm")
    assert state_quads(client(srv.url).dataset()) == frozenset(kb.world.snapshot().quads)


def test_an_empty_replica_restores_exactly() -> None:
    kb = load_kb(use_env=False)
    load_scene(kb, SCENES / "pick_and_place.yaml")
    snap = kb.world.snapshot()
    kb.world.restore(Snapshot(()))
    assert kb.world.instances() == []
    kb.world.restore(snap)
    assert set(kb.world.snapshot().quads) == set(snap.quads)
    assert isinstance(snap.quads[0], ox.Quad)


def test_new_records_merge_and_a_world_change_needs_its_objects_versions(served, robot) -> None:  # noqa: ANN001
    srv = served("pick_and_place")
    kb_a, a = robot(srv.url, "A")
    kb_b, b = robot(srv.url, "B")
    kb_a.world.add_failure(unreachable(why="A"))
    kb_b.world.add_failure(unreachable(why="B"))
    assert a.push() is not None and b.push() is not None  # both read version 1; records only grow
    kb_c, c = robot(srv.url, "C")
    assert reason_texts(kb_c) == ["A", "B"]  # both nodes, one fact with both as evidence
    assert [len(f.evidence) for f in kb_c.world.failures()] == [2]
    assert [t["version"] for t in c.log()] == [1, 2, 3]
    # a change to the world itself needs the versions of the objects it changes
    kb_a.world.retract_fact("free", "left_arm")
    a.push()
    kb_b.world.retract_fact("free", "left_arm")
    with pytest.raises(ConflictError, match="left_arm"):
        b.push()
