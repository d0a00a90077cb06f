"""Name-keyed registries that installed Python packages can extend through entry points.

Template bodies (group ``pragmata.bodies``) and planners (``pragmata.planners``)
are looked up by name; besides the ones pragmata registers itself, an
installed distribution may add some in its ``entry_points.txt``::

    [pragmata.bodies]
    lab.lift_high = pragmata_lab.bodies:lift_high

    [pragmata.planners]
    lab_bfs = pragmata_lab.planners:BreadthFirst

An ontology still only *names* a body: what code runs is decided by what is
installed, never by a Turtle file. Entry points are found with
:func:`importlib.metadata.entry_points` (the standard library's reading of
``*.dist-info``) each time a name is not yet known, so a distribution put on
``sys.path`` later is seen; each entry point is loaded once. A broken entry
point (it does not import, or clashes with a built-in name) does not stop the
others: it is kept as a problem that ``pragmata lint`` reports.
"""

from __future__ import annotations

import importlib.metadata as md
from dataclasses import dataclass
from typing import Callable, Generic, Iterator, TypeVar

__all__ = ["EntryPointRegistry", "PluginProblem"]

T = TypeVar("T")


@dataclass(frozen=True)
class PluginProblem:
    """An entry point that could not be used: group, name, the distribution that declares it, and why."""

    group: str
    name: str
    dist: str
    reason: str


class EntryPointRegistry(Generic[T]):
    """A dict from name to implementation: built-in entries plus those of entry-point ``group``.

    :param group: the entry-point group (``pragmata.bodies``).
    :param adapt: turns what an entry point loads into an entry (check it, instantiate a class);
        raises ``TypeError`` or ``ValueError`` for something unusable.
    """

    def __init__(self, group: str, adapt: Callable[[str, object], T] | None = None) -> None:
        self.group = group
        self._adapt = adapt
        self._items: dict[str, T] = {}
        self._origin: dict[str, str] = {}
        self._seen: set[tuple[str, str, str]] = set()
        self.problems: list[PluginProblem] = []

    def add(self, name: str, item: T, origin: str = "pragmata") -> None:
        """Register a built-in entry (a second one of the same name is a programming error)."""
        if name in self._items:
            raise ValueError(f"{self.group} {name!r} is registered twice")
        self._items[name] = item
        self._origin[name] = origin

    def scan(self) -> None:
        """Load the entry points of the group not seen yet."""
        for ep in md.entry_points(group=self.group):
            dist = f"{ep.dist.name} {ep.dist.version}" if ep.dist is not None else "?"
            key = (ep.name, ep.value, dist)
            if key in self._seen:
                continue
            self._seen.add(key)
            if ep.name in self._items:
                self.problems.append(PluginProblem(self.group, ep.name, dist,
                                                   f"the name is taken by {self._origin[ep.name]}; ignored"))
                continue
            try:
                loaded = ep.load()
                item = self._adapt(ep.name, loaded) if self._adapt else loaded
            except Exception as e:  # an installed plugin may fail in any way; it must not stop pragmata
                self.problems.append(PluginProblem(self.group, ep.name, dist,
                                                   f"{ep.value} cannot be loaded: {type(e).__name__}: {e}"))
                continue
            self._items[ep.name] = item  # type: ignore[assignment]
            self._origin[ep.name] = dist

    def forget_entry_points(self) -> None:
        """Drop everything loaded from entry points (built-in entries stay); the next lookup scans again."""
        for name in [n for n, o in self._origin.items() if o != "pragmata"]:
            del self._items[name], self._origin[name]
        self._seen.clear()
        self.problems.clear()

    def get(self, name: str, default: T | None = None) -> T | None:
        """The entry called ``name`` (scanning entry points if it is not known yet), or ``default``."""
        if name not in self._items:
            self.scan()
        return self._items.get(name, default)

    def __setitem__(self, name: str, item: T) -> None:
        """Replace or add an entry by hand (tests swap a body in this way); it counts as built-in."""
        self._items[name] = item
        self._origin.setdefault(name, "pragmata")

    def __delitem__(self, name: str) -> None:
        del self._items[name]
        self._origin.pop(name, None)

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and self.get(name) is not None

    def __getitem__(self, name: str) -> T:
        item = self.get(name)
        if item is None:
            raise KeyError(name)
        return item

    def names(self) -> list[str]:
        """Every name, built-in and from entry points, sorted."""
        self.scan()
        return sorted(self._items)

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __len__(self) -> int:
        return len(self.names())

    def keys(self) -> list[str]:
        return self.names()

    def origin(self, name: str) -> str:
        """``pragmata`` for a built-in entry, else the distribution (name and version) that provides it."""
        self.get(name)
        return self._origin.get(name, "")
