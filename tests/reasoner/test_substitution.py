"""Substitution by properties at the planning level: which object stands in for a missing class, which is
refused and why, and that nothing stands in when the class itself is present."""

from __future__ import annotations

from pathlib import Path

import pytest

from kb import KnowledgeBase, load_kb, load_scene
from kb.errors import OntologyError
from kb.substitutes import property_needs
from reasoner.domain import build_task
from reasoner.solve import plan_goal
from reasoner.why import explain_substitutions

ROOT = Path(__file__).resolve().parents[2]
SCENES = ROOT / "scenes"
FIX = ROOT / "tests" / "fixtures" / "reasoner" / "substitution"


def _world(scene: Path, extra: list[Path] | None = None) -> KnowledgeBase:
    k = load_kb(extra or [], use_env=False)
    load_scene(k, scene)
    return k


@pytest.fixture(scope="module")
def stone_kb() -> KnowledgeBase:
    return _world(SCENES / "knock_nail_stone.yaml")


@pytest.fixture(scope="module")
def sponge_kb() -> KnowledgeBase:
    return _world(FIX / "sponge_only.yaml")


def test_the_knock_needs_are_read_from_turtle_with_typed_values(kb: KnowledgeBase) -> None:
    needs = {(n.template, n.parameter, n.prop): (n.comparison, n.value) for n in property_needs(kb)
             if n.template == "_hammer.knock"}
    assert needs == {("_hammer.knock", "?h", "mass"): ("atLeast", 0.3),
                     ("_hammer.knock", "?h", "elasticModulus"): ("atLeast", 1000.0),
                     ("_hammer.knock", "?h", "flatFaceWidth"): ("atLeast", 0.02)}
    lines = {n.prop: n.line for n in property_needs(kb)}
    text = (ROOT / "ontology" / "substitution.ttl").read_text().splitlines()
    for prop, line in lines.items():
        assert f"pc:property pc:{prop}" in text[line - 1]


def test_a_stone_stands_in_for_the_missing_hammer(stone_kb: KnowledgeBase) -> None:
    outcome = plan_goal(stone_kb, "(knocked nail)")
    assert outcome.solved
    assert [str(s) for s in outcome.steps] == ["_object.pick stone right_arm table",
                                               "_hammer.knock stone nail right_arm"]
    (sub,) = [s for s in outcome.task.substitutions if s.template == "_hammer.knock"]
    assert (sub.template, sub.parameter, sub.stands_for, sub.widened_to) == ("_hammer.knock", "?h", "_hammer",
                                                                           "_object")
    assert [c.obj for c in sub.accepted] == ["stone"]
    assert {c.need.prop: c.have for c in sub.accepted[0].checks} == {"mass": 0.73, "elasticModulus": 50000.0,
                                                                     "flatFaceWidth": 0.06}
    # the substituting action takes any _object, guarded by the accepted ones only
    act = outcome.task.domain.action_map["_hammer.knock"]
    assert dict(act.params)["?h"] == "_object"
    guards = {a.args for a in outcome.task.problem.init if a.pred == "_hammer.knock-substitute"}
    assert guards == {("stone",)}


def test_the_sponge_is_refused_naming_the_properties_that_fail(stone_kb: KnowledgeBase,
                                                               sponge_kb: KnowledgeBase) -> None:
    (sub,) = [s for s in build_task(stone_kb, "(knocked nail)").substitutions if s.template == "_hammer.knock"]
    sponge = next(c for c in sub.refused if c.obj == "sponge")
    assert {(c.need.prop, c.kind, c.have) for c in sponge.failing} == {("mass", "too_low", 0.02),
                                                                        ("elasticModulus", "too_low", 0.1)}
    outcome = plan_goal(sponge_kb, "(knocked nail)")
    assert not outcome.solved
    assert [s.accepted for s in outcome.task.substitutions if s.template == "_hammer.knock"] == [()]
    assert "_hammer.knock could reach it but is not available: no _hammer in the world; no substitute" in \
        outcome.message
    assert "sponge (sponge) refused: pc:elasticModulus 0.1 MPa < 1000 MPa; pc:mass 0.02 kg < 0.3 kg" in \
        outcome.message


