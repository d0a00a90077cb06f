"""The typed world on a real shared-world server: a move rewrites one pose node, conflicts still go by the
object's version, and the documented "failure facts since a version" query answers at the server."""

from __future__ import annotations

import re
from pathlib import Path

import pyoxigraph as ox
import pytest

from kb.errors import ConflictError
from kb.namespaces import CORE, WORLD
from kb.records import FailureReason, FailureRecord
from server_cases import client, shifted

DOC = Path(__file__).resolve().parents[2] / "docs" / "knowledge-queries.md"


def _doc_query(name: str) -> str:
    found = re.search(rf"<!-- query: {name} server=\w+ -->\n```sparql\n(.*?)```", DOC.read_text(), re.S)
    assert found is not None
    return found.group(1)


def test_a_move_rewrites_the_pose_node_and_conflicts_by_the_objects_version(served, robot) -> None:  # noqa: ANN001
    srv = served("pick_and_place")
    kb_a, a = robot(srv.url, "A")
    kb_b, b = robot(srv.url, "B")
    kb_a.world.set_pose("small_bottle", shifted(kb_a.world.pose("small_bottle"), 0.05))
    removed, added = a.changes()
    pose = f"{WORLD}small_bottle.pose"
    assert {q.subject.value for q in (*removed, *added)} == {pose}  # one subject: the pose node
    assert [q.predicate.value for q in added] == [CORE + "x"] and isinstance(added[0].object, ox.Literal)
    assert added[0].object.datatype.value.endswith("#decimal")
    assert a.basis(removed, added)[0] == {f"{WORLD}small_bottle": 1}  # the pose is part of its object
    commit = a.push()
    assert commit is not None and commit.version == 2
    kb_b.world.set_pose("big_bottle", shifted(kb_b.world.pose("big_bottle"), 0.05))  # another object: no conflict
    assert b.push() is not None
    kb_c, c = robot(srv.url, "C")
    assert kb_c.world.pose("small_bottle") == kb_a.world.pose("small_bottle")
    assert kb_c.world.pose("big_bottle") == kb_b.world.pose("big_bottle")
    kb_b.world.set_pose("small_bottle", shifted(kb_b.world.pose("small_bottle"), -0.05))  # B read it at version 1
    with pytest.raises(ConflictError, match=r"small_bottle \(read at version 1, now 2\)") as e:
        b.push()
    assert e.value.conflicts == ((f"{WORLD}small_bottle", 1, 2),)


def test_failure_facts_since_a_version_is_asked_at_the_server(served, robot) -> None:  # noqa: ANN001
    srv = served("pick_and_place")
    kb_a, a = robot(srv.url, "A")
    kb_b, b = robot(srv.url, "B")
    kb_a.world.add_failure(FailureRecord("unreachable", ("small_bottle", "right_arm"),
                                         FailureReason("collision", "a collision"), depends_on=("small_bottle",)))
    assert a.push().version == 2  # type: ignore[union-attr]
    kb_b.world.add_failure(FailureRecord("unreachable", ("big_bottle", "left_arm"),
                                         FailureReason("no_ik", "no IK"), depends_on=("big_bottle",)))
    text = _doc_query("failures_since")
    server = client(srv.url)

    def rows(query: str) -> list[tuple[str, ...]]:
        return [tuple(t.value.rsplit("#", 1)[-1] for t in row) for row in server.query(query).rows]

    assert rows(text) == [("unreachable", "small_bottle", "right_arm", "collision", "2")]  # B has not committed
    assert b.push().version == 3  # type: ignore[union-attr]

    assert rows(text) == [("unreachable", "small_bottle", "right_arm", "collision", "2"),
                          ("unreachable", "big_bottle", "left_arm", "no_ik", "3")]
    assert rows(text.replace("?v > 1", "?v > 2")) == [("unreachable", "big_bottle", "left_arm", "no_ik", "3")]
    versions = server.query(f"SELECT ?v WHERE {{ GRAPH <{WORLD}versions> {{ ?f pc:version ?v }} }} LIMIT 1").rows
    assert versions[0][0].datatype.value.endswith("#integer")  # typed: compared as a number, not as text
