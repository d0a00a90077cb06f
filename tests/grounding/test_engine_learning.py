"""Learning from success: grasps that worked before for a template and class are tried first."""

from __future__ import annotations

from pathlib import Path

import pyoxigraph as ox
import pytest

from kb import load_kb, load_scene
from kb.namespaces import EXPERIENCE_GRAPH
from reasoner.run import run_task

SCENE = Path(__file__).resolve().parents[2] / "scenes" / "pick_and_place.yaml"


def _experience(kb) -> list[ox.Quad]:  # noqa: ANN001
    return list(kb.store.quads(None, None, None, ox.NamedNode(EXPERIENCE_GRAPH)))


@pytest.fixture(scope="module")
def runs():  # noqa: ANN201
    kb = load_kb(use_env=False)
    scene = load_scene(kb, SCENE)
    start = kb.world.snapshot()
    first = run_task(kb, scene.goal, seed=0, settings={"execute": False})
    learned = _experience(kb)
    kb.world.restore(start)  # the world as it was, but the experience kept
    kb.store.add(learned)
    second = run_task(kb, scene.goal, seed=0, settings={"execute": False})
    kb.world.restore(start)  # and once more, now told to ignore what was learned
    kb.store.add(learned)
    ignoring = run_task(kb, scene.goal, seed=0, settings={"execute": False, "use_experience": False})
    return first, second, ignoring


def test_the_grasp_that_worked_is_tried_first_next_time(runs) -> None:  # noqa: ANN001
    first, second, _ = runs
    assert first.success and second.success
    worked = [a for a in first.trace.attempts if a.template == "_object.pick" and a.id in first.trace.final_attempts()]
    assert len(worked) == 1 and worked[0].id != "pick_1"  # the first run had to backtrack to find it
    assert second.trace.attempts[0].alternative == worked[0].alternative
    assert len(second.trace.attempts) < len(first.trace.attempts)


def test_experience_can_be_ignored(runs) -> None:  # noqa: ANN001
    first, _, ignoring = runs
    assert [(a.alternative, a.outcome) for a in ignoring.trace.attempts] == \
        [(a.alternative, a.outcome) for a in first.trace.attempts]
