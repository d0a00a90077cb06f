"""The registry of template bodies: the only code an ontology can name.

An action template's ``pc:body "object.pick"`` resolves here and nowhere
else; an unknown name is an error that lists the registered ones. Nothing
from an ontology file is ever imported or evaluated. Installed packages add
bodies through the entry-point group ``pragmata.bodies`` (:mod:`kb.plugins`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from kb import KnowledgeBase, Pose
from kb.errors import TemplateError
from kb.plugins import EntryPointRegistry

from ..ops import Alternative


@dataclass
class BodyContext:
    """What a body may read while it grounds one step.

    ``history`` is the step's object history (labels of alternatives already
    tried, the paper's ``self.history``); ``rng`` is seeded per step and
    attempt by the grounding engine; ``pose``/``joints``/``holding`` read the
    *simulated* world as it stands before the step.
    """

    kb: KnowledgeBase
    template: str
    action: str
    history: list[str]
    rng: np.random.Generator
    pose: Callable[[str], Pose]
    joints: Callable[[str], dict[str, float]]
    holding: Callable[[str], tuple[str, str] | None]  # manipulator -> (object, grasp name)
    settings: dict[str, Any] = field(default_factory=dict)
    #: world objects a body found in the way when it has no alternative because of them (a surface
    #: with no free spot names what covers it); the engine keeps them with the step's failure
    in_the_way: list[str] = field(default_factory=list)

    def setting(self, name: str, default: Any) -> Any:
        return self.settings.get(name, default)


#: a template body: ``body(ctx, *step_args) -> Alternative | None`` (None: no alternative left)
Body = Callable[..., "Alternative | None"]


def _adapt(name: str, loaded: object) -> Body:
    if not callable(loaded):
        raise TypeError(f"template body {name!r} is {type(loaded).__name__}, not a function")
    return loaded  # type: ignore[return-value]


#: the bodies: built-in ones (registered on import of this package's modules) and entry points
#: of the group ``pragmata.bodies`` (:mod:`kb.plugins`)
BODIES: EntryPointRegistry[Body] = EntryPointRegistry("pragmata.bodies", _adapt)


def register(name: str) -> Callable[[Body], Body]:
    """Decorator: make a body available to ontology templates under ``name``."""

    def deco(fn: Body) -> Body:
        BODIES.add(name, fn)
        return fn

    return deco


def resolve(name: str, *, template: str = "", path: Any = None, line: int | None = None) -> Body:
    """The registered body called ``name``; :class:`TemplateError` if there is none."""
    _load_builtin()
    body = BODIES.get(name)
    if body is None:
        who = f"template {template}: " if template else ""
        raise TemplateError(f"{who}unknown template body {name!r}; registered bodies: {', '.join(BODIES.names())}",
                            path=path, line=line)
    return body


def registered() -> list[str]:
    """Every body name, built-in and from installed entry points."""
    _load_builtin()
    return BODIES.names()


def origin(name: str) -> str:
    """Where a body comes from: ``pragmata`` or the distribution that provides it."""
    _load_builtin()
    return BODIES.origin(name)


def _load_builtin() -> None:
    from . import manipulation, serving, tools  # noqa: F401  (registers on import)
