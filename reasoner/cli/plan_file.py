"""``pragmata plan SCENE --from-plan FILE``: read an external planner's plan, map it back, validate it.

How the plan is read and checked: :func:`reasoner.solve.plan_from_file`
(``pragmata run --from-plan`` grounds and executes it).

Output: the steps in pragmata's names on stdout (as ``pragmata plan`` prints
them), ``valid: ...`` on stderr; an invalid step is ``error: FILE:LINE: ...``
with exit code 1.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from .common import echo, handle_errors, open_kb

__all__ = ["check_plan_file"]


def check_plan_file(scene: Path, plan_file: Path, *, goal: str | None, robot: str | None,
                    ontology: Sequence[Path] | None) -> None:
    """Read, map back, validate and print ``plan_file`` for ``scene``; exit 1 on an invalid plan."""
    from ..solve import plan_from_file
    from .plan_cmds import open_scene, scene_goal

    with handle_errors():
        kb = open_kb(ontology)
        sc = open_scene(kb, scene, robot)
        outcome, _ = plan_from_file(kb, scene_goal(sc, goal), plan_file)
    if not outcome.steps:
        echo("(empty plan: the goal holds already)", err=True)
    for step in outcome.steps:
        echo(str(step))
    echo(f"valid: {outcome.message}", err=True)
