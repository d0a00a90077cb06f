"""Failure facts are RDF structure with provenance and a geometry fingerprint, and expire when the world
no longer matches it."""

from __future__ import annotations

from pathlib import Path

import pytest

import re

from kb import FailureReason, FailureRecord, KnowledgeBase, Pose, TriedAlternative, WorldError, load_kb, load_scene
from kb.failures import round_pose

ROOT = Path(__file__).resolve().parents[2]
REASON = FailureReason("collision", "collision between right_arm_link4 and cubby/roof",
                       ("right_arm_link4", "cubby/roof"), "cubby")


@pytest.fixture
def kb() -> KnowledgeBase:
    k = load_kb(use_env=False)
    load_scene(k, ROOT / "scenes" / "pick_and_place_unreachable.yaml")
    tried = (TriedAlternative("pick_1", "grasp ring_180", "failed", REASON, "plan_to"),)
    k.world.add_failure(FailureRecord("unreachable", ("small_bottle", "right_arm"), REASON, tried, ("table", "cubby"),
                                      1, "_object.pick", "r1", 0))
    return k


def test_kind_and_pair_are_separate_terms_in_sparql(kb: KnowledgeBase) -> None:
    rows = kb.query("""SELECT ?pred ?o ?m ?kind ?a ?b ?obstacle ?step WHERE { GRAPH w:failures {
        ?f a pc:Failure ; pc:factPredicate ?pred ; pc:arg1 ?o ; pc:arg2 ?m ; pc:step ?step ;
           pc:reason [ pc:kind ?kind ; pc:pairA ?a ; pc:pairB ?b ; pc:obstacle ?obstacle ] } }""").values()
    assert rows == [{"pred": "p:unreachable", "o": "w:small_bottle", "m": "w:right_arm", "kind": "collision",
                     "a": "right_arm_link4", "b": "cubby/roof", "obstacle": "w:cubby", "step": "1"}]


def test_the_fingerprint_records_the_poses_it_depends_on(kb: KnowledgeBase) -> None:
    (f,) = kb.world.failures()
    deps = {d.instance: d.pose for d in f.dependencies}
    assert deps == {"small_bottle": "0.650 -0.050 0.750 0.0 0.0 0.0", "right_arm": "",
                    "table": "0.850 0.000 0.000 0.0 0.0 0.0", "cubby": "0.650 -0.050 0.750 0.0 0.0 0.0"}
    assert f.robot == "justin" and f.base == "0.000 0.000 0.000 0.0 0.0 0.0" and len(f.fingerprint) == 64
    assert f.run == "r1" and f.seed == 0 and f.template == "_object.pick" and f.recorded


def test_float_noise_does_not_expire_a_fact(kb: KnowledgeBase) -> None:
    w = kb.world
    w.set_pose("cubby", w.pose("cubby") * Pose.from_xyz_rpy((0.0002, -0.0001, 0), (0, 0, 0.02)))
    assert w.holds("unreachable", "small_bottle", "right_arm") and w.failures(expired=True) == []


@pytest.mark.parametrize("change", ["move the bottle", "move the obstacle", "remove the obstacle", "another robot"])
def test_a_fact_expires_when_its_geometry_changes(kb: KnowledgeBase, change: str) -> None:
    w = kb.world
    if change == "move the bottle":
        w.set_pose("small_bottle", w.pose("small_bottle") * Pose.from_xyz_rpy((0, 0.2, 0)))
        what = ("small_bottle",)
    elif change == "move the obstacle":
        w.set_pose("cubby", w.pose("cubby") * Pose.from_xyz_rpy((0, 0, 0), (0, 0, 90)))
        what = ("cubby",)
    elif change == "remove the obstacle":
        w.remove_instance("cubby")
        what = ("cubby",)
    else:
        kb.update('DELETE { w:world pc:robot ?r } INSERT { w:world pc:robot "single_arm" } '
                  'WHERE { w:world pc:robot ?r }')
        what = ("robot",)
    assert ("unreachable", "small_bottle", "right_arm") not in w.facts()
    assert not w.holds("unreachable", "small_bottle", "right_arm")
    (f,) = w.failures(expired=True)
    assert f.changed == what and f.reason == REASON  # provenance kept
    w.refresh_failures()
    rows = kb.query("""SELECT ?o ?kind WHERE { GRAPH w:failures {
        ?f pc:status "expired" ; pc:arg1 ?o ; pc:reason/pc:kind ?kind } }""").values()
    assert rows == [{"o": "w:small_bottle", "kind": "collision"}]


