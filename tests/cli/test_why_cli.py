"""``pragmata why``: a saved world's failure facts explained from SPARQL, and one attempt of a trace."""

from __future__ import annotations

from pathlib import Path

import pytest
from cli_run import run

from kb import load_kb, load_scene
from kb.errors import PragmataError
from reasoner.why import QUERIES

ROOT = Path(__file__).resolve().parent.parent.parent
UNREACHABLE = str(ROOT / "scenes" / "pick_and_place_unreachable.yaml")


@pytest.fixture(scope="module")
def saved(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    folder = tmp_path_factory.mktemp("why")
    trace, world = folder / "trace.json", folder / "world.trig"
    run("run", UNREACHABLE, "--seed", "0", "--no-execute", "--trace", str(trace), "--save-world", str(world))
    return world, trace


def test_why_names_the_cubby_the_attempts_the_validity_and_the_new_plan(saved: tuple[Path, Path]) -> None:
    world, _ = saved
    out, _ = run("why", str(world), "(unreachable small_bottle right_arm)")
    lines = out.splitlines()
    assert lines[0] == "(unreachable small_bottle right_arm) — expired"  # the bottle has moved to the tray since
    assert "step 1 (_object.pick) failed after 8 alternative(s)" in lines[1]
    assert "why: collision between right_arm_" in out and "(obstacle cubby)" in out
    assert "    1. pick_1 grasp ring_180: failed at plan_to: collision with cubby" in out
    assert "still valid: no — expired: small_bottle changed since" in out
    assert "the plan it changed to (executed by the same run): _object.pick small_bottle left_arm table" in out


def test_why_for_one_attempt_of_the_trace(saved: tuple[Path, Path]) -> None:
    _, trace = saved
    out, _ = run("why", str(trace), "--attempt", "pick_1")
    assert out.startswith("pick_1: plan 1 (failed), step 1: _object.pick small_bottle right_arm table\n")
    assert "  tried: grasp ring_180" in out and "cubby" in out and "  executed: no" in out
    assert "wrote (unreachable small_bottle right_arm)" in out
    _, err = run("why", str(trace), "--attempt", "place_99", code=1)
    assert "no attempt 'place_99'" in err and "place_1" in err


def test_why_refuses_what_it_cannot_answer(saved: tuple[Path, Path]) -> None:
    world, trace = saved
    _, err = run("why", str(world), "(obstructs cubby)", code=1)
    assert "no failure fact matching (obstructs cubby)" in err and "(unreachable small_bottle right_arm)" in err
    _, err = run("why", str(trace), code=2)
    assert "--attempt" in err


@pytest.mark.parametrize("fact, message", [
    ("(((", "fact '(((': column 2: unexpected '('; a fact is one '(predicate arg ...)' without nested parentheses"),
    ("unreachable", "fact 'unreachable': column 1: a fact starts with '(' as in '(unreachable small_bottle right_arm)'"),
    ("()", "fact '()': column 3: no predicate; a fact is '(predicate arg ...)'"),
])
def test_why_refuses_a_malformed_fact_instead_of_listing_every_fact(saved: tuple[Path, Path], fact: str,
                                                                   message: str) -> None:
    from reasoner.why import fact_pattern

    with pytest.raises(PragmataError) as err:
        fact_pattern(fact)
    assert str(err.value) == message
    world, _ = saved
    out, err_text = run("why", str(world), fact, code=1)
    assert err_text == f"error: {message}\n" and out == ""
    assert run("why", str(world), "(unreachable small_bottle")[0].startswith("(unreachable small_bottle right_arm)")


def test_the_documented_queries_run_on_the_saved_world(saved: tuple[Path, Path]) -> None:
    world, _ = saved
    kb = load_kb(use_env=False)
    load_scene(kb, world)
    rows = kb.query(QUERIES["facts"]).values()
    assert [(r["pred"], r["a1"], r["obstacle"]) for r in rows] == [("p:unreachable", "w:small_bottle", "w:cubby")]
    doc = (ROOT / "docs" / "closing-the-loop.md").read_text()
    for q in QUERIES.values():  # the docs show the queries as they are run
        assert q in doc
