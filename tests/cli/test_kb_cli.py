"""The kb commands of the CLI (query, classes, show, check) through click's CliRunner."""

from __future__ import annotations

import csv
import io
import json
import shutil
from pathlib import Path

import owlready2
import pytest
from click.testing import CliRunner

from kb import load_kb
from reasoner.cli import app, main

ROOT = Path(__file__).resolve().parent.parent.parent
FIX = ROOT / "tests" / "fixtures" / "kb"
PNP = str(ROOT / "scenes" / "pick_and_place.yaml")
WATER = str(FIX / "ontology" / "water_bottle")
CONTAINERS = "SELECT ?c WHERE { ?c rdfs:subClassOf* p:_container } ORDER BY ?c"
needs_java = pytest.mark.skipif(shutil.which(owlready2.JAVA_EXE) is None, reason="HermiT needs Java")


@pytest.fixture(autouse=True)
def _no_env_ontology(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("PRAGMATA_ONTOLOGY_PATH", raising=False)


def run(*args: str, code: int = 0) -> tuple[str, str]:
    res = CliRunner().invoke(app, list(args))
    assert res.exit_code == code, (res.stdout, res.stderr, res.exception)
    return res.stdout, res.stderr


@pytest.mark.parametrize("command", ["query", "classes", "show", "check"])
def test_help(command: str) -> None:
    out, _ = run(command, "--help")
    assert "--ontology" in out and "Usage" in out


# --- query -------------------------------------------------------------------------
def test_query_subclasses_of_container_as_table() -> None:
    out, _ = run("query", CONTAINERS)
    lines = out.splitlines()
    assert lines[0].strip() == "c" and set(lines[1]) == {"-"}
    assert "p:_squeeze_bottle" in lines and "p:_dispenser" in lines and "p:_bowl" in lines and "p:coffee_mug" in lines
    assert lines[-1] == "(17 rows)"


def test_query_from_file_json_and_csv() -> None:
    """The W3C formats: JSON bindings with full IRIs, CSV with CRLF rows (see tests/kb/test_kb_results.py)."""
    out, _ = run("query", "-f", str(FIX / "queries" / "containers.rq"), "--format", "json")
    doc = json.loads(out)
    assert doc["head"]["vars"] == ["c"]
    assert {"c": {"type": "uri", "value": "https://w3id.org/pragmata/object#_dispenser"}} in doc["results"]["bindings"]
    out, _ = run("query", CONTAINERS, "--format", "csv")
    rows = list(csv.reader(io.StringIO(out, newline="")))
    assert rows[0] == ["c"] and ["https://w3id.org/pragmata/object#_squeeze_bottle"] in rows
    raw = CliRunner().invoke(app, ["query", CONTAINERS, "--format", "csv"]).stdout_bytes
    assert raw.startswith(b"c\r\nhttps://") and raw.endswith(b"\r\n")  # CliRunner's .stdout folds CRLF


@pytest.mark.parametrize(("fmt", "marker"), [("xml", "<sparql xmlns=\"http://www.w3.org/2005/sparql-results#\">"),
                                             ("tsv", "?c\n<https://w3id.org/pragmata/object#_bottle>")])
def test_query_xml_and_tsv(fmt: str, marker: str) -> None:
    out, _ = run("query", CONTAINERS, "--format", fmt)
    assert marker in out


def test_query_ask_and_construct_formats() -> None:
    out, _ = run("query", "ASK { p:_bottle rdfs:subClassOf* p:_container }", "--format", "json")
    assert json.loads(out) == {"head": {}, "boolean": True}
    _, err = run("query", "ASK { }", "--format", "csv", code=1)
    assert "error: an ASK result (a boolean) cannot be written as csv; use --format json or xml" in err
    construct = "CONSTRUCT { ?c a owl:Class } WHERE { ?c rdfs:subClassOf p:_container }"
    out, _ = run("query", construct, "--format", "ntriples")
    assert "<https://w3id.org/pragmata/object#_bottle> <http://www.w3.org/1999/02/22-rdf-syntax-ns#type> " \
           "<http://www.w3.org/2002/07/owl#Class> ." in out.splitlines()
    out, _ = run("query", construct, "--format", "turtle")
    assert "p:_bottle a owl:Class ." in out
    _, err = run("query", construct, "--format", "json", code=1)
    assert "use --format turtle or ntriples" in err


def test_query_table_is_aligned_with_a_scene() -> None:
    out, _ = run("query", "SELECT ?o ?t WHERE { ?o p:on ?t } ORDER BY ?o", "--scene", PNP)
    lines = out.splitlines()
    col = lines[0].index("t")
    assert all(line[col - 2:col] == "  " for line in lines[2:-1])
    assert any(line.startswith("w:big_bottle") and line[col:].strip() == "w:tray" for line in lines)


def test_ask_and_construct() -> None:
    assert run("query", "ASK { w:tray p:on w:table }", "--scene", PNP)[0].strip() == "true"
    assert run("query", "ASK { w:tray p:on w:tray }", "--scene", PNP)[0].strip() == "false"
    out, _ = run("query", "CONSTRUCT { ?o p:on ?t } WHERE { ?o p:on ?t }", "--scene", PNP)
    assert "@prefix w:" in out and "w:big_bottle p:on w:tray ." in out


def test_update_and_save(tmp_path: Path) -> None:
    target = tmp_path / "world.ttl"
    out, _ = run("query", "--update", "INSERT DATA { w:small_bottle p:on w:tray }", "--scene", PNP,
                 "--save", str(target))
    assert out.startswith("update done") and "world saved to" in out
    saved = load_kb(use_env=False)
    saved.world.load(target)
    assert saved.world.holds("on", "small_bottle", "tray")
    out, _ = run("query", "DELETE WHERE { ?o p:on ?t }", "--scene", PNP, "--save", str(target))  # detected
    assert out.startswith("update done")


def test_failed_update_exits_1_and_leaves_the_file(tmp_path: Path) -> None:
    target = tmp_path / "world.ttl"
    target.write_text("old\n")
    _, err = run("query", "INSERT DATA { w:x a p:bowl } ; LOAD <file:///nonexistent>", "--scene", PNP,
                 "--save", str(target), code=1)
    assert err.startswith("error: SPARQL update failed, nothing was changed")
    assert target.read_text() == "old\n"


def test_query_syntax_error() -> None:
    _, err = run("query", "SELECT ?x WHERE { ?x foo:bar ?y }", code=1)
    assert "error: SPARQL syntax error at line 1, column 29: undefined prefix 'foo:'" in err
    assert "^" in err


def test_query_usage_errors(tmp_path: Path) -> None:
    _, err = run("query", CONTAINERS, "-f", str(FIX / "queries" / "containers.rq"), code=2)
    assert "not both" in err
    _, err = run("query", "-f", str(tmp_path / "missing.rq"), code=2)
    assert "missing.rq: cannot read query file" in err
    _, err = run("query", "--format", "yaml", CONTAINERS, code=2)
    assert "yaml" in err


# --- classes and show -------------------------------------------------------------
def test_classes_tree() -> None:
    out, _ = run("classes")
    lines = out.splitlines()
    assert "_object * (abstract)" in lines
    assert any(line.endswith("── _squeeze_bottle * (abstract)") for line in lines)
    assert any(line.endswith("── ketchup_bottle") for line in lines)
    kb_line = next(i for i, line in enumerate(lines) if line.endswith("── ketchup_bottle"))
    sq_line = next(i for i, line in enumerate(lines) if line.endswith("── _squeeze_bottle * (abstract)"))
    assert kb_line == sq_line + 1 and lines[kb_line].index("ketchup") > lines[sq_line].index("_squeeze")
    assert "abstract" in lines[-1]


def test_extra_ontology_via_option_and_env(monkeypatch: pytest.MonkeyPatch) -> None:
    assert "water_bottle" not in run("classes")[0]
    assert "── water_bottle" in run("classes", "--ontology", WATER)[0]
    monkeypatch.setenv("PRAGMATA_ONTOLOGY_PATH", WATER)
    out, _ = run("show", "water_bottle")
    assert "class chain: water_bottle -> _bottle -> _container -> _object" in out
    assert "two_finger (8 grasps" in out and "_object.pick" in out


def test_missing_ontology_folder() -> None:
    _, err = run("classes", "--ontology", "/no/such/dir", code=1)
    assert err.strip() == "error: /no/such/dir: ontology folder does not exist (given as an extra folder, --ontology)"


def test_show_class_lists_sources_grasps_frames_templates() -> None:
    out, _ = run("show", "ketchup_bottle")
    assert "class chain: ketchup_bottle -> _squeeze_bottle -> _bottle -> _container -> _object" in out
    assert "servingHeight" in out and "families.ttl:" in out and "(_squeeze_bottle)" in out
    assert "ring_180" in out
    assert "outlet" in out and "fill" in out
    assert "_squeeze_bottle.serve" in out and "inherited from _squeeze_bottle" in out


def test_show_override_marks() -> None:
    out, _ = run("show", "gizmo", "-O", str(FIX / "ontology" / "gadgets"))
    assert "own, overrides _gadget.poke" in out and "overridden by gizmo.poke" in out
    assert "top[poke]" in out  # a tagged grasp


def test_show_instance() -> None:
    out, _ = run("show", "small_bottle", "--scene", PNP)
    assert out.startswith("small_bottle: instance of small_bottle")
    assert "(on small_bottle table)" in out and "pose:" in out


def test_show_unknown_name_suggests() -> None:
    _, err = run("show", "smal_bottle", code=1)
    assert err.strip() == "error: no class or instance named 'smal_bottle' (did you mean 'small_bottle'?)"
    _, err = run("show", "big_botle", "--scene", PNP, code=1)
    assert "did you mean 'big_bottle'?" in err


def test_scene_with_unknown_class() -> None:
    _, err = run("show", "table", "--scene", str(FIX / "scenes" / "unknown_class.yaml"), code=1)
    assert "unknown_class.yaml:6: object 'small_bottle': unknown class 'smal_botle' " \
           "(did you mean 'small_bottle'?)" in err


def test_turtle_error_through_the_cli() -> None:
    _, err = run("classes", "-O", str(FIX / "bad" / "prefix"), code=1)
    assert "bad/prefix/cup.ttl:5: undefined prefix 'rdfs:'" in err


# --- check --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def checked_with_defined() -> tuple[str, str]:
    """``(stdout, stderr)`` of ``check`` over the packaged ontology, the defined classes of ``owl/defined`` and
    the pick-and-place scene: one HermiT run for two tests. That folder only adds classes and axioms (it
    overrides no value, so stderr says nothing but the run), and OWL is monotonic: this whole being consistent
    with no unsatisfiable class means the packaged ontology with the scene is so too."""
    with pytest.MonkeyPatch.context() as mp:
        mp.delenv("PRAGMATA_ONTOLOGY_PATH", raising=False)
        return run("check", "-O", str(FIX / "owl" / "defined"), "--scene", PNP)


@needs_java
def test_check_packaged_ontology_is_consistent(checked_with_defined: tuple[str, str]) -> None:
    out, err = checked_with_defined
    assert out.startswith("HermiT: consistent")
    assert err == "running HermiT over the root ontology and 6 instance(s) ...\n"
    assert "unsatisfiable classes: none" in out and "small_bottle" in out


@needs_java
def test_check_reports_inconsistency() -> None:
    out, _ = run("check", "-O", str(FIX / "owl" / "inconsistent"), "--scene", str(FIX / "scenes" / "glass.yaml"),
                 code=1)
    assert out.startswith("HermiT: INCONSISTENT") and "glass (a glass_bottle)" in out
    out, _ = run("check", "-O", str(FIX / "owl" / "inconsistent"), code=1)
    assert "unsatisfiable classes: glass_bottle" in out


@needs_java
def test_check_reports_inferences(checked_with_defined: tuple[str, str]) -> None:
    out, _ = checked_with_defined
    assert "jug subClassOf _heavy_bottle" in out and "big_bottle a _on_tray" in out


def test_check_without_java(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(owlready2, "JAVA_EXE", "/nonexistent/java")
    _, err = run("check", code=1)
    assert "apt-get install -y default-jre-headless" in err


def test_main_returns_exit_codes(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["query", "ASK { ?s ?p ?o }"]) == 0
    assert capsys.readouterr().out.strip() == "true"
    assert main(["show", "nothing_like_it"]) == 1
    assert "error: no class or instance named 'nothing_like_it'" in capsys.readouterr().err
