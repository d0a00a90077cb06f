"""pragmata's knowledge base: ontology files, the world graph, SPARQL, the OWL reasoner bridge.

The OWL reasoner bridge (:mod:`kb.owl`, which imports owlready2) is loaded
lazily (PEP 562): ``kb.check_owl`` works as before, but ``import kb`` alone does
not pay for owlready2.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from .describe import Description as Description, describe as describe
from .errors import (DomainError as DomainError, GroundingError as GroundingError, OntologyError as OntologyError,
                     PhysicalError as PhysicalError, PlanningError as PlanningError, PragmataError as PragmataError,
                     QueryError as QueryError, ReasonerError as ReasonerError, RobotError as RobotError,
                     SceneError as SceneError, TemplateError as TemplateError, WorldError as WorldError)
from .knowledge import KnowledgeBase as KnowledgeBase, load_kb as load_kb
from .ontology import ClassInfo as ClassInfo
from .pose import Pose as Pose
from .records import (Dependency as Dependency, Evidence as Evidence, ExperienceRecord as ExperienceRecord, FailureFact as FailureFact,
                      FailureReason as FailureReason, FailureRecord as FailureRecord,
                      PredicateRecord as PredicateRecord, PropSource as PropSource, TemplateRecord as TemplateRecord,
                      TemplateUse as TemplateUse, TriedAlternative as TriedAlternative)
from .robots import (ArmDescription as ArmDescription, GripperJoint as GripperJoint,
                     RobotDescription as RobotDescription)
from .scene import Scene as Scene, load_scene as load_scene
from .store import QueryResult as QueryResult
from .world import Snapshot as Snapshot, World as World

__all__ = ["ArmDescription", "ClassInfo", "Dependency", "Description", "DomainError", "Evidence", "ExperienceRecord", "FailureFact",
           "FailureReason", "FailureRecord", "GripperJoint", "GroundingError", "KnowledgeBase",
           "OntologyError", "OwlReport", "PhysicalError", "PlanningError", "Pose", "PragmataError", "PredicateRecord",
           "PropSource", "QueryError", "QueryResult", "ReasonerError", "RobotDescription", "RobotError", "Scene",
           "SceneError", "Snapshot",
           "TemplateError", "TemplateRecord", "TemplateUse", "TriedAlternative", "World", "WorldError", "check_owl", "describe",
           "load_kb", "load_scene", "owl_world"]

if TYPE_CHECKING:
    from .owl import OwlReport as OwlReport, check_owl as check_owl, owl_world as owl_world

_LAZY = {"OwlReport": "owl", "check_owl": "owl", "owl_world": "owl"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
