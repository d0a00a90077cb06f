"""Bad input through the command line: the exact error with file and line (or the option), a non-zero exit,
no traceback, and no file written or changed."""

from __future__ import annotations

import re

import os
from pathlib import Path
from typing import Any

import pytest
import yaml
from cli_run import run

from kb.errors import where

ROOT = Path(__file__).resolve().parent.parent.parent
INPUTS = ROOT / "tests" / "fixtures" / "kb" / "inputs"
CASES = yaml.safe_load((INPUTS / "cases.yaml").read_text(encoding="utf-8"))
PNP = str(ROOT / "scenes" / "pick_and_place.yaml")
NEGATIVE_MASS = INPUTS / "ontology" / "negative_mass"


def _cases(section: str) -> list[Any]:
    return [pytest.param(c, id=c["id"]) for c in CASES[section]]


@pytest.mark.parametrize("case", _cases("scenes"))
def test_bad_scene_exits_1_with_file_and_line(case: dict[str, Any]) -> None:
    path = INPUTS / case["file"]
    _, err = run("plan", str(path), code=1)
    assert err == f"error: {where(path, case['line'])}: {case['error']}\n"


@pytest.mark.parametrize("case", _cases("ontology"))
def test_bad_ontology_value_exits_1_with_file_and_line(case: dict[str, Any]) -> None:
    _, err = run("show", "cup", "--ontology", str(INPUTS / case["folder"]), code=1)
    assert err == f"error: {where(INPUTS / case['file'], case['line'])}: {case['error']}\n"


@pytest.mark.parametrize("case", _cases("meshes"))
def test_a_bad_mesh_exits_1_with_its_shapes_file_and_line(case: dict[str, Any]) -> None:
    _, err = run("show", "cup", "--ontology", str(INPUTS / case["folder"]), code=1)
    expected = case["error"].replace("{inputs}", str(INPUTS.resolve()))
    assert err == f"error: {where(INPUTS / case['file'], case['line'])}: {expected}\n"


@pytest.mark.parametrize("case", _cases("settings"))
def test_a_bad_setting_is_a_usage_error_before_any_work(case: dict[str, Any], tmp_path: Path) -> None:
    world = tmp_path / "world.trig"
    _, err = run("run", PNP, "--set", f"{case['name']}={case['text']}", "--save-world", str(world), code=2)
    assert err == f"error: {case['error']}\n"
    assert list(tmp_path.iterdir()) == []  # nothing ran, nothing was written


@pytest.mark.parametrize("command", [["show", "cup"], ["show", "small_bottle"], ["classes"],
                                     ["query", "ASK { ?s ?p ?o }"], ["plan", PNP], ["domain", PNP]],
                         ids=lambda c: c[0] + ("-cup" if c[-1] == "cup" else ""))
def test_every_command_reports_a_negative_mass(command: list[str]) -> None:
    _, err = run(*command, "--ontology", str(NEGATIVE_MASS), code=1)
    assert err == (f"error: {where(NEGATIVE_MASS / 'cup.ttl', 9)}: p:cup pc:mass: value -0.5 must be positive and "
                   "at most 10000 kg\n")


def test_lint_reports_a_negative_mass_from_the_shapes() -> None:
    """lint validates the files against the SHACL shapes first and reports every violation, with its kind."""
    out, err = run("lint", "--ontology", str(NEGATIVE_MASS), code=1)
    assert out == (f"{where(NEGATIVE_MASS / 'cup.ttl', 9)}: p:cup pc:mass: -0.5 is not a mass: a positive decimal of "
                   "at most 10000 kg [out_of_range]\n")
    assert err == "1 statement(s) do not fit the shapes (kb/shapes/pragmata.ttl)\n"


def test_a_folder_given_as_a_scene() -> None:
    _, err = run("plan", str(INPUTS / "scenes"), code=1)
    assert err == f"error: {where(INPUTS / 'scenes')}: is a folder, not a scene file\n"


