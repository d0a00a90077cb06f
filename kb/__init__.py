"""pragmata's knowledge base: ontology files, the world graph, SPARQL."""

from .errors import (DomainError as DomainError, GroundingError as GroundingError, OntologyError as OntologyError,
                     PlanningError as PlanningError, PragmataError as PragmataError, QueryError as QueryError,
                     SceneError as SceneError, TemplateError as TemplateError, WorldError as WorldError)
from .knowledge import (KnowledgeBase as KnowledgeBase, ManipulatorInfo as ManipulatorInfo,
                        PredicateRecord as PredicateRecord, PropSource as PropSource, RobotInfo as RobotInfo,
                        TemplateRecord as TemplateRecord, load_kb as load_kb)
from .pose import Pose as Pose
from .scene import Scene as Scene, load_scene as load_scene
from .store import QueryResult as QueryResult
from .world import Snapshot as Snapshot, World as World

__all__ = ["DomainError", "GroundingError", "KnowledgeBase", "ManipulatorInfo", "OntologyError", "PlanningError",
           "Pose", "PragmataError", "PredicateRecord", "PropSource", "QueryError", "QueryResult", "RobotInfo",
           "Scene", "SceneError", "Snapshot", "TemplateError", "TemplateRecord", "World", "WorldError",
           "load_kb", "load_scene"]
