"""Loading ontology folders and the functional object class hierarchy.

Folders load in order: the packaged ``ontology/``, then the folders of the
environment variable ``PRAGMATA_ONTOLOGY_PATH`` (``:``-separated), then the
ones passed explicitly (``--ontology DIR``). Within a folder, ``*.ttl`` files
load recursively in sorted path order; a file reached twice loads once. Later
files may add classes, subclasses of existing ones, and instances (``w:``
individuals, which join the world graph); a single-valued property a later
file states again for an existing class replaces the earlier value.
"""

from __future__ import annotations

import difflib
import heapq
import os
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Iterable, Sequence

import pyoxigraph as ox

from .errors import OntologyError
from .locate import statement_line, subject_line
from .namespaces import OBJ, ONTOLOGY_GRAPH, OWL, RDFS
from .store import Store

PACKAGED_ONTOLOGY = Path(__file__).resolve().parent.parent / "ontology"
ENV_VAR = "PRAGMATA_ONTOLOGY_PATH"


def ontology_dirs(extra: Sequence[str | Path] = (), *, use_env: bool = True) -> list[Path]:
    """The folders to load, in order: packaged, ``PRAGMATA_ONTOLOGY_PATH``, then ``extra``.

    :raises OntologyError: if a folder does not exist or is not a folder (naming where it came from).
    """
    dirs: list[tuple[Path, str]] = [(PACKAGED_ONTOLOGY, "the packaged ontology")]
    if use_env:
        for part in os.environ.get(ENV_VAR, "").split(":"):
            if part.strip():
                dirs.append((Path(part.strip()), f"from {ENV_VAR}"))
    dirs.extend((Path(d), "given as an extra folder, --ontology") for d in extra)
    out: list[Path] = []
    for d, origin in dirs:
        if not d.exists():
            raise OntologyError(f"ontology folder does not exist ({origin})", path=d)
        if not d.is_dir():
            raise OntologyError(f"not a folder ({origin}); --ontology and {ENV_VAR} take folders of *.ttl files",
                                path=d)
        if d.resolve() not in [o.resolve() for o in out]:
            out.append(d)
    return out


def ontology_files(dirs: Iterable[Path]) -> list[Path]:
    """The ``*.ttl`` files of ``dirs``, recursively, each folder in sorted path order, no repeats."""
    files: list[Path] = []
    seen: set[Path] = set()
    for d in dirs:
        for f in sorted(d.rglob("*.ttl")):
            if f.resolve() not in seen:
                seen.add(f.resolve())
                files.append(f)
    return files


def graph_file(graph: ox.NamedNode | ox.DefaultGraph | None) -> Path | None:
    """The ontology file a named graph was loaded from."""
    if isinstance(graph, ox.NamedNode) and graph.value.startswith(ONTOLOGY_GRAPH):
        return _graph_path(graph.value)
    return None


@lru_cache(maxsize=1024)
def _graph_path(iri: str) -> Path:
    return Path("/" + iri[len(ONTOLOGY_GRAPH):])


@dataclass(frozen=True)
class ClassInfo:
    """One OWL class of the object namespace."""

    name: str
    parents: tuple[str, ...]
    file: Path | None
    line: int | None
    comment: str = ""

    @property
    def abstract(self) -> bool:
        """Abstract functional object classes start with an underscore (the paper's convention)."""
        return self.name.startswith("_")


_CLASSES = f"""
SELECT ?c ?g ?comment WHERE {{
  GRAPH ?g {{ ?c a owl:Class }}
  FILTER(STRSTARTS(STR(?c), "{OBJ}"))
  OPTIONAL {{ ?c rdfs:comment ?comment }}
}}"""

_PARENTS = f"""
SELECT ?c ?parent ?g WHERE {{
  GRAPH ?g {{ ?c rdfs:subClassOf ?parent }}
  FILTER(STRSTARTS(STR(?c), "{OBJ}") && isIRI(?parent))
}}"""