def test_a_scene_over_the_size_limit(tmp_path: Path) -> None:
    big = tmp_path / "big.yaml"
    with big.open("wb") as f:
        f.truncate(50 * 1024 * 1024)  # the 50 MB that used to hang PyYAML; sparse, never read
    _, err = run("plan", str(big), code=1)
    assert err == (f"error: {where(big)}: scene file of 52,428,800 bytes is over the limit of 1,048,576 bytes "
                   "(1 MiB; see docs/input-limits.md)\n")


def test_an_update_that_would_write_nan_is_rejected_and_nothing_is_saved(tmp_path: Path) -> None:
    target = tmp_path / "world.ttl"
    _, err = run("query", 'INSERT DATA { w:small_bottle pc:position "nan 0 0" }', "--scene", PNP,
                 "--save", str(target), code=1)
    assert err.startswith("error: SPARQL update rejected, nothing was changed: instance 'small_bottle': ")
    assert not target.exists()


# --- options --------------------------------------------------------------------------------------

@pytest.mark.parametrize("option", ["--seed", "--max-replans"])
def test_negative_counts_are_usage_errors(option: str) -> None:
    _, err = run("run", PNP, option, "-1", code=2)  # refused by the option itself, before anything runs
    text = " ".join(err.replace("│", " ").split())  # (typer drew the message in a box that wraps)
    assert f"Invalid value for '{option}': Input should be greater than or equal to 0" in text


def test_output_paths_are_checked_before_anything_is_loaded(tmp_path: Path) -> None:
    missing = tmp_path / "no" / "such" / "trace.json"
    # the scene does not exist either: the output check comes first, before any work
    _, err = run("run", str(tmp_path / "absent.yaml"), "--trace", str(missing), code=2)
    assert err == f"error: --trace {missing}: folder {missing.parent} does not exist\n"
    _, err = run("run", str(tmp_path / "absent.yaml"), "--save-world", str(tmp_path), code=2)
    assert err == f"error: --save-world {tmp_path}: is a folder; give a file name\n"
    same = tmp_path / "out.json"
    _, err = run("run", PNP, "--trace", str(same), "--save-world", str(same), code=2)
    assert err == "error: --trace and --save-world name the same file; give each its own\n"
    not_folder = tmp_path / "file.txt"
    not_folder.write_text("x")
    _, err = run("query", "INSERT DATA { w:a p:on w:b }", "--save", str(not_folder / "w.ttl"), code=2)
    assert err == f"error: --save {not_folder / 'w.ttl'}: {not_folder} is not a folder\n"


def test_a_failed_run_writes_no_trace_and_leaves_the_saved_world(tmp_path: Path) -> None:
    trace, world = tmp_path / "trace.json", tmp_path / "world.ttl"
    world.write_text("# an earlier world\n")
    bad = INPUTS / "scenes" / "nan_at.yaml"
    _, err = run("run", str(bad), "--trace", str(trace), "--save-world", str(world), code=1)
    assert err.startswith(f"error: {where(bad, 7)}: object 'small_bottle': at: x nan is not a finite number")
    assert not trace.exists() and world.read_text() == "# an earlier world\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["world.ttl"]  # no temp or probe file left


def test_a_run_that_fails_leaves_the_saved_world_as_it_was(tmp_path: Path) -> None:
    world = tmp_path / "world.trig"
    world.write_text("# an earlier world\n")
    # the goal has no plan: the run fails early, after the world was loaded and the save announced
    _, err = run("run", PNP, "--goal", "(on table tray)", "--save-world", str(world), code=1)
    assert f"world not written to {where(world)}: the run failed, and a failed run leaves a saved world as it was" \
        in err
    assert world.read_text() == "# an earlier world\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["world.trig"]


