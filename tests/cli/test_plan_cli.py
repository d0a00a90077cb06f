"""The plan commands of the CLI (domain, problem, plan, lint) through click's CliRunner."""

from __future__ import annotations

from pathlib import Path

import pytest
from cli_run import run

from reasoner.cli import app, main
from reasoner.pddl import parse_domain, parse_problem

ROOT = Path(__file__).resolve().parent.parent.parent
FIX = ROOT / "tests" / "fixtures" / "reasoner"
PNP = str(ROOT / "scenes" / "pick_and_place.yaml")
DISPENSER = str(ROOT / "scenes" / "serve_ketchup_dispenser.yaml")
BOTH = str(FIX / "scenes" / "serve_ketchup_both.yaml")
PAPER_PLAN = "_object.pick small_bottle right_arm table\n_object.place small_bottle tray right_arm\n"


@pytest.mark.parametrize("planner", ["pyperplan", "fd"])
def test_plan_paper_pick_and_place(planner: str) -> None:
    out, err = run("plan", PNP, "--planner", planner)
    assert out == PAPER_PLAN
    assert err.startswith(f"{planner}: 2 steps; domain ") and "objects 5/6 kept" in err


def test_plan_through_main(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", PNP, "-p", "fd"]) == 0
    assert capsys.readouterr().out == PAPER_PLAN


def test_plan_single_arm_uses_the_bottle() -> None:
    out, _ = run("plan", BOTH, "--robot", "single_arm")
    assert out == "_object.pick ketchup_bottle arm table\n_squeeze_bottle.serve ketchup_bottle bowl ketchup arm\n"


def test_domain_offers_both_serves() -> None:
    out, _ = run("domain", BOTH)
    dom = parse_domain(out)
    assert {"_dispenser.serve", "_squeeze_bottle.serve"} <= {a.name for a in dom.actions}


def test_problem_parses_against_the_domain() -> None:
    dom = parse_domain(run("domain", PNP, "--no-prune")[0])
    out, _ = run("problem", PNP, "--goal", "(on small_bottle tray)", "--no-prune")
    prob = parse_problem(out, domain=dom)
    assert {o for o, _ in prob.objects} == {"table", "tray", "big_bottle", "small_bottle", "left_arm", "right_arm"}
    assert str(prob.goal) == "(and (on small_bottle tray))"


def test_override_ontology_option() -> None:
    out, _ = run("plan", str(FIX / "override" / "glass_and_bottle.yaml"), "-O", str(FIX / "override"))
    assert "_fragile.pick glass" in out and "_object.pick small_bottle" in out


@pytest.mark.parametrize(("scene", "robot", "lines"), [
    (DISPENSER, "single_arm", ["no plan: no sequence of actions reaches the goal (filled bowl ketchup) from the "
                               "current world", "  no action in the domain reaches it",
                               "  _dispenser.serve could reach it but is not available: _dispenser.serve needs 2 "
                               "manipulators; single_arm has 1 (arm)",
                               "  _jug.pour could reach it but is not available: no _jug in the world; no substitute "
                               "(bowl (bowl) refused: bowl states no pc:capacity (needs >= 0.15 l); ketchup_dispenser "
                               "(ketchup_dispenser) refused: ketchup_dispenser states no pc:capacity (needs >= 0.15 l); "
                               "pc:mass 3 kg > 1.5 kg)",
                               "  _squeeze_bottle.serve could reach it but is not available: no _squeeze_bottle in "
                               "the world"]),
    (str(ROOT / "scenes" / "cut_ribbon.yaml"), "single_arm",
     ["no plan: no sequence of actions reaches the goal (cut ribbon) from the current world",
      "  no action in the domain reaches it",
      "  _shear.cut could reach it but is not available: _shear.cut needs 2 manipulators; single_arm has 1 (arm)"]),
], ids=["dispenser", "cut"])
def test_no_plan_single_arm(scene: str, robot: str, lines: list[str]) -> None:
    out, err = run("plan", scene, "--robot", robot, code=1)
    assert out == ""
    assert err.splitlines() == lines


@pytest.mark.parametrize("planner", ["pyperplan", "fd"])
def test_unreachable_goal(planner: str) -> None:
    out, err = run("plan", PNP, "-p", planner, "--goal", "(and (bound small_bottle right_arm) "
                   "(bound big_bottle right_arm))", code=1)
    assert out == ""
    assert err.startswith("no plan: no sequence of actions reaches the goal (and (bound small_bottle right_arm) "
                          "(bound big_bottle right_arm)) from the current world\n")
    assert "actions that could make it true: _object.pick" in err


@pytest.mark.parametrize("goal", ["(on small_bottle table)", "(and)", "(not (bound small_bottle left_arm))"])
@pytest.mark.parametrize("planner", ["pyperplan", "fd"])
def test_goal_that_holds_already_is_the_empty_plan(goal: str, planner: str) -> None:
    out, err = run("plan", PNP, "-p", planner, "--goal", goal)
    assert out == ""
    assert err.startswith(f"the goal holds already\n{planner}: 0 steps;")


@pytest.mark.parametrize(("goal", "expected"), [
    ("(on small_botle tray)", "error: goal: line 1, column 1: goal (on small_botle tray): undeclared object "
                              "'small_botle' (did you mean 'small_bottle'?)"),
    ("(onn small_bottle tray)", "error: goal: line 1, column 1: goal (onn small_bottle tray): undeclared predicate "
                                "'onn' (did you mean 'on'?)"),
    ("(and (on small_bottle tray)\n  (on big_bottle trey))",
     "error: goal: line 2, column 3: goal (on big_bottle trey): undeclared object 'trey' (did you mean 'tray'?)"),
    ("(on small_bottle right_arm)", "error: goal: line 1, column 1: goal (on small_bottle right_arm): 'right_arm' "
                                    "is a 'lwr_arm', but 'on' expects '_surface' there"),
    ("(on small_bottle tray", "error: goal: line 1, column 1: '(' is never closed (1 unclosed)"),
    ("(on small_bottle)", "error: goal: line 1, column 1: goal (on small_bottle): predicate 'on' takes 2 "
                          "argument(s), got 1"),
], ids=["object", "predicate", "position", "type", "syntax", "arity"])
@pytest.mark.parametrize("command", ["plan", "problem", "domain"])
def test_bad_goal(command: str, goal: str, expected: str) -> None:
    out, err = run(command, PNP, "--goal", goal, code=1)
    assert out == ""
    assert err.splitlines()[0] == expected


def test_unknown_planner_lists_valid_ones() -> None:
    _, err = run("plan", PNP, "--planner", "ff", code=2)
    assert err == "error: unknown planner 'ff'; valid planners: fd, pyperplan\n"


def test_missing_scene_file(tmp_path: Path) -> None:
    missing = tmp_path / "nope.yaml"
    for command in ("plan", "domain", "problem"):
        _, err = run(command, str(missing), code=1)
        assert err == f"error: {missing}: no such scene file\n"


def test_unknown_robot() -> None:
    _, err = run("plan", PNP, "--robot", "single_armm", code=1)
    assert "unknown robot 'single_armm' (did you mean 'single_arm'?)" in err


def test_scene_without_goal(tmp_path: Path) -> None:
    scene = tmp_path / "no_goal.yaml"
    scene.write_text("robot: justin\nobjects:\n  table: {class: table, pose: {x: 0.85, y: 0, z: 0}}\n")
    _, err = run("plan", str(scene), code=1)
    assert "no goal: give --goal '(...)' or put 'goal:' in the scene file" in err
    out, _ = run("domain", str(scene))
    assert "(:action _object.pick" in out


def test_lint_packaged_ontology_is_clean() -> None:
    out, _ = run("lint")
    assert out == ("bodies: dispenser.serve, hammer.knock, jug.pour, object.pick, object.place, shear.cut, squeeze_bottle.serve\n"
                   "planners: fd, pyperplan\nok: 13 templates, 13 predicates\n")


def test_lint_reports_every_bad_header() -> None:
    bad = FIX / "lint" / "bad"
    out, err = run("lint", "--ontology", str(bad), code=1)
    lines = [x for x in out.splitlines() if not x.startswith(("bodies: ", "planners: "))]
    files = sorted(p.name for p in bad.glob("*.ttl"))
    assert len(lines) == len(files)
    for name, line in zip(files, lines):
        assert f"{name}:" in line.split(": ", 1)[0]
    assert any("unbalanced.ttl:12: template _object.lint_unbalanced: header does not parse" in x for x in lines)
    assert any("unknown_body.ttl:9: template _object.lint_body: unknown template body 'object.pik'; registered "
               "bodies: dispenser.serve, hammer.knock, jug.pour, object.pick, object.place, shear.cut, squeeze_bottle.serve" in x
               for x in lines)
    assert err == f"{len(files)} problem(s) in 21 template(s)\n"


def test_plan_with_a_bad_ontology_names_file_and_line() -> None:
    _, err = run("plan", PNP, "-O", str(FIX / "lint" / "bad"), code=1)
    assert err.startswith("error: ") and ".ttl:" in err and "template _object.lint_" in err
