"""A seeded run of a paper scene with real physics, recording the joints of every articulated object after each
executed arm motion (:func:`run_scene`): shared by the experiment tests and the session's pick-and-place run."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from grounding.sim import Executor
from kb import KnowledgeBase, load_kb, load_scene
from reasoner.run import RunResult, run_task

SCENES = Path(__file__).resolve().parent.parent / "scenes"
SEED = 0


@dataclass(frozen=True)
class Run:
    """A finished run: its knowledge base (world graph afterwards), result, and the joint values
    of every articulated object after each arm motion executed in the physics."""

    kb: KnowledgeBase
    result: RunResult
    joints: tuple[dict[str, dict[str, float]], ...]

    def steps(self) -> list[str]:
        return [str(s) for s in self.result.steps]

    def holds(self, *fact: str) -> bool:
        return self.kb.world.holds(*fact)

    def joint_range(self, obj: str, joint: str) -> tuple[float, float]:
        values = [j[obj][joint] for j in self.joints if obj in j]
        return min(values), max(values)


def run_scene(scene: str, robot: str | None = None) -> Run:
    """Run a scene's goal with ``run_task``, recording articulated joints after each executed path."""
    kb = load_kb(use_env=False)
    sc = load_scene(kb, SCENES / f"{scene}.yaml", robot=robot)
    record: list[dict[str, dict[str, float]]] = []
    follow = Executor.follow

    def recording(self: Executor, *args: Any, **kwargs: Any) -> Any:
        out = follow(self, *args, **kwargs)
        sim = self.scene
        record.append({n: sim.joint_values(n) for n in sim.objects if sim.is_articulated(n)})
        return out

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(Executor, "follow", recording)
        result = run_task(kb, sc.goal or "", robot=robot, seed=SEED, scene=sc.name)
    return Run(kb, result, tuple(record))
