"""Benchmark of the knowledge base against raw pyoxigraph, in the same run.

Builds a synthetic knowledge base of about 100k triples as Turtle files in a
temporary folder: a few hundred functional object classes in a ternary tree
below ``p:_object`` (each with a mass and a shape in the typed form: a box
node with an extent node and a pose node), and 10k instances with a pose, a
probability and symbolic facts. Then times, as medians of several runs,
loading, a subclass-closure query and point lookups through pragmata's API
(``load_kb``, ``kb.query``, ``world.pose``, ``kb.get_prop``) beside the same
operations on a plain :class:`pyoxigraph.Store`, and prints a table with the
ratios (pragmata / raw).

Loading is timed twice: *cold* (an empty cache folder: every file parsed and
every value checked, the cache entry written) and *warm* (the entry of an
earlier load of the same files, :mod:`kb.loadcache`: every file parsed, the
checks skipped). Raw loads the same files into one store. A *first* lookup is
the first ``get_prop`` of each class on a knowledge base just loaded warm
(nothing read yet); a warm load leaves every class readable, and the bench
checks that each class's effective properties equal those of a cold load.

A second table shows how the cost grows with the depth of the class
hierarchy: a physical bottle class below a chain of ``--depth`` abstract
classes (default 3000) against a shallow chain of ``--depth / 100`` levels,
both measured in the same run: loading, ``lint`` of every template, and
planning a pick-and-place of that bottle. A ratio near the depth ratio means
linear cost (it was cubic: a 3000-level chain did not finish in 300 s).

Run: ``python bench/kb_bench.py [--classes 300] [--instances 10000] [--depth 3000]``.
"""

from __future__ import annotations

import argparse
import os
import random
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Callable

import pyoxigraph as ox

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from kb import KnowledgeBase, load_kb  # noqa: E402
from kb.namespaces import CORE, OBJ, PREFIXES, WORLD  # noqa: E402
from kb.ontology import PACKAGED_ONTOLOGY, ontology_files  # noqa: E402

#: the environment variable that turns the kb cache off (:data:`kb.loadcache.ENV_VAR`; named here so that the
#: bench also runs on code from before the cache, for a before/after table)
CACHE_SWITCH = "PRAGMATA_KB_CACHE"
#: the clock of every measurement: wall time, or with ``--clock cpu`` this process's CPU time (steadier
#: on a machine other work loads; pyoxigraph parses and queries in the calling thread)
clock: Callable[[], float] = time.perf_counter
HEADER = "".join(f"@prefix {k}: <{v}> .\n" for k, v in PREFIXES.items()) + "\n"
SPARQL_PREFIXES = "".join(f"PREFIX {k}: <{v}>\n" for k, v in PREFIXES.items())


def build(folder: Path, n_classes: int, n_instances: int, seed: int = 7) -> int:
    """Write the synthetic ontology and world into ``folder``; return the number of triples written."""
    rnd = random.Random(seed)
    lines = [HEADER]
    for i in range(n_classes):
        parent = "p:_object" if i == 0 else f"p:bc{(i - 1) // 3}"
        lines.append(
            f"p:bc{i} a owl:Class ; rdfs:subClassOf {parent} ; rdfs:label \"bc{i}\" ;\n"
            f"    pc:mass {rnd.uniform(0.1, 5):.3f} ;\n"
            f"    pc:shape [ a pc:Box ; pc:size [ a pc:Extent ; pc:x {rnd.uniform(0.02, 0.1):.3f} ; "
            f"pc:y {rnd.uniform(0.02, 0.1):.3f} ; pc:z {rnd.uniform(0.05, 0.4):.3f} ] ;\n"
            f"               pc:offset [ a pc:Pose ; pc:z 0.1 ] ] .\n")
    (folder / "classes.ttl").write_text("".join(lines))
    per_file = 2500
    for start in range(0, n_instances, per_file):
        out = [HEADER]
        for i in range(start, min(start + per_file, n_instances)):
            cls = rnd.randrange(n_classes)
            near = " , ".join(f"w:o{rnd.randrange(n_instances)}" for _ in range(4))
            out.append(
                f"w:o{i} a p:bc{cls} ; rdfs:label \"object {i}\" ; rdfs:comment \"synthetic\" ;\n"
                f"    pc:position w:o{i}.pose ;\n"
                f"    pc:probability {rnd.random():.3f} ; p:on w:o{rnd.randrange(n_instances)} ;\n"
                f"    p:near {near} .\n"
                f"w:o{i}.pose a pc:Pose ; pc:x {rnd.uniform(-5, 5):.4f} ; pc:y {rnd.uniform(-5, 5):.4f} ; pc:z 0.75 ; "
                f"pc:yaw {rnd.uniform(-180, 180):.2f} .\n")
        (folder / f"world_{start // per_file:02d}.ttl").write_text("".join(out))
    store = ox.Store()
    for f in sorted(folder.glob("*.ttl")):
        store.load(path=str(f), format=ox.RdfFormat.TURTLE)
    return len(store)


