"""The SHACL shapes of the typed knowledge (kb/shapes/pragmata.ttl): what conforms, what does not and where,
the ranges the readers take from them, and what the OWL declarations let HermiT find."""

from __future__ import annotations

import shutil
from pathlib import Path

import owlready2
import pytest
from kbcases import KB_FIX

from kb import KnowledgeBase, check_owl, limits, load_kb, owl_world
from kb.namespaces import CORE
from kb.knowledge import LITERALS
from kb.ontology import ontology_dirs, ontology_files
from kb.shacl import ShapeViolation, bounds, literal_kinds, validate_files

SHAPES = KB_FIX / "shapes"
ROOT = Path(__file__).resolve().parents[2]
#: what describes a term or a property, or names what is not an entity of the ontology (a body names code; a
#: hand type names the robot it is measured on, whose file imports the hand's)
ANNOTATIONS = {"refinement", "shoulder", "predicate", "forbids", "unless", "obstacleFor", "body", "measuredOn"}


@pytest.fixture(scope="module")
def found() -> list[ShapeViolation]:
    """One validation of the packaged files with the three lab files (distinct class names), the same files
    ``lint --ontology tests/fixtures/kb/shapes`` validates (so the lint test reuses the answer)."""
    return validate_files(ontology_files(ontology_dirs([SHAPES], use_env=False)))


def test_typed_files_conform(found: list[ShapeViolation]) -> None:
    """Every packaged file, and a lab's typed file in its own namespace, fits every shape."""
    lab = (SHAPES / "good" / "lab.ttl").resolve()
    assert [v for v in found if v.file == lab] == []
    assert [v for v in found if v.file is not None and ROOT / "ontology" in v.file.parents] == []
    assert {v.file.parent.name for v in found if v.file is not None} == {"bad", "owl_misuse"}


def test_each_violation_at_its_line_with_its_kind(found: list[ShapeViolation]) -> None:
    bad = (SHAPES / "bad" / "lab.ttl").resolve()
    found = [(v.line, v.kind, v.subject) for v in found if v.file == bad]
    assert found == [
        (12, "out_of_range", "lab:brick pc:mass"),
        (14, "wrong_value_kind", "lab:brick pc:shape pc:offset"),  # a size where a pose belongs
        (15, "unknown_component", "lab:brick pc:taskFrame pc:pose pc:w"),
        (18, "not_a_number", "lab:slab pc:elasticModulus"),  # an xsd:double
        (19, "missing", "lab:slab pc:shape pc:size pc:y"),
        (20, "out_of_range", "lab:slab pc:shape pc:offset pc:yaw"),
        (23, "out_of_range", "lab:ring pc:shape pc:segments"),
        (31, "bad_requirement", "lab:_press.press pc:requires"),  # two things required by one node
        (32, "bad_need", "lab:_press.press pc:needs pc:comparison"),
    ]
    text = {v.line: str(v) for v in validate_files(ontology_files(ontology_dirs([SHAPES], use_env=False)))
            if v.file == bad}
    assert text[12].endswith("lab.ttl:12: lab:brick pc:mass: -2.1 is not a mass: a positive decimal of at most "
                             "10000 kg")
    assert "pc:about is not a comparison: pc:atLeast or pc:atMost" in text[32]


def test_lint_reports_every_violation_before_loading(found: list[ShapeViolation],
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    """All at once, each with its file, line and kind (the loader would stop at the first bad value)."""
    from click.testing import CliRunner

    from reasoner.cli import app

    monkeypatch.delenv("PRAGMATA_ONTOLOGY_PATH", raising=False)
    result = CliRunner().invoke(app, ["lint", "--ontology", str(SHAPES)])
    assert result.exit_code == 1
    lines = [ln for ln in result.stdout.splitlines() if "shapes/bad/lab.ttl:" in ln]
    assert len(lines) == 9 and lines[0].endswith("[out_of_range]") and "lab.ttl:32:" in lines[-1]
    assert "11 statement(s) do not fit the shapes" in result.stderr  # 9 here, 2 in owl_misuse


def test_check_reports_the_shapes_before_running_hermit(found: list[ShapeViolation],
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    """HermiT says whether the ontology is consistent, not where; check first says where (and runs no Java)."""
    from click.testing import CliRunner

    from reasoner.cli import app

    monkeypatch.delenv("PRAGMATA_ONTOLOGY_PATH", raising=False)
    result = CliRunner().invoke(app, ["check", "--ontology", str(SHAPES)])
    assert result.exit_code == 1 and "HermiT" not in result.output
    assert "shapes/owl_misuse/lab.ttl:15: lab:crate pc:taskFrame pc:name: " in result.stdout
    assert result.stderr == "11 statement(s) do not fit the shapes (kb/shapes/pragmata.ttl)\n"


def test_owl_tools_see_properties_with_domains_and_ranges(kb: KnowledgeBase) -> None:
    """The packaged root as an OWL tool reads it: datatype and object properties on the classes; annotation
    properties only for what describes a term or a property."""
    ns = owl_world(kb, include_world=False)
    try:
        core = ns.world.get_namespace(CORE)
        assert isinstance(core.mass, owlready2.DataPropertyClass)
        assert isinstance(core.size, owlready2.ObjectPropertyClass) and core.size.range == [core.Extent]
        assert set(core.size.domain[0].Classes) == {core.Box, core.Rectangle}
        assert core.roll.domain == [core.Pose] and core.requires.range == [core.Requirement]
        assert {p.name for p in ns.world.annotation_properties()} == ANNOTATIONS
    finally:
        ns.world.close()


def test_ranges_come_from_the_shapes() -> None:
    """kb/limits.py states no bound of its own: each is the shape's, and the class literals' checks are the
    value kinds the shapes give their properties."""
    assert bounds("Mass") == (0.0, limits.MAX_MASS, False, True)
    assert bounds("Coordinate") == (-limits.MAX_COORDINATE, limits.MAX_COORDINATE, True, True)
    assert limits.mass(limits.MAX_MASS) == limits.MAX_MASS
    with pytest.raises(ValueError, match="at most 10000 kg"):
        limits.mass(limits.MAX_MASS * 1.001)
    assert literal_kinds()["capacity"] == "Volume" and LITERALS["capacity"] is limits.volume
    assert LITERALS["mass"] is limits.mass and set(LITERALS) == set(literal_kinds())
    with pytest.raises(KeyError, match="no upper bound .* for pcs:Positive"):  # a kind bounded below only
        limits._upper("Positive")


@pytest.mark.skipif(shutil.which(owlready2.JAVA_EXE) is None, reason="HermiT needs Java")
def test_hermit_finds_a_property_used_against_its_range(found: list[ShapeViolation]) -> None:
    """A task frame stated as a pc:Pose: the loader reads it, the shapes refuse its fields, and HermiT finds the
    ontology inconsistent (pc:taskFrame's range pc:TaskFrame is disjoint from pc:Pose). The packaged ontology
    itself stays consistent (tests/kb/test_kb_owl.py)."""
    lab = (SHAPES / "owl_misuse" / "lab.ttl").resolve()
    assert {(v.line, v.kind, v.subject) for v in found if v.file == lab} == {
        (15, "unknown_component", "lab:crate pc:taskFrame pc:name"), (15, "unknown_component", "lab:crate pc:taskFrame pc:pose")}
    misuse = SHAPES / "owl_misuse"
    report = check_owl(load_kb([misuse], use_env=False), include_world=False)
    assert not report.consistent
