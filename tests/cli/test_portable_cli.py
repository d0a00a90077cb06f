"""Portable PDDL of every paper scene: accepted by the ``pddl`` package, solved by pyperplan's and
Fast Downward's own command lines, and each plan maps back and validates (``plan --from-plan``).

One extra world carries a failure guard (``(unreachable small_bottle right_arm)`` in its facts),
so its domain has negative preconditions that the portable form must compile away.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Callable

import pytest
from pddl.parser.domain import DomainParser
from pddl.parser.problem import ProblemParser

from reasoner.pddl.planners import fast_downward_script

from cli_run import run

ROOT = Path(__file__).resolve().parent.parent.parent
GUARDED = ROOT / "tests" / "fixtures" / "reasoner" / "portable" / "unreachable_right.yaml"
SCENES = sorted((ROOT / "scenes").glob("*.yaml")) + [GUARDED]
BIN = Path(sys.executable).parent


def _portable(scene: Path, folder: Path) -> tuple[Path, Path]:
    dom, _ = run("domain", str(scene), "--portable")
    prob, _ = run("problem", str(scene), "--portable")
    (folder / "domain.pddl").write_text(dom)
    (folder / "problem.pddl").write_text(prob)
    return folder / "domain.pddl", folder / "problem.pddl"


def _pyperplan(domain: Path, problem: Path) -> Path:
    exe = BIN / "pyperplan"
    cmd = [str(exe)] if exe.is_file() else [sys.executable, "-m", "pyperplan"]
    # pyperplan's command line breaks ties in the order of Python's string hashes (a plan with the left or
    # the right arm, changing from process to process): fix the hash seed so that its plan is one answer
    proc = subprocess.run([*cmd, "-s", "gbf", "-H", "hff", str(domain), str(problem)], capture_output=True,
                          text=True, cwd=domain.parent, check=False, env={**os.environ, "PYTHONHASHSEED": "0"})
    soln = problem.with_name(problem.name + ".soln")
    assert proc.returncode == 0 and soln.is_file(), proc.stdout + proc.stderr
    return soln


def _fast_downward(domain: Path, problem: Path) -> Path:
    script = fast_downward_script()
    assert script is not None, "up-fast-downward is a dependency"
    plan = domain.parent / "fd-plan.txt"
    proc = subprocess.run([sys.executable, str(script), "--plan-file", str(plan), "--alias", "lama-first",
                           str(domain), str(problem)], capture_output=True, text=True, cwd=domain.parent, check=False)
    assert proc.returncode == 0 and plan.is_file(), proc.stdout[-3000:] + proc.stderr[-3000:]
    return plan


Planned = Callable[[Path, str], tuple[Path, Path, Path]]


@pytest.fixture(scope="module")
def planned(tmp_path_factory: pytest.TempPathFactory) -> Planned:
    """``planned(scene, planner)``: the scene's portable domain and problem files and the plan file that
    ``planner`` (``pyperplan`` or ``fd``) wrote for them, each made once in this module (tests only read them)."""
    files: dict[Path, tuple[Path, Path]] = {}
    plans: dict[tuple[Path, str], Path] = {}

    def get(scene: Path, planner: str) -> tuple[Path, Path, Path]:
        if scene not in files:
            files[scene] = _portable(scene, tmp_path_factory.mktemp(scene.stem))
        if (scene, planner) not in plans:
            plans[scene, planner] = {"pyperplan": _pyperplan, "fd": _fast_downward}[planner](*files[scene])
        return (*files[scene], plans[scene, planner])

    return get


@pytest.mark.parametrize("scene", SCENES, ids=[s.stem for s in SCENES])
def test_portable_pddl_is_accepted_solved_and_maps_back(scene: Path, planned: Planned) -> None:
    domain, problem, _ = planned(scene, "pyperplan")
    pre = [ln for ln in domain.read_text().splitlines() if ln.strip().startswith(":precondition")]
    assert pre and not any("(not " in ln for ln in pre), pre
    assert ":negative-preconditions" not in domain.read_text()
    parsed = DomainParser()(domain.read_text())
    parsed_problem = ProblemParser()(problem.read_text())
    assert parsed.name == "pragmata" and parsed_problem.name == "pragmata-task"
    for name in [t for t in parsed.types] + [a.name for a in parsed.actions]:
        assert not str(name).startswith("_") and "." not in str(name)
    for plan_file in (planned(scene, "pyperplan")[2], planned(scene, "fd")[2]):
        out, err = run("plan", str(scene), "--from-plan", str(plan_file))
        steps = out.splitlines()
        assert steps and all(s.split()[0].startswith("_") for s in steps), out  # templates' own names again
        assert "valid: plan of" in err


def test_guarded_world_compiles_its_negative_preconditions() -> None:
    plain, _ = run("domain", str(GUARDED))
    assert "(not (unreachable ?o ?m))" in plain and ":negative-preconditions" in plain
    port, _ = run("domain", str(GUARDED), "--portable")
    assert "(not-unreachable ?o ?m)" in port and "(not (unreachable" not in port.split("; read a plan")[1]
    prob, _ = run("problem", str(GUARDED), "--portable")
    assert "(not-unreachable small_bottle left_arm)" in prob
    assert "(not-unreachable small_bottle right_arm)" not in prob


def test_name_table_is_in_the_comment_block() -> None:
    out, _ = run("domain", str(ROOT / "scenes" / "pick_and_place.yaml"), "--portable")
    head = [line for line in out.splitlines() if line.startswith(";")]
    assert ";   fc-object-pick = _object.pick" in head and ";   fc-object = _object" in head
    assert "(:action fc-object-pick" in out


def test_from_plan_reads_pragmata_names_comments_and_case(tmp_path: Path) -> None:
    plan = tmp_path / "plan.txt"
    plan.write_text("; found by hand\n(_object.pick small_bottle LEFT_ARM table)\n\n"
                    "(FC-OBJECT-PLACE small_bottle tray left_arm)  ; portable name, upper case\n; cost = 2\n")
    out, _ = run("plan", str(GUARDED), "--from-plan", str(plan))
    assert out.splitlines() == ["_object.pick small_bottle left_arm table", "_object.place small_bottle tray left_arm"]


def test_from_plan_names_the_invalid_step_and_its_line(tmp_path: Path) -> None:
    plan = tmp_path / "plan.txt"
    plan.write_text("; the right arm cannot reach the bottle\n(fc-object-pick small_bottle right_arm table)\n"
                    "(fc-object-place small_bottle tray right_arm)\n")
    _, err = run("plan", str(GUARDED), "--from-plan", str(plan), code=1)
    assert f"{plan}:2: step 1 (_object.pick small_bottle right_arm table): precondition " \
           "(unreachable small_bottle right_arm) is true (the precondition negates it)" in err


def test_from_plan_that_misses_the_goal(tmp_path: Path) -> None:
    plan = tmp_path / "plan.txt"
    plan.write_text("(fc-object-pick small_bottle left_arm table)\n")
    _, err = run("plan", str(GUARDED), "--from-plan", str(plan), code=1)
    assert "the goal atom (on small_bottle tray) is false" in err


@pytest.mark.parametrize(("text", "where", "what"), [
    ("(fc-object-pick small_bottle left_arm table)\nfc-object-place small_bottle tray left_arm\n", ":2:",
     "expected one step"),
    ("(fc-object-pick small_bottle left_arm table)\n(fc-object-place bottle tray left_arm)\n", ":2:",
     "unknown name 'bottle'"),
    ("(fly small_bottle)\n", ":1:", "unknown name 'fly'"),
])
def test_from_plan_bad_lines(text: str, where: str, what: str, tmp_path: Path) -> None:
    plan = tmp_path / "plan.txt"
    plan.write_text(text)
    _, err = run("plan", str(GUARDED), "--from-plan", str(plan), code=1)
    assert f"{plan}{where}" in err and what in err


def test_from_plan_missing_file(tmp_path: Path) -> None:
    _, err = run("plan", str(GUARDED), "--from-plan", str(tmp_path / "nope.txt"), code=1)
    assert "nope.txt: cannot read the plan file" in err


def test_pyperplan_cli_is_installed() -> None:
    assert (BIN / "pyperplan").is_file() or shutil.which("pyperplan")


#: the paper's single-container scenes (serve_ketchup_both's plans are the bottle's or the dispenser's
#: steps, left out for their cost)
PAPER = ("pick_and_place", "serve_ketchup_bottle", "serve_ketchup_dispenser", "cut_ribbon")


@pytest.mark.parametrize("planner", ["fd", "pyperplan"])
@pytest.mark.parametrize("name", PAPER)
def test_run_grounds_another_planners_plan(name: str, planner: str, tmp_path: Path, planned: Planned) -> None:
    """``run --from-plan`` grounds the external plan's own steps for the paper's scenes and both planners (a
    pyperplan plan with the same steps as Fast Downward's is grounded by Fast Downward's case, and a plan with
    pragmata's own steps by ``pragmata run`` itself); one of them is executed in physics."""
    import json

    scene = ROOT / "scenes" / f"{name}.yaml"
    _, _, plan_file = planned(scene, planner)
    given, _ = run("plan", str(scene), "--from-plan", str(plan_file))
    if planner == "pyperplan" and given == run("plan", str(scene), "--from-plan", str(planned(scene, "fd")[2]))[0]:
        return  # the same steps as Fast Downward's plan: grounding them again would prove nothing new
    if (name, planner) != ("pick_and_place", "fd") and given == run("plan", str(scene))[0]:
        return  # pragmata's own plan: grounding it is what ``pragmata run`` of the scene does (the task scripts)
    trace = tmp_path / "trace.json"
    execute = [] if (name, planner) == ("pick_and_place", "fd") else ["--no-execute"]
    out, err = run("run", str(scene), "--from-plan", str(plan_file), "--trace", str(trace), *execute)
    assert f"plan read from {plan_file}" in err and out.rstrip().splitlines()[-1].startswith("success: ")
    data = json.loads(trace.read_text())
    first = data["plans"][0]
    assert first["steps"] == given.splitlines()  # the first plan grounded is the file's
    # where geometry refused it (FD's ribbon cut holds the shear with the other hands), the failure was
    # written as a fact and pragmata's planner found the plan that worked, as with its own plans
    assert first["result"] == "success" or first["failure"]["fact"].startswith("(unreachable ")
    assert bool(data["execution"]) == (not execute)  # executed in physics where asked


def test_run_from_plan_writes_the_failure_and_replans(tmp_path: Path) -> None:
    """A given plan that geometry refuses is handled like pragmata's own: the fact is written, then a replan."""
    import json

    scene = ROOT / "scenes" / "pick_and_place_unreachable.yaml"
    plan = tmp_path / "plan.txt"
    plan.write_text("; the right arm, which cannot reach the bottle in this scene\n"
                    "(fc-object-pick small_bottle right_arm table)\n(fc-object-place small_bottle tray right_arm)\n")
    trace = tmp_path / "trace.json"
    out, err = run("run", str(scene), "--from-plan", str(plan), "--trace", str(trace), "--no-execute")
    plans = json.loads(trace.read_text())["plans"]
    assert plans[0]["steps"] == ["_object.pick small_bottle right_arm table", "_object.place small_bottle tray right_arm"]
    assert plans[0]["result"] == "failed" and plans[0]["failure"]["fact"] == "(unreachable small_bottle right_arm)"
    assert plans[-1]["result"] == "success" and "right_arm" not in " ".join(plans[-1]["steps"])
    assert out.rstrip().splitlines()[-1].startswith("success: ")


def test_run_refuses_an_invalid_plan_file_before_any_simulation(tmp_path: Path) -> None:
    plan = tmp_path / "plan.txt"
    plan.write_text("(fc-object-pick small_bottle right_arm table)\n")
    _, err = run("run", str(GUARDED), "--from-plan", str(plan), code=1)
    assert f"{plan}:1: step 1 (_object.pick small_bottle right_arm table): precondition " in err
    assert "planning" not in err  # refused before the run planned or grounded anything
