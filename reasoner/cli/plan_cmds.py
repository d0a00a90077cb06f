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
from typing import Any, Callable, TypeVar

import click

from kb import KnowledgeBase, Scene, load_scene
from kb.errors import PragmataError, SceneError
from kb.physical import CONTACT_TOLERANCE

from .common import PATH, app, echo, fail, handle_errors, ontology_option, open_kb, scene_option, tolerance_option
from .shared_kb import scene_header, url as shared_url

# The reasoner (PDDL parser, planners) is imported inside each command, so that
# the commands that do not need it start fast.

__all__ = ["domain", "goal_option", "lint", "open_scene", "plan", "planner_option", "problem", "robot_option",
           "scene_argument", "scene_goal"]

F = TypeVar("F", bound=Callable[..., Any])

scene_argument = click.argument("scene", type=PATH, help="Scene file (YAML), e.g. scenes/pick_and_place.yaml")
goal_option = click.option("--goal", "-g", help="Goal as a PDDL formula, e.g. '(on small_bottle tray)'; default: the "
                           "scene's goal.")
robot_option = click.option("--robot", "-r", help="Robot to use instead of the scene's (justin, single_arm, ...).")
_no_prune_option = click.option("--no-prune", is_flag=True, help="Keep every object, not only the goal-relevant ones.")
planner_option = click.option("--planner", "-p", default="pyperplan", help="pyperplan, fd, or a planner an installed "
                              "package adds ('pragmata lint' lists them).")
_portable_option = click.option("--portable", is_flag=True, help="Legal PDDL names and no negative preconditions, for "
                                "any planner; the name mapping is in a comment block.")
_from_plan_option = click.option("--from-plan", type=PATH, help="Read a plan written by an external planner (portable "
                                 "or pragmata names), validate it and print it.")


def _pddl_options(f: F) -> F:
    """SCENE, --goal, --robot, --no-prune, --portable and --ontology of ``domain`` and ``problem``."""
    for decorate in (ontology_option, _portable_option, _no_prune_option, robot_option, goal_option, scene_argument):
        f = decorate(f)
    return f


def open_scene(kb: KnowledgeBase, scene: Path, robot: str | None = None, *,
               contact_tolerance: float = CONTACT_TOLERANCE, seed: int = 0) -> Scene:
    """Load ``scene`` into the kb's world, with ``robot`` replacing the scene's robot if given, and check
    that it is physically possible (:mod:`kb.physical`, within ``contact_tolerance`` metres); a scene
    with a ``layout`` draws it from ``seed``.

    :raises SceneError: for a missing or malformed scene file (file and line)
    """
    if not scene.exists():  # a folder, a binary or a huge file: load_scene says which
        raise SceneError("no such scene file", path=scene)
    if shared_url() is not None:  # the world is the server's: the scene gives goal and robot
        return scene_header(kb, scene, robot)
    return load_scene(kb, scene, robot=robot, contact_tolerance=contact_tolerance, seed=seed)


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
@_pddl_options
def domain(scene: Path, goal: str | None, robot: str | None, no_prune: bool, portable: bool,
           ontology: tuple[Path, ...]) -> None:
    """Print the PDDL domain built from the scene's world (pruned to the goal if one is given)."""
    from ..domain import build_task
    from ..pddl import format_domain, format_portable_domain, portable_task

    with handle_errors():
        kb = open_kb(ontology)
        sc = open_scene(kb, scene, robot)
        task = build_task(kb, goal or sc.goal, prune=not no_prune)
        text = (format_portable_domain(portable_task(task.domain, task.problem, source=str(scene))) if portable
                else format_domain(task.domain))
    echo(text, nl=False)


@app.command()
@_pddl_options
def problem(scene: Path, goal: str | None, robot: str | None, no_prune: bool, portable: bool,
            ontology: tuple[Path, ...]) -> None:
    """Print the PDDL problem: the world's objects and facts, and the goal."""
    from ..domain import build_task
    from ..pddl import format_portable_problem, format_problem, portable_task

    with handle_errors():
        kb = open_kb(ontology)
        sc = open_scene(kb, scene, robot)
        task = build_task(kb, scene_goal(sc, goal), prune=not no_prune)
        text = (format_portable_problem(portable_task(task.domain, task.problem, source=str(scene))) if portable
                else format_problem(task.problem))
    echo(text, nl=False)


@app.command()
@scene_argument
@goal_option
@planner_option
@robot_option
@_no_prune_option
@_from_plan_option
@tolerance_option
@ontology_option
def plan(scene: Path, goal: str | None, planner: str, robot: str | None, no_prune: bool, from_plan: Path | None,
         contact_tolerance: float, ontology: tuple[Path, ...]) -> None:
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
        sc = open_scene(kb, scene, robot, contact_tolerance=contact_tolerance)
        from ..requirements import require_ok

        require_ok(kb)  # what the templates need of the world's classes, before planning
        outcome = plan_goal(kb, scene_goal(sc, goal), planner=planner, prune=not no_prune)
    if not outcome.solved:
        echo(outcome.message, err=True)
        raise click.exceptions.Exit(1)
    for step in outcome.steps:
        echo(str(step))
    used = {s.template for s in outcome.steps}
    for sub in outcome.task.substitutions:  # the reason for a substitute, as a plan-file comment
        if sub.template in used:
            echo("\n".join(f"; {line}" for line in sub.lines() if "refused" not in line))
    if not outcome.steps:
        echo(outcome.message, err=True)
    st, times = outcome.task.stats, outcome.times
    note = "; pruned task had no plan, planned on the full one" if "fallback" in times else ""
    echo(f"{planner}: {len(outcome.steps)} steps; domain {times['domain'] * 1000:.0f} ms, "
               f"search {times['search'] * 1000:.0f} ms; objects {st['objects_kept']}/{st['objects_total']} "
               f"kept{note}", err=True)


@app.command()
@ontology_option
@scene_option
@tolerance_option
def lint(ontology: tuple[Path, ...], scene: Path | None, contact_tolerance: float) -> None:
    """Check every action template (header, types, predicates, body) and what it requires of the classes
    that can bind its parameters; with a scene, also every object no hand of its robot can hold;
    list the bodies and planners and where they come from."""
    from ..fit import check_fit
    from ..templates import lint as lint_templates, shape_issues

    with handle_errors():
        shaped = shape_issues(list(ontology))  # every violation at once: the loader stops at the first
        try:
            kb = open_kb(ontology)
        except PragmataError:
            if not shaped:
                raise
            for issue in shaped:
                echo(str(issue))
            echo(f"{len(shaped)} statement(s) do not fit the shapes (kb/shapes/pragmata.ttl)", err=True)
            raise click.exceptions.Exit(1) from None
        sc = open_scene(kb, scene, contact_tolerance=contact_tolerance) if scene is not None else None
        issues = shaped + lint_templates(kb, world=scene is not None)
        if sc is not None:
            issues += check_fit(kb, sc.goal or "")
        n = len(kb.templates())
    for issue in issues:
        echo(str(issue))
    for line in plugin_lines():
        echo(line)
    errors = [i for i in issues if i.severity == "error"]
    if errors:
        echo(f"{len(errors)} problem(s) in {n} template(s)", err=True)
        raise click.exceptions.Exit(1)
    echo(f"ok: {n} templates, {len(kb.predicates())} predicates")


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
