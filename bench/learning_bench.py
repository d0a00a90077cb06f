"""Benchmark of learning from experience: attempts and grounding time of a first run, of a second run
with the first run's experience, and of a run with that experience after the objects moved a few cm.

For each scene: run 1 in a fresh kb; run 2 from the scene's initial world with
the experience and failure graphs of run 1 (what ``pragmata run --save-world``
keeps besides the world, and a saved world brings back): its failure facts hold
again where the geometry is the same; run 3 likewise, with every movable object
moved by ``--shift`` metres towards the robot (-x) and to its left (+y) (the failure facts that depend on them
expire, the experience stays); run 4 is run 3 without any experience, for comparison. Grounding only (no physics execution): the
attempts and the time spent in IK, collision checks and motion planning are
what experience changes. Seed 0 (``--seed``). Prints a Markdown table.

Run: ``python bench/learning_bench.py [--only pick_and_place ...] [--shift 0.03] [--set seeding=per_alternative]``.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import pyoxigraph as ox  # noqa: E402

from kb import KnowledgeBase, load_kb, load_scene  # noqa: E402
from kb.namespaces import EXPERIENCE_GRAPH, FAILURES_GRAPH  # noqa: E402
from kb.pose import Pose  # noqa: E402
from reasoner.run import RunResult, run_task  # noqa: E402

SCENES = ("pick_and_place", "pick_and_place_unreachable", "pick_and_place_crowded", "blocked",
          "serve_ketchup_bottle", "serve_ketchup_dispenser", "cut_ribbon")


def fresh(scene: str, learned: list[ox.Quad], shift: float = 0.0) -> tuple[KnowledgeBase, str]:
    """The scene's initial world with ``learned`` (the experience and failure graphs of a run) added."""
    kb = load_kb(use_env=False)
    sc = load_scene(kb, ROOT / "scenes" / f"{scene}.yaml")
    if learned:
        kb.store.add(learned)
    if shift:
        for name in kb.world.instances():
            if kb.is_movable(name) and kb.world.has_pose(name):
                p = kb.world.pose(name)
                kb.world.set_pose(name, Pose((p.p[0] - shift, p.p[1] + shift, p.p[2]), p.q))
    kb.world.refresh_failures()
    return kb, sc.goal or ""


def learned_graphs(kb: KnowledgeBase) -> list[ox.Quad]:
    """The quads of the experience and failure graphs (what a saved world keeps besides the world)."""
    return [q for g in (EXPERIENCE_GRAPH, FAILURES_GRAPH) for q in kb.store.quads(None, None, None, ox.NamedNode(g))]


def grounding_seconds(res: RunResult) -> float:
    t = res.trace.times
    return sum(float(t.get(k, 0.0)) for k in ("ik", "collision", "motion"))


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", default=None)
    ap.add_argument("--shift", type=float, default=0.03)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--set", dest="assignments", action="append", default=[], metavar="NAME=VALUE",
                    help="a grounding or body setting for every run (e.g. seeding=per_alternative)")
    args = ap.parse_args(argv)
    from grounding.bodies.registry import parse_setting

    settings = {"execute": False, **dict(parse_setting(a) for a in args.assignments)}
    logging.basicConfig(level=logging.ERROR)
    rows = []
    for scene in SCENES:
        if args.only and scene not in args.only:
            continue
        kb, goal = fresh(scene, [])
        first = run_task(kb, goal, seed=args.seed, scene=scene, settings=settings)
        learned = learned_graphs(kb)
        kb2, _ = fresh(scene, learned)
        second = run_task(kb2, goal, seed=args.seed, scene=scene, settings=settings)
        kb3, _ = fresh(scene, learned, args.shift)
        moved = run_task(kb3, goal, seed=args.seed, scene=scene, settings=settings)
        kb4, _ = fresh(scene, [], args.shift)
        alone = run_task(kb4, goal, seed=args.seed, scene=scene, settings=settings)
        cells = [scene, str(len(first.steps))]
        for r in (first, second, moved, alone):
            cells.append(f"{len(r.trace.attempts)}{'' if r.success else ' (failed)'}")
        for r in (first, second, moved, alone):
            cells.append(f"{grounding_seconds(r):.1f}")
        rows.append(cells)
        print(" ".join(cells), file=sys.stderr, flush=True)
    head = ["scene", "steps", "attempts run 1", "run 2", f"moved {args.shift * 100:.0f} cm", "moved, no experience",
            "grounding s run 1", "run 2", "moved", "moved, no experience"]
    print("| " + " | ".join(head) + " |")
    print("|" + "|".join("---" for _ in head) + "|")
    for row in rows:
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