def closest(name: str, candidates: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the closest candidate, or an empty string."""
    match = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.5)
    return f" (did you mean {match[0]!r}?)" if match else ""


def read_hierarchy(store: Store) -> dict[str, ClassInfo]:
    """All classes of the object namespace with their parents, validated."""
    found: dict[str, tuple[Path | None, str]] = {}
    for row in store.query(_CLASSES).rows:
        c, g, comment = row
        name = c.value[len(OBJ):]
        if name not in found or found[name][0] is None:
            found[name] = (graph_file(g), comment.value if comment is not None else "")
    parents: dict[str, list[str]] = {n: [] for n in found}
    for c, parent, g in store.query(_PARENTS).rows:
        name = c.value[len(OBJ):]
        file = graph_file(g)
        if parent.value == OWL + "Thing":
            continue
        if not parent.value.startswith(OBJ):
            raise OntologyError(f"class p:{name} is a subclass of <{parent.value}>, outside the object namespace",
                                path=file, line=statement_line(file, f"p:{name}", "rdfs:subClassOf") if file else None)
        pname = parent.value[len(OBJ):]
        if name not in found:
            raise OntologyError(f"p:{name} has rdfs:subClassOf but is not declared 'a owl:Class'"
                                f"{closest(name, found)}",
                                path=file, line=subject_line(file, f"p:{name}") if file else None)
        if pname not in found:
            raise OntologyError(f"class p:{name} derives from unknown class p:{pname}{closest(pname, found)}",
                                path=file, line=statement_line(file, f"p:{name}", f"p:{pname}") if file else None)
        if pname not in parents[name]:
            parents[name].append(pname)
    classes = {}
    for name, (file, comment) in found.items():
        line = subject_line(file, f"p:{name}") if file else None
        classes[name] = ClassInfo(name, tuple(sorted(parents[name])), file, line, comment)
    _check_cycles(classes)
    return classes


def _check_cycles(classes: dict[str, ClassInfo]) -> None:
    """Raise at the first cycle of parent links (an iterative depth-first search: deep chains are fine)."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    for start in sorted(classes):
        if state.get(start):
            continue
        path: list[str] = [start]
        todo: list[list[str]] = [list(classes[start].parents)]
        state[start] = 1
        while path:
            if not todo[-1]:
                state[path.pop()] = 2
                todo.pop()
                continue
            p = todo[-1].pop(0)
            if state.get(p) == 2:
                continue
            if state.get(p) == 1:
                cyc = " -> ".join(path[path.index(p):] + [p])
                c = classes[p]
                raise OntologyError(f"class hierarchy has a cycle: {cyc}", path=c.file, line=c.line)
            state[p] = 1
            path.append(p)
            todo.append(list(classes[p].parents))


def linearize(classes: dict[str, ClassInfo], name: str) -> tuple[str, ...]:
    """``name`` and its ancestors, most specific first: no class comes after one of its ancestors.

    With one parent per class this is the chain up to the root. With several (``mustard_bottle``
    below ``_solid`` and ``_squeeze_bottle``), each parent's own ancestors come before an ancestor
    they share (``_squeeze_bottle``, ``_bottle``, ``_container`` before ``_object``), so a value or a
    template of ``_container`` wins over one of ``_object``; ties go to the parent named first
    (parents are sorted by name). A topological order of the ancestors: ``O(n log n)`` in their number.
    """
    order: list[str] = []
    seen: dict[str, int] = {}
    frontier = [name]
    while frontier:  # the ancestors, breadth first: their rank breaks ties
        nxt: list[str] = []
        for n in frontier:
            if n not in seen:
                seen[n] = len(seen)
                nxt.extend(classes[n].parents)
        frontier = nxt
    waiting = dict.fromkeys(seen, 0)  # children among the ancestors not yet placed
    for n in seen:
        for p in classes[n].parents:
            waiting[p] += 1
    ready = [(0, name)]
    while ready:
        _, n = heapq.heappop(ready)
        order.append(n)
        for p in classes[n].parents:
            waiting[p] -= 1
            if waiting[p] == 0:
                heapq.heappush(ready, (seen[p], p))
    return tuple(order)