def test_a_hammer_present_is_used_and_nothing_stands_in(tmp_path: Path) -> None:
    scene = tmp_path / "hammer.yaml"
    scene.write_text((SCENES / "knock_nail_stone.yaml").read_text().replace(
        "  sponge: {class: sponge, on: table, at: {x: 0.65, y: 0.3}}",
        "  hammer: {class: claw_hammer, on: table, at: {x: 0.55, y: 0.3}}"))
    k = _world(scene)
    outcome = plan_goal(k, "(knocked nail)")
    assert [str(s) for s in outcome.steps] == ["_object.pick hammer left_arm table",
                                               "_hammer.knock hammer nail left_arm"]
    assert [s for s in outcome.task.substitutions if s.template == "_hammer.knock"] == []
    assert dict(outcome.task.domain.action_map["_hammer.knock"].params)["?h"] == "_hammer"


def test_why_explains_a_substitution_need_by_need(stone_kb: KnowledgeBase, sponge_kb: KnowledgeBase) -> None:
    text = explain_substitutions(stone_kb, "stone")
    assert "_hammer.knock ?h: the world has no _hammer" in text
    assert "stone (stone): substitutes for _hammer" in text
    assert "ok   pc:mass 0.73 kg >= 0.3 kg [substitution.ttl:" in text
    text = explain_substitutions(sponge_kb, "sponge")
    assert "sponge (sponge): refused" in text
    assert "FAIL pc:elasticModulus 0.1 MPa < 1000 MPa" in text and "ok   pc:flatFaceWidth 0.07 m" in text
    with pytest.raises(Exception, match="no object 'pebble' in the world"):
        explain_substitutions(stone_kb, "pebble")


def test_a_need_on_a_property_pragmata_does_not_read_is_refused_at_its_line() -> None:
    k = load_kb([FIX / "bad_property"], use_env=False)
    with pytest.raises(OntologyError, match=r"needs\.ttl:1[0-9]: template _hammer.knock_heavy: pc:needs compares "
                                            r"property 'weight', which pragmata does not read") as e:
        property_needs(k)
    assert e.value.line is not None and "pc:property pc:weight" in \
        (FIX / "bad_property" / "needs.ttl").read_text().splitlines()[e.value.line - 1]


def test_a_cup_stands_in_for_the_missing_jug() -> None:
    k = _world(SCENES / "pour_from_cup.yaml")
    outcome = plan_goal(k, "(filled bowl water)")
    assert [str(s) for s in outcome.steps] == ["_object.pick cup right_arm table",
                                               "_jug.pour cup bowl water right_arm"]
    sub = next(s for s in outcome.task.substitutions if s.template == "_jug.pour")
    assert (sub.stands_for, sub.widened_to) == ("_jug", "_container")  # (filled ?j ?l) takes a _container
    assert [c.obj for c in sub.accepted] == ["cup"]
    assert {(c.need.prop, c.need.comparison, c.have, c.ok) for c in sub.accepted[0].checks} == {
        ("capacity", "atLeast", 0.3, True), ("mass", "atMost", 0.2, True)}
    (bowl,) = sub.refused
    assert [(c.need.prop, c.kind) for c in bowl.failing] == [("capacity", "missing")]


def test_lint_reports_bad_needs_and_own_classes_that_fail_them() -> None:
    """What ``pragmata lint`` adds for property needs (the rest of lint is tested on its own)."""
    from reasoner.substitution import lint_needs
    from reasoner.templates import load_templates

    k = load_kb([FIX / "bad_property"], use_env=False)
    (bad,) = lint_needs(k, load_templates(k))
    assert bad.kind == "bad_need" and bad.severity == "error"
    assert bad.file is not None and bad.file.name == "needs.ttl" and bad.line is not None
    assert "pc:property pc:weight" in bad.file.read_text().splitlines()[bad.line - 1]
    k = load_kb([FIX / "heavy_need"], use_env=False)
    (warn,) = lint_needs(k, load_templates(k))
    assert (warn.kind, warn.severity, warn.subject) == ("own_class_fails_need", "warning",
                                                        "template _hammer.knock_heavy")
    assert warn.message == "its own class claw_hammer fails pc:mass >= 2 kg: pc:mass 0.6 kg < 2 kg"