def median_time(fn: Callable[[], object], runs: int) -> float:
    """Median wall time of ``runs`` calls of ``fn``, in seconds."""
    times = []
    for _ in range(runs):
        t0 = clock()
        fn()
        times.append(clock() - t0)
    return statistics.median(times)


def per_call(fn: Callable[[str], object], keys: list[str], runs: int) -> float:
    """Median over ``runs`` of the mean time of ``fn(key)`` across ``keys``, in seconds."""
    def batch() -> None:
        for k in keys:
            fn(k)
    return median_time(batch, runs) / len(keys)


def raw_load(files: list[Path]) -> ox.Store:
    store = ox.Store()
    for f in files:
        store.load(path=str(f), format=ox.RdfFormat.TURTLE)
    return store


def raw_rows(store: ox.Store, text: str) -> ox.QuerySolutions:
    """A SELECT on the raw store."""
    res = store.query(text)
    assert isinstance(res, ox.QuerySolutions)
    return res


def fmt(seconds: float) -> str:
    if seconds >= 1:
        return f"{seconds:.2f} s"
    if seconds >= 1e-3:
        return f"{seconds * 1e3:.1f} ms"
    if seconds >= 1e-5:
        return f"{seconds * 1e6:.0f} µs"
    return f"{seconds * 1e6:.1f} µs"


CHAIN_SCENE = """robot: justin
goal: (on deep_bottle_1 tray)
objects:
  table: {class: table, pose: {x: 0.85, y: 0, z: 0}}
  tray: {class: tray, on: table, at: {x: 0.64, y: -0.06}}
  deep_bottle_1: {class: deep_bottle, on: table, at: {x: 0.58, y: -0.42}}
"""


def build_chain(folder: Path, depth: int) -> Path:
    """An ontology folder with ``deep_bottle`` below ``depth`` abstract classes below ``_bottle``; a scene."""
    lines = [HEADER]
    for i in range(depth):
        parent = "p:_bottle" if i == 0 else f"p:_deep{i - 1}"
        lines.append(f"p:_deep{i} a owl:Class ; rdfs:subClassOf {parent} .\n")
    lines.append(f"p:deep_bottle a owl:Class ; rdfs:subClassOf p:_deep{depth - 1} ; pc:mass 0.3 ;\n"
                 "    pc:shape [ a pc:Cylinder ; pc:radius 0.03 ; pc:height 0.2 ; pc:offset [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.1 ] ] .\n")
    folder.mkdir()
    (folder / "chain.ttl").write_text("".join(lines))
    (folder / "scene.yaml").write_text(CHAIN_SCENE)
    return folder


