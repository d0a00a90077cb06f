"""Should the planner see where a mobile robot is?  Plan length and planning time of both choices (docs/mobile.md).

For each mobile problem the domain and problem pragmata plans with (base placement inside grounding:
the planner never sees the base) are built from the scene as ``pragmata run`` builds them, and a second
pair in which the planner sees where the robot is:

- one place per support that stands on the floor (each table and counter: a ``_tray`` standing on
  nothing), and the robot's start as a place of its own;
- ``(near ?surface ?place)``: each table, and what stands on it and does not move, is near the table's
  place (static);
- ``(robot_at ?place)``: the fluent, true at the start;
- every action with a parameter that is the surface of an ``on`` in its precondition or effect (the
  pick's support, the place's destination, the sink, the stove) gets a parameter ``?place`` and the
  preconditions ``(near ?surface ?place) (robot_at ?place)``;
- an action ``move ?from ?to``: ``(robot_at ?from)`` becomes ``(robot_at ?to)``.

Both are planned with pyperplan (pragmata's default) and Fast Downward (lama-first), each call
repeated and the median kept; the plan lengths and the number of moves are printed. Only the symbolic
side is measured: grounding a ``move`` (choosing a base pose before the grasp or placement it serves is
known) is not written.

Run: ``python bench/mobile_symbolic_bench.py [--repeats 3]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from kb import load_kb, load_scene  # noqa: E402
from reasoner.domain import build_task  # noqa: E402
from reasoner.pddl.model import Action, And, Atom, Domain, Not, Predicate, Problem, Type  # noqa: E402
from reasoner.pddl.planners import FastDownwardPlanner, PyperplanPlanner  # noqa: E402

#: label -> (scene, robot, seed)
PROBLEMS = {
    "packed": ("scenes/packed_mobile.yaml", "pr2_mobile"),
    "blocked": ("scenes/blocked_mobile.yaml", "pr2_mobile"),
    "blocked-spare": ("scenes/blocked_mobile_spare.yaml", "pr2_mobile"),
    "kitchen": ("scenes/kitchen_mobile.yaml", "pr2_mobile"),
    "two-rooms": ("scenes/two_rooms.yaml", "pr2_mobile"),
    "two-tables": ("scenes/two_tables.yaml", "pr2_mobile"),
}
PLACE = "_place"
START = "start"


def _surfaces(action: Action) -> list[str]:
    """The parameters that are the surface of an ``on`` in the action's precondition or effect."""
    on = [a for part in (action.precondition, action.effect) for a in (*part.positive, *part.negative)
          if a.pred == "on" and len(a.args) == 2]
    return list(dict.fromkeys(a.args[1] for a in on if a.args[1].startswith("?")))


def with_places(kb, domain: Domain, problem: Problem) -> tuple[Domain, Problem]:  # noqa: ANN001 - a KnowledgeBase
    """``domain`` and ``problem`` where the planner sees where the robot is (see the module docstring)."""
    on = {f[1]: f[2] for f in kb.world.facts("on") if len(f) == 3}
    objects = dict(problem.objects)

    def floor(name: str) -> str:
        seen = [name]
        while seen[-1] in on and on[seen[-1]] not in seen:
            seen.append(on[seen[-1]])
        return seen[-1]

    tables = sorted({floor(o) for o in on.values()})
    places = {t: f"at_{t}" for t in tables}
    movable = {a.args[0] for a in problem.init if a.pred == "movable"}
    near = [Atom("near", (s, places[floor(s)])) for s in sorted(objects)
            if s not in movable and floor(s) in places]  # what does not move is near its table
    actions = []
    for a in domain.actions:
        surfaces = _surfaces(a)
        if not surfaces:
            actions.append(a)
            continue
        extra = [(f"?p{i}", PLACE) for i in range(len(surfaces))]
        pre = [*a.precondition.parts, *(Atom("near", (s, p)) for s, (p, _) in zip(surfaces, extra)),
               *(Atom("robot_at", (p,)) for p, _ in extra)]
        actions.append(dataclasses.replace(a, params=(*a.params, *extra), precondition=And(*pre)))
    actions.append(Action("move", (("?from", PLACE), ("?to", PLACE)), And(Atom("robot_at", ("?from",))),
                          And(Atom("robot_at", ("?to",)), Not(Atom("robot_at", ("?from",))))))
    preds = (*domain.predicates, Predicate("robot_at", (("?p", PLACE),)),
             Predicate("near", (("?s", "object"), ("?p", PLACE))))
    d = dataclasses.replace(domain, types=(*domain.types, Type(PLACE)), predicates=preds, actions=tuple(actions))
    objs = (*problem.objects, *((p, PLACE) for p in places.values()), (START, PLACE))
    p = dataclasses.replace(problem, objects=objs, init=problem.init | {*near, Atom("robot_at", (START,))})
    return d, p


def measure(label: str, repeats: int) -> list[list[str]]:
    """The rows of one problem: each planner on both domains."""
    scene, robot = PROBLEMS[label]
    kb = load_kb(use_env=False)
    sc = load_scene(kb, ROOT / scene, robot=robot, seed=0)
    task = build_task(kb, sc.goal)
    placed = with_places(kb, task.domain, task.problem)
    rows = []
    for planner in (PyperplanPlanner(), FastDownwardPlanner()):
        cells = [label, planner.name]
        for domain, problem in ((task.domain, task.problem), placed):
            results = [planner.solve(domain, problem) for _ in range(repeats)]
            r = results[0]
            if not r.solved:
                cells += ["no plan", "-", "-"]
                continue
            moves = sum(1 for name, _ in r.steps if name == "move")
            cells += [str(len(r.steps)), str(moves), f"{statistics.median(x.time_s for x in results):.3f}"]
        rows.append(cells)
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3, help="calls per planner and domain (the median is kept)")
    ap.add_argument("--only", nargs="*", choices=list(PROBLEMS))
    args = ap.parse_args(argv)
    logging.disable(logging.WARNING)
    head = ("problem", "planner", "plan length (base in grounding)", "moves", "planning s",
            "plan length (robot_at + move)", "moves", "planning s")
    print("| " + " | ".join(head) + " |\n|" + "---|" * len(head), flush=True)
    for label in args.only or list(PROBLEMS):
        for cells in measure(label, args.repeats):
            print("| " + " | ".join(cells) + " |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
