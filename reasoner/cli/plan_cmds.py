"""CLI commands of the symbolic layer: ``domain``, ``problem``, ``plan``, ``lint``.

Each is a thin layer over :func:`reasoner.domain.build_task`,
:func:`reasoner.solve.plan_goal` and :func:`reasoner.templates.lint`. Output
goes to stdout as plain text (PDDL, plan steps, lint issues); notes and errors
to stderr. Bad input (unknown scene file, object, predicate) is ``error: ...``
with exit code 1, an unknown planner exits with 2 (a usage error), and "no
plan" prints why and exits with 1.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from kb import KnowledgeBase, Scene, load_scene
from kb.errors import SceneError

from ..domain import build_task
from ..pddl import PLANNERS, format_domain, format_problem
from ..solve import plan_goal
from ..templates import lint as lint_templates
from .common import OntologyOpt, app, fail, handle_errors, open_kb
from .shared_kb import scene_header, url as shared_url

__all__ = ["domain", "lint", "open_scene", "plan", "problem", "scene_goal"]

SceneArg = Annotated[Path, typer.Argument(help="Scene file (YAML), e.g. scenes/pick_and_place.yaml", show_default=False)]
GoalOpt = Annotated[Optional[str], typer.Option("--goal", "-g", help="Goal as a PDDL formula, e.g. "
                                                "'(on small_bottle tray)'; default: the scene's goal.")]
RobotOpt = Annotated[Optional[str], typer.Option("--robot", "-r", help="Robot to use instead of the scene's "
                                                 "(justin, single_arm, ...).")]
NoPruneOpt = Annotated[bool, typer.Option("--no-prune", help="Keep every object, not only the goal-relevant ones.")]
PlannerOpt = Annotated[str, typer.Option("--planner", "-p", help=f"One of: {', '.join(sorted(PLANNERS))}.")]


def open_scene(kb: KnowledgeBase, scene: Path, robot: str | None = None) -> Scene:
    """Load ``scene`` into the kb's world, with ``robot`` replacing the scene's robot if given.

    :raises SceneError: for a missing or malformed scene file (file and line)
    """
    if not scene.is_file():
        raise SceneError("no such scene file", path=scene)
    if shared_url() is not None:  # the world is the server's: the scene gives goal and robot
        return scene_header(kb, scene, robot)
    return load_scene(kb, scene, robot=robot)


def scene_goal(scene: Scene, goal: str | None) -> str:
    """The goal given on the command line, else the scene's.

    :raises SceneError: if there is neither
    """
    if goal:
        return goal
    if scene.goal:
        return scene.goal
    raise SceneError("no goal: give --goal '(...)' or put 'goal:' in the scene file", path=scene.path)


@app.command()
def domain(scene: SceneArg, goal: GoalOpt = None, robot: RobotOpt = None, no_prune: NoPruneOpt = False,
           ontology: OntologyOpt = None) -> None:
    """Print the PDDL domain built from the scene's world (pruned to the goal if one is given)."""
    with handle_errors():
        kb = open_kb(ontology)
        sc = open_scene(kb, scene, robot)
        task = build_task(kb, goal or sc.goal, prune=not no_prune)
    typer.echo(format_domain(task.domain), nl=False)


@app.command()
def problem(scene: SceneArg, goal: GoalOpt = None, robot: RobotOpt = None, no_prune: NoPruneOpt = False,
            ontology: OntologyOpt = None) -> None:
    """Print the PDDL problem: the world's objects and facts, and the goal."""
    with handle_errors():
        kb = open_kb(ontology)
        sc = open_scene(kb, scene, robot)
        task = build_task(kb, scene_goal(sc, goal), prune=not no_prune)
    typer.echo(format_problem(task.problem), nl=False)


@app.command()
def plan(scene: SceneArg, goal: GoalOpt = None, planner: PlannerOpt = "pyperplan", robot: RobotOpt = None,
         no_prune: NoPruneOpt = False, ontology: OntologyOpt = None) -> None:
    """Find a symbolic plan for the goal; print it as the paper writes it. Exit 1 when there is none."""
    if planner not in PLANNERS:
        raise fail(f"unknown planner {planner!r}; valid planners: {', '.join(sorted(PLANNERS))}", 2)
    with handle_errors():
        kb = open_kb(ontology)
        sc = open_scene(kb, scene, robot)
        outcome = plan_goal(kb, scene_goal(sc, goal), planner=planner, prune=not no_prune)
    if not outcome.solved:
        typer.echo(outcome.message, err=True)
        raise typer.Exit(1)
    for step in outcome.steps:
        typer.echo(str(step))
    if not outcome.steps:
        typer.echo(outcome.message, err=True)
    st, times = outcome.task.stats, outcome.times
    note = "; pruned task had no plan, planned on the full one" if "fallback" in times else ""
    typer.echo(f"{planner}: {len(outcome.steps)} steps; domain {times['domain'] * 1000:.0f} ms, "
               f"search {times['search'] * 1000:.0f} ms; objects {st['objects_kept']}/{st['objects_total']} "
               f"kept{note}", err=True)


@app.command()
def lint(ontology: OntologyOpt = None) -> None:
    """Check every action template: header parses, types and predicates exist, body is registered."""
    with handle_errors():
        kb = open_kb(ontology)
        issues = lint_templates(kb)
        n = len(kb.templates())
    for issue in issues:
        typer.echo(str(issue))
    if issues:
        typer.echo(f"{len(issues)} problem(s) in {n} template(s)", err=True)
        raise typer.Exit(1)
    typer.echo(f"ok: {n} templates, {len(kb.predicates())} predicates")