def depths(depth: int) -> tuple[int, ...]:
    """The chain depths measured: a hundredth, a tenth and all of ``depth``."""
    return tuple(sorted({max(1, depth // 100), max(1, depth // 10), depth}))


def depth_rows(root: Path, depth: int, runs: int) -> list[tuple[str, list[float]]]:
    """(operation, seconds at each of :func:`depths`) for load, lint and plan."""
    from kb import load_scene
    from reasoner.solve import plan_goal
    from reasoner.templates import lint

    out: dict[str, list[float]] = {}
    warm = build_chain(root / "warm-up", 1)  # imports (the body registry, the planner) before any timing
    k = load_kb([warm], use_env=False)
    lint(k)
    load_scene(k, warm / "scene.yaml")
    plan_goal(k, "(on deep_bottle_1 tray)")
    for d in depths(depth):
        folder = build_chain(root / f"chain{d}", d)
        out.setdefault("load (packaged ontology + chain)", []).append(
            median_time(lambda: load_kb([folder], use_env=False), runs))

        def lint_fresh() -> None:
            assert lint(load_kb([folder], use_env=False)) == []

        out.setdefault("lint every template (load included)", []).append(median_time(lint_fresh, runs))

        def plan_fresh() -> None:
            k = load_kb([folder], use_env=False)
            load_scene(k, folder / "scene.yaml")
            assert len(plan_goal(k, "(on deep_bottle_1 tray)").steps) == 2

        out.setdefault("plan pick-and-place of the deep class (load included)", []).append(
            median_time(plan_fresh, runs))
    return list(out.items())


def load_rows(folder: Path, caches: Path, files: list[Path], runs: int
              ) -> tuple[list[tuple[str, float, float]], KnowledgeBase]:
    """Cold, warm and raw loads, interleaved run by run (each run's cache folder under ``caches`` starts
    empty); the last warm knowledge base."""
    cold: list[float] = []
    warm: list[float] = []
    raw: list[float] = []
    last: list[KnowledgeBase] = []
    for i in range(runs):
        t0 = clock()
        raw_load(files)
        raw.append(clock() - t0)
        os.environ["PRAGMATA_CACHE"] = str(caches / str(i))  # empty: a cold load
        t0 = clock()
        k = load_kb([folder], use_env=False)
        cold.append(clock() - t0)
        assert not getattr(k, "cached", False)  # (code without the cache: both loads are cold)
        t0 = clock()
        k = load_kb([folder], use_env=False)
        warm.append(clock() - t0)
        assert getattr(k, "cached", True)
        last[:] = [k]
    t_raw = statistics.median(raw)
    return [("load, cold (empty cache: parse, check every value, write the entry)", statistics.median(cold), t_raw),
            ("load, warm (cache entry of the same files: parse, no checks)", statistics.median(warm), t_raw)], last[0]


def first_lookups(folder: Path, classes: list[str], prop: str, runs: int,
                  raw: Callable[[str], object]) -> tuple[float, float]:
    """Each class's first ``get_prop(class, prop)`` on ``runs`` fresh (warm-loaded) knowledge bases, each
    timed alone and followed by ``raw(class)``: the medians of both over every call. Pairs and medians,
    not sums: on a loaded machine one wait for the CPU would otherwise outweigh hundreds of calls."""
    times, raws = [], []
    for _ in range(runs):
        k = load_kb([folder], use_env=False)
        for c in classes:
            t0 = clock()
            k.get_prop(c, prop)
            t1 = clock()
            raw(c)
            times.append(t1 - t0)
            raws.append(clock() - t1)
    return statistics.median(times), statistics.median(raws)


def raw_node(store: ox.Store, subject: ox.NamedNode, pred: ox.NamedNode) -> list[ox.Quad]:
    """Every quad of the values of ``subject pred``, down through nested blank nodes (what reading
    one typed value takes on the raw store)."""
    out = list(store.quads_for_pattern(subject, pred, None))
    todo = [q.object for q in out if isinstance(q.object, ox.BlankNode)]
    while todo:
        found = list(store.quads_for_pattern(todo.pop(), None, None))
        out += found
        todo += [q.object for q in found if isinstance(q.object, ox.BlankNode)]
    return out


def same_end_state(cold: KnowledgeBase, warm: KnowledgeBase, classes: list[str]) -> None:
    """Every class's effective properties read the same after a cold and after a warm load."""
    for c in classes:
        a, b = cold.effective_props(c), warm.effective_props(c)
        assert {k: (repr(v), s) for k, (v, s) in a.items()} == {k: (repr(v), s) for k, (v, s) in b.items()}, c


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--classes", type=int, default=300)
    ap.add_argument("--instances", type=int, default=10_000)
    ap.add_argument("--runs", type=int, default=5, help="runs per measurement (median)")
    ap.add_argument("--depth", type=int, default=3000, help="levels of the deep subclass chain (0: skip)")
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                    help="wall time, or this process's CPU time (steadier on a loaded machine)")
    args = ap.parse_args(argv)
    global clock
    clock = time.process_time if args.clock == "cpu" else time.perf_counter

    with tempfile.TemporaryDirectory(prefix="pragmata-bench-") as tmp:
        folder = Path(tmp) / "kb"
        folder.mkdir()
        os.environ["PRAGMATA_CACHE"] = str(Path(tmp) / "caches" / "warm-up")
        t0 = clock()
        n = build(folder, args.classes, args.instances)
        files = ontology_files([PACKAGED_ONTOLOGY]) + sorted(folder.glob("*.ttl"))
        print(f"synthetic kb: {n} triples ({args.classes} classes, {args.instances} instances), "
              f"built in {clock() - t0:.1f} s; {args.runs} runs per measurement\n")
        load_kb([folder], use_env=False)  # imports and the code's fingerprint, before any timing
        raw = raw_load(files)
        rows, kb = load_rows(folder, Path(tmp) / "caches", files, args.runs)
        assert len(kb.store) == len(raw), (len(kb.store), len(raw))
        classes = [f"bc{i}" for i in range(args.classes)]
        os.environ[CACHE_SWITCH] = "off"
        same_end_state(load_kb([folder], use_env=False), kb, classes)
        del os.environ[CACHE_SWITCH]

        closure = "SELECT ?x WHERE { ?x a/rdfs:subClassOf* p:bc1 }"
        expect = len(list(raw_rows(raw, SPARQL_PREFIXES + closure)))
        assert len(kb.query(closure).rows) == expect
        rows.append((f"subclass closure ({expect} instances below p:bc1)",
                     median_time(lambda: kb.query(closure), args.runs * 4),
                     median_time(lambda: list(raw_rows(raw, SPARQL_PREFIXES + closure)), args.runs * 4)))

        rnd = random.Random(1)
        names = [f"o{rnd.randrange(args.instances)}" for _ in range(1000)]
        point = "SELECT ?pos WHERE {{ w:{} pc:position ?pos }}"
        rows.append(("point lookup, SPARQL (pose of one instance)",
                     per_call(lambda nm: kb.query(point.format(nm)).rows, names, args.runs),
                     per_call(lambda nm: list(raw_rows(raw, SPARQL_PREFIXES + point.format(nm))), names, args.runs)))
        position = ox.NamedNode(CORE + "position")
        rows.append(("point lookup, world.pose(name) vs quads_for_pattern",
                     per_call(kb.world.pose, names, args.runs),
                     per_call(lambda nm: list(raw.quads_for_pattern(ox.NamedNode(WORLD + nm), position, None)),
                              names, args.runs)))
        mass, shape = ox.NamedNode(CORE + "mass"), ox.NamedNode(CORE + "shape")

        def raw_mass(c: str) -> object:
            return list(raw.quads_for_pattern(ox.NamedNode(OBJ + c), mass, None))

        rows.append(("get_prop(class, 'mass'), first lookup per class", *first_lookups(folder, classes, "mass",
                                                                                      args.runs, raw_mass)))
        rows.append(("get_prop(class, 'mass'), cached", per_call(lambda c: kb.get_prop(c, "mass"), classes, args.runs),
                     per_call(raw_mass, classes, args.runs)))
        assert len(raw_node(raw, ox.NamedNode(OBJ + "bc0"), shape)) == 10  # box, extent, pose
        rows.append(("get_prop(class, 'shape'), first lookup (typed: box, extent, pose) vs reading their quads",
                     *first_lookups(folder, classes, "shape", args.runs,
                                    lambda c: raw_node(raw, ox.NamedNode(OBJ + c), shape))))
        os.environ[CACHE_SWITCH] = "off"  # the depth rows measure the checks themselves
        deep = depth_rows(Path(tmp), args.depth, max(1, args.runs // 2)) if args.depth > 0 else []

    width = max(len(r[0]) for r in rows)
    print(f"{args.clock} clock, medians\n")
    print(f"{'operation'.ljust(width)}  {'pragmata':>10}  {'raw pyoxigraph':>14}  {'ratio':>7}")
    print(f"{'-' * width}  {'-' * 10}  {'-' * 14}  {'-' * 7}")
    for name, a, b in rows:
        print(f"{name.ljust(width)}  {fmt(a):>10}  {fmt(b):>14}  {a / b:>6.2f}x")
    print("\nratio = pragmata / raw pyoxigraph (same store engine; the difference is pragmata's own work: "
          "named graphs per file, hierarchy and world checks, parsing values, caching)")

    def ratio(prefix: str) -> float:
        return next(a / b for name, a, b in rows if name.startswith(prefix))

    first = ratio("get_prop(class, 'mass'), first")
    print(f"\nthe two ratios: load {ratio('load, cold'):.2f}x cold, {ratio('load, warm'):.2f}x warm (target 1.5x); "
          f"first property lookup {first:.2f}x (target 5x)")
    if deep:
        ds = depths(args.depth)
        heads = [f"depth {d}" for d in ds]
        width = max(len(r[0]) for r in deep)
        print("\nsubclass chain depth, same run (a physical class below N abstract levels), medians, "
              "kb cache off\n")
        print(f"{'operation'.ljust(width)}  " + "  ".join(f"{h:>11}" for h in heads)
              + f"  {'ratio ' + str(ds[-1]) + '/' + str(ds[0]):>14}  {'ratio ' + str(ds[-1]) + '/' + str(ds[-2]):>14}")
        print(f"{'-' * width}  " + "  ".join("-" * 11 for _ in heads) + f"  {'-' * 14}  {'-' * 14}")
        for name, ts in deep:
            print(f"{name.ljust(width)}  " + "  ".join(f"{fmt(t):>11}" for t in ts)
                  + f"  {ts[-1] / ts[0]:>13.2f}x  {ts[-1] / ts[-2]:>13.2f}x")
        print(f"\nratios against the shallower chains: {ds[-1] / ds[-2]:g}x the levels cost at most {ds[-1] / ds[-2]:g}x "
              "when the cost is linear; the packaged ontology and the five templates are a fixed cost on top")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
