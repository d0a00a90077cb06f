"""Shared data of the reasoner tests: paths, the planning cases of ``plans.yaml``, worlds built from them."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import yaml

from kb import FailureReason, FailureRecord, KnowledgeBase, Scene, load_kb, load_scene
from kb.scene import parse_fact
from reasoner.pddl import PLANNERS

ROOT = Path(__file__).resolve().parent.parent.parent
FIXTURES = ROOT / "tests" / "fixtures" / "reasoner"
SCENES = sorted((ROOT / "scenes").glob("*.yaml"))
OVERRIDE = FIXTURES / "override"
BOTH = FIXTURES / "scenes" / "serve_ketchup_both.yaml"
PLANNER_NAMES = sorted(PLANNERS)
#: the type of the ``shared_world`` fixture (tests/conftest.py): read-only scene worlds, one per module
World = Callable[..., tuple[KnowledgeBase, Scene]]


@dataclass(frozen=True)
class PlanCase:
    """One entry of ``tests/fixtures/reasoner/plans.yaml`` (see the comment at its top)."""

    id: str
    scene: Path
    ontology: tuple[Path, ...] = ()
    robot: str | None = None
    goal: str | None = None
    failures: tuple[str, ...] = ()
    domain_has: tuple[str, ...] = ()
    domain_lacks: tuple[str, ...] = ()
    preconditions: dict[str, list[str]] = field(default_factory=dict)
    plan: tuple[str, ...] | None = None
    uses: tuple[str, ...] = ()
    avoids: tuple[str, ...] = ()
    no_plan: tuple[str, ...] | None = None

    @classmethod
    def from_yaml(cls, raw: dict[str, Any]) -> "PlanCase":
        tuples = {"failures", "domain_has", "domain_lacks", "plan", "uses", "avoids", "no_plan"}
        unknown = set(raw) - set(cls.__dataclass_fields__)
        assert not unknown, f"case {raw.get('id')}: unknown keys {sorted(unknown)}"
        args = {k: (tuple(v) if k in tuples else v) for k, v in raw.items()}
        args["scene"] = ROOT / raw["scene"]
        args["ontology"] = tuple(ROOT / o for o in raw.get("ontology", ()))
        return cls(**args)


def plan_cases() -> list[PlanCase]:
    """Every case of ``plans.yaml``."""
    raw = yaml.safe_load((FIXTURES / "plans.yaml").read_text(encoding="utf-8"))
    return [PlanCase.from_yaml(r) for r in raw]


def scene_world(scene: Path, *, robot: str | None = None,
                ontology: tuple[Path, ...] = ()) -> tuple[KnowledgeBase, Scene]:
    """A fresh knowledge base (packaged ontology and ``ontology``) holding the scene's world."""
    kb = load_kb(list(ontology), use_env=False)
    return kb, load_scene(kb, scene, robot=robot)


def case_world(case: PlanCase) -> tuple[KnowledgeBase, str]:
    """The case's world (with its failure facts) and its goal."""
    kb, sc = scene_world(case.scene, robot=case.robot, ontology=case.ontology)
    for text in case.failures:
        fact = parse_fact(text)
        kb.world.add_failure(FailureRecord(fact[0], fact[1:], FailureReason("other", f"test case {case.id}")))
    goal = case.goal or sc.goal
    assert goal, f"case {case.id} has no goal"
    return kb, goal
