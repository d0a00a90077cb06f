"""The registry of template bodies: the only code an ontology can name.

An action template's ``pc:body "object.pick"`` resolves here and nowhere
else; an unknown name is an error that lists the registered ones. Nothing
from an ontology file is ever imported or evaluated. Installed packages add
bodies through the entry-point group ``pragmata.bodies`` (:mod:`kb.plugins`).
"""

from __future__ import annotations

import math
import typing
from dataclasses import dataclass, field, fields
from typing import Any, Callable, Iterable, Mapping, NamedTuple

import numpy as np

from kb import KnowledgeBase, Pose
from kb.errors import GroundingError, TemplateError
from kb.ontology import closest
from kb.plugins import EntryPointRegistry

from ..ops import Alternative
from ..seeding import SEEDINGS, derive

if typing.TYPE_CHECKING:  # pragma: no cover
    from ..reasons import Reason


class LaterStep(NamedTuple):
    """A step of the plan after the one a body grounds: its template, its arguments, and the objects it moves
    (read by the reasoner from its action's effects: :func:`reasoner.obstacles.moved_objects`)."""

    template: str
    args: tuple[str, ...]
    moves: frozenset[str] = frozenset()


@dataclass
class BodyContext:
    """What a body may read while it grounds one step.

    ``history`` is the step's object history (labels of alternatives already
    tried, the paper's ``self.history``); ``rng`` is the generator of the
    alternative this call gives (the ``len(history)``-th of the step, after the
    alternatives chosen before it); :meth:`rng_for` gives a generator for any
    name the body chooses (the place body draws its ``("sample", n)``-th uniform
    sample from one), both derived from the run seed and :attr:`key`
    (:mod:`grounding.seeding`); ``pose``/``joints``/``holding`` read the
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
    #: why the body has no alternative at all when that is a failure of its own kind (no grasp of the
    #: object fits the hand: :func:`grounding.bodies.manipulation.next_grasp_why`); the engine then
    #: stops grounding with it and no failure fact is derived from it
    why_none: "Reason | None" = None
    #: the run seed, and the identity of this call's step (template, arguments, occurrence in the plan, the
    #: alternatives chosen at the steps before it) that :meth:`rng_for` derives generators from
    seed: int = 0
    key: tuple[Any, ...] = ()
    #: the plan's steps after this one (a placement looks ahead at what the plan puts on the same surface later,
    #: and keeps the hand's room around a neighbour that a later step moves)
    later: tuple[LaterStep, ...] = ()

    def rng_for(self, *what: Any) -> np.random.Generator:
        """A generator for ``what`` (e.g. ``("sample", 2)``) at this step: the same in every call and run with
        the same seed and step, whatever other alternatives were drawn or tried before
        (:func:`grounding.seeding.derive`). Without a :attr:`key` (the setting ``seeding: per_call``) it is
        this call's :attr:`rng`."""
        if not self.key:
            return self.rng
        return derive(self.seed, *self.key, *what)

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
    from . import knock, manipulation, pour, serving, tools  # noqa: F401  (registers on import)


@dataclass(frozen=True)
class BodySetting:
    """A setting a body reads with :meth:`BodyContext.setting`, declared so that callers can check it."""

    name: str
    kind: type  # bool, int, float or str
    default: Any
    help: str
    choices: tuple[str, ...] = ()


#: the declared body settings by name (built-in bodies declare theirs on import; plugins may add)
BODY_SETTINGS: dict[str, BodySetting] = {}


