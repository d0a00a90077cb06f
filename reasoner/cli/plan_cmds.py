"""CLI commands of the symbolic layer: ``domain``, ``problem``, ``plan``, ``lint``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from kb import KnowledgeBase, Scene, load_scene
from kb.errors import PragmataError, SceneError

from ..domain import build_task
from ..pddl import PLANNERS, format_domain, format_problem
from ..solve import plan_goal
from ..templates import lint as lint_templates
from .common import OntologyOpt, app, console, console_err, open_kb

SceneArg = Annotated[Path, typer.Argument(help="Scene file (YAML), e.g. scenes/pick_and_place.yaml", show_default=False)]
GoalOpt = Annotated[Optional[str], typer.Option("--goal", "-g", help="Goal as a PDDL formula, e.g. "
                                                "'(on small_bottle tray)'; default: the scene's goal.")]
RobotOpt = Annotated[Optional[str], typer.Option("--robot", "-r", help="Robot to use instead of the scene's "
                                                 "(justin, single_arm, ...).")]
NoPruneOpt = Annotated[bool, typer.Option("--no-prune", help="Keep every object, not only the goal-relevant ones.")]


def open_scene(kb: KnowledgeBase, scene: Path, robot: str | None = None) -> Scene:
    """Load ``scene`` into the kb's world, with ``robot`` replacing the scene's robot if given."""
    if not scene.exists():
        raise SceneError("no such scene file", path=scene)
    return load_scene(kb, scene, robot=robot)


def scene_goal(scene: Scene, goal: str | None) -> str:
    if goal:
        return goal
    if scene.goal:
        return scene.goal
    raise SceneError("no goal: give --goal '(...)' or put 'goal:' in the scene file", path=scene.path)


def _planner_name(planner: str) -> str:
    if planner not in PLANNERS:
        raise PragmataError(f"unknown planner {planner!r}; valid planners: {', '.join(sorted(PLANNERS))}")
    return planner


@app.command()
def domain(scene: SceneArg, goal: GoalOpt = None, robot: RobotOpt = None, no_prune: NoPruneOpt = False,
           ontology: OntologyOpt = None) -> None:
    """Print the PDDL domain built from the scene's world (pruned to the goal if one is given)."""
    kb = open_kb(ontology)
    sc = open_scene(kb, scene, robot)
    task = build_task(kb, goal or sc.goal, prune=not no_prune)
    console.print(format_domain(task.domain), end="", markup=False, soft_wrap=True)


@app.command()
def problem(scene: SceneArg, goal: GoalOpt = None, robot: RobotOpt = None, no_prune: NoPruneOpt = False,
            ontology: OntologyOpt = None) -> None:
    """Print the PDDL problem: the world's objects and facts, and the goal."""
    kb = open_kb(ontology)
    sc = open_scene(kb, scene, robot)
    task = build_task(kb, scene_goal(sc, goal), prune=not no_prune)
    console.print(format_problem(task.problem), end="", markup=False, soft_wrap=True)


@app.command()
def plan(scene: SceneArg, goal: GoalOpt = None,
         planner: Annotated[str, typer.Option("--planner", "-p", help=f"One of: {', '.join(sorted(PLANNERS))}.")]
         = "pyperplan",
         robot: RobotOpt = None, no_prune: NoPruneOpt = False, ontology: OntologyOpt = None) -> None:
    """Find a symbolic plan for the goal; print it as the paper writes it. Exit 1 when there is none."""
    _planner_name(planner)
    kb = open_kb(ontology)
    sc = open_scene(kb, scene, robot)
    outcome = plan_goal(kb, scene_goal(sc, goal), planner=planner, prune=not no_prune)
    if not outcome.solved:
        console_err.print(outcome.message, markup=False, highlight=False, soft_wrap=True)
        raise typer.Exit(1)
    for step in outcome.steps:
        console.print(str(step), markup=False)
    st = outcome.task.stats
    console_err.print(f"[dim]{planner}: {len(outcome.steps)} steps; domain {outcome.times['domain'] * 1000:.0f} ms, "
                      f"search {outcome.times['search'] * 1000:.0f} ms; objects {st['objects_kept']}/"
                      f"{st['objects_total']} kept[/]")


@app.command()
def lint(ontology: OntologyOpt = None) -> None:
    """Check every action template: header parses, types and predicates exist, body is registered."""
    kb = open_kb(ontology)
    issues = lint_templates(kb)
    n = len(kb.templates())
    for issue in issues:
        console.print(str(issue), markup=False, soft_wrap=True)
    if issues:
        console_err.print(f"{len(issues)} problem(s) in {n} template(s)")
        raise typer.Exit(1)
    console.print(f"ok: {n} templates, {len(kb.predicates())} predicates")