def test_a_fact_holds_again_when_the_geometry_is_back(kb: KnowledgeBase) -> None:
    w = kb.world
    home = w.pose("small_bottle")
    w.set_pose("small_bottle", home * Pose.from_xyz_rpy((0.1, 0, 0)))
    w.refresh_failures()
    assert kb.query('ASK { GRAPH w:failures { ?f pc:status "expired" ; pc:changed w:small_bottle } }').boolean
    w.set_pose("small_bottle", home)
    w.refresh_failures()
    assert w.holds("unreachable", "small_bottle", "right_arm")
    assert kb.query('ASK { GRAPH w:failures { ?f pc:status "active" } } ').boolean
    assert not kb.query("ASK { GRAPH w:failures { ?f pc:changed ?x } }").boolean


def test_a_failure_must_fit_the_predicate(kb: KnowledgeBase) -> None:
    with pytest.raises(WorldError, match=r"\(unreachable right_arm small_bottle\): right_arm is a lwr_arm, not a "
                                         r"_object"):
        kb.world.add_failure(FailureRecord("unreachable", ("right_arm", "small_bottle"), REASON))
    with pytest.raises(WorldError, match="depends on 'ghost', which is not in the world"):
        kb.world.add_failure(FailureRecord("unreachable", ("small_bottle", "left_arm"), REASON, (), ("ghost",)))
    with pytest.raises(ValueError, match="kind 'oops' must be one of no_ik, collision"):
        FailureReason("oops")


@pytest.mark.parametrize("pose,text", [
    ("0.65 -0.05 0.75 0 0 0", "0.650 -0.050 0.750 0.0 0.0 0.0"),
    ("-0.0001 0.00049 1.2344 0 0 -180", "0.000 0.000 1.234 0.0 0.0 180.0"),
    ("0.1 0.2 0.3 0 0 45.04", "0.100 0.200 0.300 0.0 0.0 45.0"),
])
def test_poses_are_rounded_to_a_millimetre_and_a_tenth_of_a_degree(pose: str, text: str) -> None:
    assert round_pose(Pose.parse(pose)) == text


def test_the_queries_of_the_guide_answer(kb: KnowledgeBase) -> None:
    """Every SPARQL query in docs/failure-facts.md runs; the expired one answers once a fact expired."""
    queries = re.findall(r"```sparql\n(.*?)```", (ROOT / "docs" / "failure-facts.md").read_text(), re.DOTALL)
    assert len(queries) == 5
    answers = [kb.query(q).values() for q in queries]
    why, tried, expired, depends, obstacles = answers
    assert why[0]["kind"] == "collision" and why[0]["obstacle"] == "w:cubby" and why[0]["status"] == "active"
    assert tried == [{"rank": "1", "attempt": "pick_1", "alternative": "grasp ring_180", "kind": "collision",
                      "obstacle": "w:cubby"}]
    assert expired == [] and (depends[0]["x"], depends[0]["y"], depends[0]["z"]) == ("0.65", "-0.05", "0.75")
    assert obstacles == [{"m": "w:right_arm", "obstacle": "w:cubby", "hits": "1"}]
    kb.world.set_pose("cubby", Pose.from_xyz_rpy((0.65, -0.6, 0.75)))
    kb.world.refresh_failures()
    assert [(r["o"], r["changed"]) for r in kb.query(queries[2]).values()] == [("w:small_bottle", "w:cubby")]


def test_the_arm_in_the_way_is_a_term_of_its_own() -> None:
    # a failure of right_arm with left_arm in the way: the record names left_arm as data (pc:blocker),
    # answerable by SPARQL and read back, not only in the sentence
    k = load_kb(use_env=False)
    load_scene(k, ROOT / "scenes" / "pick_and_place_unreachable.yaml")
    why = FailureReason("collision", "collision between right_arm_link4 and left_arm_link5 (left_arm in the way)",
                        ("right_arm_link4", "left_arm_link5"), "", (), "left_arm")
    k.world.add_failure(FailureRecord("unreachable", ("small_bottle", "right_arm"), why, (), ("table",), 1,
                                      "_object.pick", "r1", 0))
    rows = k.query("""SELECT ?m ?blocker WHERE { GRAPH w:failures {
        ?f a pc:Failure ; pc:arg2 ?m ; pc:reason [ pc:blocker ?blocker ] } }""").values()
    assert rows == [{"m": "w:right_arm", "blocker": "w:left_arm"}]
    (f,) = k.world.failures()
    assert f.reason.blocker == "left_arm" and f.reason.obstacle == ""