def declare_setting(name: str, kind: type, default: Any, help: str, choices: Iterable[str] = (), *,
                    low: float | None = None, high: float | None = None, low_ok: bool = True,
                    what: str = "") -> BodySetting:
    """Declare a body setting (its type, default and meaning); returns it.

    A number (``int`` or ``float``) must come with its range, ``low``..``high`` (finite; ``low_ok``:
    whether ``low`` itself is allowed) and ``what`` it takes in words: it goes into the one table of
    ranges, :data:`grounding.simstate.SETTING_RANGES`, which checks every setting before any work.

    :raises ValueError: for a number without a finite range, or a default that fails its own check.
    """
    from ..simstate import SETTING_RANGES, check_setting

    if kind in (int, float):
        if low is None or high is None or not (math.isfinite(low) and math.isfinite(high)) or low > high or not what:
            raise ValueError(f"body setting {name!r}: a number needs a finite range low..high and what it takes")
        SETTING_RANGES[name] = (low, high, low_ok, what)
    made = BodySetting(name, kind, default, help, tuple(choices))
    try:
        check_setting(name, kind, default)
    except GroundingError as e:
        if name not in BODY_SETTINGS:
            SETTING_RANGES.pop(name, None)  # nothing of a refused declaration stays
        raise ValueError(f"body setting {name!r}: its default fails its own check: {e}") from None
    BODY_SETTINGS[name] = made
    return made


#: extra run settings read by the reasoner or the fault model rather than grounding (name -> type;
#: the numeric ones' ranges are in :data:`grounding.simstate.SETTING_RANGES`)
RUN_SETTINGS: dict[str, type] = {"monitor": bool, "slip_probability": float, "displace_probability": float,
                                 "max_faults": int}


def check_settings(values: Mapping[str, Any]) -> None:
    """Every entry of a settings dict is a known setting with a value of its type, in its choices and
    its range (:func:`grounding.simstate.check_setting`): the check every run makes before any work.

    :raises GroundingError: naming the first setting that is not, and for an unknown name the settings.
    """
    from ..simstate import check_setting

    known = setting_types()
    for name, value in values.items():
        if name not in known:
            raise GroundingError(f"unknown setting {name!r}{closest(name, known)}; settings: "
                                 f"{', '.join(sorted(known))}")
        kind, choices = known[name]
        check_setting(name, kind, value)
        if choices and value not in choices:
            raise GroundingError(f"setting {name} is one of {', '.join(choices)}, got {value!r}")


_TRUE, _FALSE = ("true", "yes", "on", "1"), ("false", "no", "off", "0")


def setting_types() -> dict[str, tuple[type, tuple[str, ...]]]:
    """Every settable name (grounding's :class:`~grounding.simstate.Settings`, the declared body
    settings, :data:`RUN_SETTINGS`) with its type and allowed values (empty: any of the type)."""
    from ..physics import PHYSICS
    from ..simstate import Settings

    registered()  # the built-in bodies and installed plugins declare theirs on import
    from ..base import stance  # noqa: F401  (declares where a mobile robot may stand)
    hints = typing.get_type_hints(Settings)
    choices = {"physics": tuple(PHYSICS), "seeding": SEEDINGS}
    out: dict[str, tuple[type, tuple[str, ...]]] = {f.name: (hints[f.name], choices.get(f.name, ()))
                                                    for f in fields(Settings)}
    out.update({n: (t, ()) for n, t in RUN_SETTINGS.items()})
    out.update({n: (b.kind, b.choices) for n, b in BODY_SETTINGS.items()})
    return out


def parse_setting(text: str) -> tuple[str, Any]:
    """``"NAME=VALUE"`` as a checked ``(name, value)``: the name must be a known setting, the value
    of its type (``true``/``false`` for flags) and one of its choices.

    :raises ValueError: saying what is wrong, listing the valid names for an unknown one.
    """
    name, sep, raw = text.partition("=")
    name, raw = name.strip(), raw.strip()
    known = setting_types()
    if not sep or not name:
        raise ValueError(f"{text!r} is not NAME=VALUE (e.g. placement=packing)")
    if name not in known:
        raise ValueError(f"unknown setting {name!r}{closest(name, known)}; settings: {', '.join(sorted(known))}")
    kind, choices = known[name]
    value: Any
    if kind is bool:
        if raw.lower() not in _TRUE + _FALSE:
            raise ValueError(f"setting {name} takes true or false, not {raw!r}")
        value = raw.lower() in _TRUE
    elif kind in (int, float):
        try:
            value = kind(raw)
        except ValueError:
            raise ValueError(f"setting {name} takes a {'whole ' if kind is int else ''}number, not {raw!r}") from None
    else:
        value = raw
    if choices and value not in choices:
        raise ValueError(f"setting {name} is one of {', '.join(choices)}, not {raw!r}")
    return name, value
