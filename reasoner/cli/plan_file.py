"""``pragmata plan SCENE --from-plan FILE``: read an external planner's plan, map it back, validate it.

The plan is checked against the scene's *full* task (no pruning): a plan an
external planner found for the pruned portable task uses a subset of the
objects, and a plan valid on the full task is valid in the world. Names are
mapped with the full task's portable name table (:func:`reasoner.pddl.portable_task`);
pragmata's own names are accepted as well.

Output: the steps in pragmata's names on stdout (as ``pragmata plan`` prints
them), ``valid: ...`` on stderr; an invalid step is ``error: FILE:LINE: ...``
with exit code 1.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from kb.errors import where

from .common import echo, fail, handle_errors, open_kb

__all__ = ["check_plan_file"]


def check_plan_file(scene: Path, plan_file: Path, *, goal: str | None, robot: str | None,
                    ontology: Sequence[Path] | None) -> None:
    """Read, map back, validate and print ``plan_file`` for ``scene``; exit 1 on an invalid plan."""
    from ..domain import build_task
    from ..pddl import check_plan, portable_task, read_plan_file
    from .plan_cmds import open_scene, scene_goal

    with handle_errors():
        kb = open_kb(ontology)
        sc = open_scene(kb, scene, robot)
        task = build_task(kb, scene_goal(sc, goal), prune=False)
        portable = portable_task(task.domain, task.problem)
        known = {a.name for a in task.domain.actions} | {o for o, _ in task.problem.objects}
        lines = read_plan_file(plan_file, names=portable.names, known=known)
        verdict = check_plan(task.domain, task.problem, [pl.step for pl in lines])
    if not verdict.ok:
        if verdict.failed_step is not None:
            bad = lines[verdict.failed_step - 1]
            raise fail(f"{where(plan_file, bad.line)}: {verdict.reason}")
        raise fail(f"{where(plan_file)}: {verdict.reason}")
    if not lines:
        echo("(empty plan: the goal holds already)", err=True)
    for pl in lines:
        name, args = pl.step
        echo(" ".join((name, *args)))
    echo(f"valid: {verdict.reason}", err=True)

