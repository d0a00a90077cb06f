"""Loading ontology folders and the functional object class hierarchy.

Folders load in order: the packaged ``ontology/`` (package data of the
``ontology`` package, found through :mod:`kb.resources`), then the folders of the
environment variable ``PRAGMATA_ONTOLOGY_PATH`` (``:``-separated), then the
ones passed explicitly (``--ontology DIR``). Within a folder, ``*.ttl`` files
load recursively in sorted path order; a file reached twice loads once. Later
files may add classes, subclasses of existing ones, and instances (``w:``
individuals, which join the world graph); a single-valued property a later
file states again for an existing class replaces the earlier value. A class
is declared (``a owl:Class``, ``rdfs:subClassOf``) by one file; another file
may declare it again only with ``pc:refinement`` (:func:`read_hierarchy`).
Classes may live in a user's own namespace, named ``prefix.local``
(:class:`~kb.namespaces.ClassNames`; ``docs/user-ontology.md``).
"""

from __future__ import annotations

import difflib
import heapq
import re
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Sequence

import pyoxigraph as ox

from .errors import ClassDeclarationError, KbWarning, OntologyError, where
from .locate import statement_line, text_line
from .namespaces import OBJ, ONTOLOGY_GRAPH, OWL, PREFIXES, RESERVED, ClassNames
from .resources import package_path
from .store import Store

#: the packaged ontology: the package data of the ``ontology`` package (the repository's ``ontology/`` folder)
PACKAGED_ONTOLOGY = package_path("ontology")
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
            real = f.resolve()
            if real not in seen:
                seen.add(real)
                files.append(f)
    return files


def graph_file(graph: ox.NamedNode | ox.DefaultGraph | None) -> Path | None:
    """The ontology file a named graph was loaded from (remembered per graph: lookups ask for every quad)."""
    try:
        return _GRAPH_FILES[graph]
    except KeyError:
        pass
    found = None
    if isinstance(graph, ox.NamedNode) and graph.value.startswith(ONTOLOGY_GRAPH):
        found = Path("/" + graph.value[len(ONTOLOGY_GRAPH):])
    if len(_GRAPH_FILES) >= 4096:  # a process that loads many folders (the tests)
        _GRAPH_FILES.clear()
    _GRAPH_FILES[graph] = found
    return found


_GRAPH_FILES: dict[ox.NamedNode | ox.DefaultGraph | None, Path | None] = {}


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
        """Abstract functional object classes start with an underscore (the paper's convention; ``my._pouch``
        in a user's namespace)."""
        return self.name.rsplit(".", 1)[-1].startswith("_")


_CLASSES = """
SELECT ?c ?g ?comment WHERE {
  GRAPH ?g { ?c a owl:Class }
  FILTER(isIRI(?c))
  OPTIONAL { ?c rdfs:comment ?comment }
}"""

_PARENTS = """
SELECT ?c ?parent ?g WHERE {
  GRAPH ?g { ?c rdfs:subClassOf ?parent }
  FILTER(isIRI(?c) && isIRI(?parent))
}"""

_REFINEMENTS = """
SELECT ?c ?why ?g WHERE { GRAPH ?g { ?c pc:refinement ?why } FILTER(isIRI(?c)) }"""

#: a local name of a class in a user's namespace (no ``.``: it separates a template's action name)
_LOCAL = re.compile(r"[a-z_][a-z0-9_\-]*\Z")
_PREFIX = re.compile(r"[a-z][a-z0-9_\-]*\Z")