def test_an_update_needs_save() -> None:
    msg = ("error: an UPDATE changes only this run's copy of the knowledge base, which is discarded when pragmata "
           "exits: give --save FILE to keep the world it leaves\n")
    assert run("query", "--update", "INSERT DATA { w:a p:on w:b }", "--scene", PNP, code=2)[1] == msg
    assert run("query", "DELETE WHERE { ?o p:on ?t }", "--scene", PNP, code=2)[1] == msg  # detected as an update


def test_trace_files_keep_an_existing_files_mode_as_saved_worlds_do(tmp_path: Path) -> None:
    from reasoner.cli.run_cmds import _write_json

    old = os.umask(0o027)
    try:
        _write_json(tmp_path / "new.json", {"a": 1})
        assert (tmp_path / "new.json").stat().st_mode & 0o777 == 0o640  # 0o666 less the umask, not mkstemp's 0o600
        (tmp_path / "old.json").write_text("{}")
        os.chmod(tmp_path / "old.json", 0o604)
        _write_json(tmp_path / "old.json", {"a": 2})
        assert (tmp_path / "old.json").stat().st_mode & 0o777 == 0o604
    finally:
        os.umask(old)


# --- warnings ------------------------------------------------------------------------------------------

def test_a_url_import_is_a_warning_on_stderr() -> None:
    out, err = run("classes", "--ontology", str(INPUTS / "ontology" / "imports_url"))
    assert err == (f"warning: {where(INPUTS / 'ontology' / 'imports_url' / 'cup.ttl', 9)}: owl:imports "
                   "<https://example.org/other/handles.owl> is not followed: pragmata loads only the ontology folders "
                   "it is given (the packaged one, PRAGMATA_ONTOLOGY_PATH, --ontology), and none of their files is "
                   "or declares that ontology\n")
    assert "cup" in out
    assert run("classes", "--ontology", str(INPUTS / "ontology" / "imports_local"))[1] == ""


def test_an_overridden_value_is_a_warning_naming_both_files() -> None:
    a, b = INPUTS / "ontology" / "override" / "a", INPUTS / "ontology" / "override" / "b"
    out, err = run("show", "cup", "--ontology", str(a), "--ontology", str(b))
    assert err.splitlines() == [
        f"warning: {where(b / 'cup.ttl', 8)}: p:cup pc:mass: this value overrides the one at "
        f"{where(a / 'cup.ttl', 9)} (the file loaded last wins)",
        f"warning: {where(b / 'cup.ttl', 9)}: p:cup task frame 'cap': this value overrides the one at "
        f"{where(a / 'cup.ttl', 11)} (the file loaded last wins)"]
    assert re.search(r"^  mass +0\.25 ", out, re.M), out


# --- deep hierarchies -------------------------------------------------------------------------------

#: levels of the chain: deeper than Python's recursion limit, so that a command walking the hierarchy by
#: recursion fails (the library's own test, tests/kb/test_kb_inputs.py, walks 3000 levels)
DEPTH = 1500


@pytest.fixture(scope="module")
def chain(tmp_path_factory: pytest.TempPathFactory) -> Path:
    import sys

    sys.path.insert(0, str(ROOT / "tests" / "kb"))
    from test_kb_inputs import write_chain

    return write_chain(tmp_path_factory.mktemp("chain") / "deep", DEPTH)


def test_lint_plan_and_classes_answer_for_a_chain_deeper_than_the_recursion_limit(chain: Path) -> None:
    import sys

    assert DEPTH > sys.getrecursionlimit()
    assert run("lint", "--ontology", str(chain))[0].splitlines()[-1] == "ok: 13 templates, 13 predicates"
    out, _ = run("plan", str(chain / "scene.yaml"), "--ontology", str(chain))
    assert out == "_object.pick bottle right_arm table\n_object.place bottle tray right_arm\n"
    out, _ = run("classes", "--ontology", str(chain))
    lines = out.splitlines()
    deepest = next(line for line in lines if line.endswith("deep_bottle"))
    assert deepest.index("deep_bottle") > 4 * DEPTH  # drawn DEPTH levels deep, without a recursion error
