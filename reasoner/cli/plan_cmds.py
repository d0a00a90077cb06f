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
from typing import Annotated, Callable, Optional

import typer

from kb import KnowledgeBase, Scene, load_scene
from kb.errors import SceneError

from .common import OntologyOpt, SceneOpt, app, fail, handle_errors, open_kb
from .shared_kb import scene_header, url as shared_url

# The reasoner (PDDL parser, planners) is imported inside each command, so that
# the commands that do not need it start fast.

__all__ = ["domain", "lint", "open_scene", "plan", "problem", "scene_goal"]

SceneArg = Annotated[Path, typer.Argument(help="Scene file (YAML), e.g. scenes/pick_and_place.yaml", show_default=False)]
GoalOpt = Annotated[Optional[str], typer.Option("--goal", "-g", help="Goal as a PDDL formula, e.g. "
                                                "'(on small_bottle tray)'; default: the scene's goal.")]
RobotOpt = Annotated[Optional[str], typer.Option("--robot", "-r", help="Robot to use instead of the scene's "
                                                 "(justin, single_arm, ...).")]
NoPruneOpt = Annotated[bool, typer.Option("--no-prune", help="Keep every object, not only the goal-relevant ones.")]
PlannerOpt = Annotated[str, typer.Option("--planner", "-p", help="pyperplan, fd, or a planner an installed package "
                                         "adds ('pragmata lint' lists them).")]
PortableOpt = Annotated[bool, typer.Option("--portable", help="Legal PDDL names and no negative preconditions, for "
                                           "any planner; the name mapping is in a comment block.")]
FromPlanOpt = Annotated[Optional[Path], typer.Option("--from-plan", help="Read a plan written by an external planner "
                                                     "(portable or pragmata names), validate it and print it.",
                                                     show_default=False)]


def open_scene(kb: KnowledgeBase, scene: Path, robot: str | None = None) -> Scene:
    """Load ``scene`` into the kb's world, with ``robot`` replacing the scene's robot if given.

    :raises SceneError: for a missing or malformed scene file (file and line)
    """
    if not scene.exists():  # a folder, a binary or a huge file: load_scene says which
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
           portable: PortableOpt = False, ontology: OntologyOpt = None) -> None:
    """Print the PDDL domain built from the scene's world (pruned to the goal if one is given)."""
    from ..domain import build_task
    from ..pddl import format_domain, format_portable_domain, portable_task

    with handle_errors():
        kb = open_kb(ontology)
        sc = open_scene(kb, scene, robot)
        task = build_task(kb, goal or sc.goal, prune=not no_prune)
        text = (format_portable_domain(portable_task(task.domain, task.problem, source=str(scene))) if portable
                else format_domain(task.domain))
    typer.echo(text, nl=False)


@app.command()
def problem(scene: SceneArg, goal: GoalOpt = None, robot: RobotOpt = None, no_prune: NoPruneOpt = False,
            portable: PortableOpt = False, ontology: OntologyOpt = None) -> None:
    """Print the PDDL problem: the world's objects and facts, and the goal."""
    from ..domain import build_task
    from ..pddl import format_portable_problem, format_problem, portable_task

    with handle_errors():
        kb = open_kb(ontology)
        sc = open_scene(kb, scene, robot)
        task = build_task(kb, scene_goal(sc, goal), prune=not no_prune)
        text = (format_portable_problem(portable_task(task.domain, task.problem, source=str(scene))) if portable
                else format_problem(task.problem))
    typer.echo(text, nl=False)


@app.command()
def plan(scene: SceneArg, goal: GoalOpt = None, planner: PlannerOpt = "pyperplan", robot: RobotOpt = None,
         no_prune: NoPruneOpt = False, from_plan: FromPlanOpt = None, ontology: OntologyOpt = None) -> None:
    """Find a symbolic plan for the goal; print it as the paper writes it. Exit 1 when there is none.

    With --from-plan FILE, read the plan from FILE instead (an external planner's output), check it
    against the domain and problem, and print it in pragmata's names; exit 1 at the first invalid step.
    """
    if from_plan is not None:
        from .plan_file import check_plan_file

        check_plan_file(scene, from_plan, goal=goal, robot=robot, ontology=ontology)
        return
    from ..pddl.planners import PLANNERS

    if planner not in PLANNERS:
        raise fail(f"unknown planner {planner!r}; valid planners: {', '.join(sorted(PLANNERS))}", 2)
    from ..solve import plan_goal

    with handle_errors():
        kb = open_kb(ontology)
        sc = open_scene(kb, scene, robot)
        from ..requirements import require_ok

        require_ok(kb)  # what the templates need of the world's classes, before planning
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
def lint(ontology: OntologyOpt = None, scene: SceneOpt = None) -> None:
    """Check every action template (header, types, predicates, body) and what it requires of the classes
    that can bind its parameters; list the bodies and planners and where they come from."""
    from ..templates import lint as lint_templates

    with handle_errors():
        kb = open_kb(ontology, scene)
        issues = lint_templates(kb, world=scene is not None)
        n = len(kb.templates())
    for issue in issues:
        typer.echo(str(issue))
    for line in plugin_lines():
        typer.echo(line)
    errors = [i for i in issues if i.severity == "error"]
    if errors:
        typer.echo(f"{len(errors)} problem(s) in {n} template(s)", err=True)
        raise typer.Exit(1)
    typer.echo(f"ok: {n} templates, {len(kb.predicates())} predicates")


def plugin_lines() -> list[str]:
    """``bodies: ...`` and ``planners: ...``, each name with the distribution it comes from, and broken plugins."""
    from grounding.bodies import BODIES, origin, registered

    from ..pddl.planners import PLANNERS

    def named(names: list[str], where: Callable[[str], str]) -> str:
        return ", ".join(n if where(n) == "pragmata" else f"{n} ({where(n)})" for n in names)

    lines = [f"bodies: {named(registered(), origin)}", f"planners: {named(sorted(PLANNERS), PLANNERS.origin)}"]
    for p in [*BODIES.problems, *PLANNERS.problems]:
        lines.append(f"warning: entry point {p.name!r} of {p.dist} ({p.group}): {p.reason}")
    return lines