def closest(name: str, candidates: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the closest candidate, or an empty string."""
    match = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.5)
    return f" (did you mean {match[0]!r}?)" if match else ""


@dataclass(frozen=True)
class Hierarchy:
    """What :func:`read_hierarchy` finds: the classes, their names, and the deliberate refinements."""

    classes: dict[str, ClassInfo]
    names: ClassNames
    #: one per file that refines a class another file declares (``pc:refinement``)
    warnings: tuple[KbWarning, ...] = ()


def _reserved(iri: str) -> bool:
    return any(iri.startswith(ns) for ns in RESERVED)


def _curie_in(store: Store, file: Path | None, iri: str) -> str:
    """How ``file`` writes ``iri`` (its longest matching ``@prefix``), for locating lines."""
    best = ("", "")
    for prefix, ns in store.prefixes_of(file).items():
        if iri.startswith(ns) and len(ns) > len(best[1]):
            best = (prefix, ns)
    return f"{best[0]}:{iri[len(best[1]):]}" if best[1] else f"<{iri}>"


def _line_of(store: Store, file: Path | None, iri: str, predicate: str | None = None) -> int | None:
    if file is None:
        return None
    curie = _curie_in(store, file, iri)
    return statement_line(file, curie, predicate) or text_line(file, curie if curie[0] != "<" else iri)


def _namespaces(store: Store, declared: dict[str, list[Path | None]], rank: Callable[[Path | None], int]
                ) -> tuple[ClassNames, dict[str, Path | None]]:
    """The prefixes of users' class namespaces, from the ``@prefix`` of the files declaring their classes.

    :raises ClassDeclarationError: a class whose file binds no prefix to its namespace, a prefix that
        is not a lowercase name or is reserved, one prefix for two namespaces
    """
    by_prefix: dict[str, tuple[str, Path | None]] = {}
    by_ns: dict[str, str] = {}
    for iri, files in sorted(declared.items(), key=lambda kv: (rank(kv[1][0]), kv[0])):
        if iri.startswith(OBJ):
            continue
        file = files[0]
        options = [(p, ns) for p, ns in store.prefixes_of(file).items()
                   if iri.startswith(ns) and len(iri) > len(ns)]
        if not options:
            raise ClassDeclarationError(
                f"class <{iri}> is in a namespace this file binds no @prefix to; declare one "
                f"(e.g. @prefix my: <{iri[:max(iri.rfind('#'), iri.rfind('/')) + 1]}> .): outside Turtle the "
                "class is named prefix.local", kind="prefix", path=file,
                line=text_line(file, iri) if file else None)
        prefix, ns = max(options, key=lambda o: len(o[1]))
        if ns in by_ns:
            continue  # the namespace's first prefix names it
        line = text_line(file, f"@prefix {prefix}:") if file else None
        if not _PREFIX.match(prefix) or prefix in PREFIXES:
            why = (f"'{prefix}:' is one of the project's prefixes ({', '.join(f'{k}:' for k in PREFIXES)})"
                   if prefix in PREFIXES else f"'{prefix}:' is not a lowercase name")
            raise ClassDeclarationError(f"@prefix {prefix}: <{ns}> names a namespace of classes, but {why}; "
                                        "choose another prefix", kind="prefix", path=file, line=line)
        if prefix in by_prefix:
            other_ns, other_file = by_prefix[prefix]
            other = (str(other_file), text_line(other_file, f"@prefix {prefix}:") if other_file else None)
            raise ClassDeclarationError(f"@prefix {prefix}: <{ns}> names a namespace of classes, but {prefix}: "
                                        f"already names <{other_ns}> at {where(*other)}; use another prefix",
                                        kind="prefix", path=file, line=line, other=other)
        by_prefix[prefix] = (ns, file)
        by_ns[ns] = prefix
    return ClassNames({p: ns for p, (ns, _) in by_prefix.items()}), {p: f for p, (_, f) in by_prefix.items()}


def read_hierarchy(store: Store) -> Hierarchy:
    """All functional object classes with their parents, validated.

    Classes are the ``owl:Class`` IRIs outside the core, world and W3C namespaces: those of ``p:``
    and of users' own namespaces (named ``prefix.local``, :class:`~kb.namespaces.ClassNames`).
    A class is declared (``a owl:Class``, ``rdfs:subClassOf``) in one file; another file that
    declares it too must say it means to (``p:x pc:refinement "why"``): it then refines the class,
    with a warning naming both files. Without that statement it is refused at its file and line,
    naming the first declaration: a user's class that happens to share a packaged class's IRI is
    never merged into it.

    :raises OntologyError: a subclass of an unknown class or of a class outside the object
        namespaces, a subclass not declared ``a owl:Class``, a cycle
    :raises ClassDeclarationError: a class declared twice without ``pc:refinement``, a refinement of
        nothing, a namespace without a usable prefix, a bad local name
    """
    order = {f: i for i, f in enumerate(store.resolved)}

    def rank(f: Path | None) -> int:
        return order.get(f, len(order)) if f is not None else -1

    declared: dict[str, list[Path | None]] = {}  # class IRI -> the files with ``a owl:Class``, load order
    comments: dict[str, str] = {}
    for c, g, comment in store.query(_CLASSES).rows:
        if _reserved(c.value):
            continue
        files = declared.setdefault(c.value, [])
        if graph_file(g) not in files:
            files.append(graph_file(g))
        if comment is not None and c.value not in comments:
            comments[c.value] = comment.value
    for files in declared.values():
        files.sort(key=rank)
    names, prefix_files = _namespaces(store, declared, rank)
    subclass_rows = [(c.value, parent.value, graph_file(g)) for c, parent, g in store.query(_PARENTS).rows
                     if not _reserved(c.value)]
    declaring: dict[str, list[Path | None]] = {iri: list(files) for iri, files in declared.items()}
    for c, _, file in subclass_rows:
        if c in declaring and file not in declaring[c]:
            declaring[c].append(file)
    refinements: dict[tuple[str, Path | None], str] = {
        (c.value, graph_file(g)): why.value for c, why, g in store.query(_REFINEMENTS).rows}
    warnings: list[KbWarning] = []
    for (iri, file), why in sorted(refinements.items(), key=lambda kv: (kv[0][0], rank(kv[0][1]))):
        owner = declared.get(iri, [None])[0] if iri in declared else None
        if iri not in declared or owner == file:
            what = "no file declares it" if iri not in declared else "this file is the one that declares it"
            raise ClassDeclarationError(f"{_curie_in(store, file, iri)} pc:refinement: {what}; a refinement "
                                        "states more about a class another file declares", kind="refinement",
                                        path=file, line=_line_of(store, file, iri, "pc:refinement"))
        first = (str(owner), _line_of(store, owner, iri))
        warnings.append(KbWarning("refinement", f"{_curie_in(store, file, iri)} refines the class declared at "
                                  f"{where(*first)}: {why}", path=None if file is None else str(file),
                                  line=_line_of(store, file, iri), others=(first,)))
    for iri, files in declaring.items():
        owner = files[0]
        for file in files[1:]:
            if (iri, file) in refinements:
                continue
            first = (str(owner), _line_of(store, owner, iri))
            curie = _curie_in(store, file, iri)
            raise ClassDeclarationError(
                f"{curie} is already declared at {where(*first)}; a second class of the same IRI would merge into "
                f"it. Give yours another name (or a namespace of your own: @prefix my: <...>), or, to refine "
                f"that class on purpose, state it in this file: {curie} pc:refinement \"why\" .",
                kind="collision", path=file, line=_line_of(store, file, iri), other=first)
    found: dict[str, tuple[Path | None, str, str]] = {}  # name -> (file, comment, iri)
    for iri, files in declared.items():
        name = names.name(iri)
        assert name is not None
        if not iri.startswith(OBJ):
            local = iri[len(names.prefixes[name.split(".", 1)[0]]):]
            if not _LOCAL.match(local):
                raise ClassDeclarationError(f"class {_curie_in(store, files[0], iri)}: the local name {local!r} "
                                            "must be lowercase letters, digits, '_' and '-' (no '.')", kind="name",
                                            path=files[0], line=_line_of(store, files[0], iri))
        found[name] = (files[0], comments.get(iri, ""), iri)
    clash = sorted(set(names.prefixes) & set(found))
    if clash:
        file = prefix_files[clash[0]]
        raise ClassDeclarationError(f"@prefix {clash[0]}: names a namespace of classes, but {clash[0]!r} is also a "
                                    f"class of p:, and names such as '{clash[0]}.x' would mean both; choose another "
                                    "prefix", kind="prefix", path=file,
                                    line=text_line(file, f"@prefix {clash[0]}:") if file else None)
    parents: dict[str, list[str]] = {n: [] for n in found}
    for c, parent, file in subclass_rows:
        name = names.local(c)
        curie = _curie_in(store, file, c)
        if parent == OWL + "Thing":
            continue
        pname = names.name(parent)
        if pname is None or _reserved(parent):
            raise OntologyError(f"class {curie} is a subclass of <{parent}>, outside the object namespaces",
                                path=file, line=_line_of(store, file, c, "rdfs:subClassOf"))
        if name not in found:
            raise OntologyError(f"{curie} has rdfs:subClassOf but is not declared 'a owl:Class'"
                                f"{closest(name, found)}", path=file, line=_line_of(store, file, c))
        if pname not in found:
            raise OntologyError(f"class {curie} derives from unknown class {_curie_in(store, file, parent)}"
                                f"{closest(pname, found)}",
                                path=file, line=_line_of(store, file, c, _curie_in(store, file, parent)))
        if pname not in parents[name]:
            parents[name].append(pname)
    classes = {}
    for name, (file, comment, iri) in found.items():
        classes[name] = ClassInfo(name, tuple(sorted(parents[name])), file, _line_of(store, file, iri), comment)
    _check_cycles(classes)
    return Hierarchy(classes, names, tuple(warnings))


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
    several = False
    while frontier:  # the ancestors, breadth first: their rank breaks ties
        nxt: list[str] = []
        for n in frontier:
            if n not in seen:
                seen[n] = len(seen)
                nxt.extend(classes[n].parents)
                several = several or len(classes[n].parents) > 1
        frontier = nxt
    if not several:  # one parent each: the chain itself
        return tuple(seen)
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
