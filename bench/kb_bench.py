"""Benchmark of the knowledge base against raw pyoxigraph, in the same run.

Builds a synthetic knowledge base of about 100k triples as Turtle files in a
temporary folder: a few hundred functional object classes in a ternary tree
below ``p:_object`` (each with a mass and a shape), and 10k instances with a
pose, a probability and symbolic facts. Then times, as medians of several
runs, loading, a subclass-closure query and point lookups through pragmata's
API (``load_kb``, ``kb.query``, ``world.pose``, ``kb.get_prop``) beside the
same operations on a plain :class:`pyoxigraph.Store`, and prints a table with
the ratios (pragmata / raw).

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
            f"    pc:shape [ a pc:Cylinder ; pc:radius {rnd.uniform(0.02, 0.1):.3f} ; "
            f"pc:height {rnd.uniform(0.05, 0.4):.3f} ; pc:offset [ a pc:Pose ; pc:x 0.0 ; pc:y 0.0 ; pc:z 0.1 ] ] .\n")
    (folder / "classes.ttl").write_text("".join(lines))
    per_file = 2500
    for start in range(0, n_instances, per_file):
        out = [HEADER]
        for i in range(start, min(start + per_file, n_instances)):
            cls = rnd.randrange(n_classes)
            near = " , ".join(f"w:o{rnd.randrange(n_instances)}" for _ in range(4))
            out.append(
                f"w:o{i} a p:bc{cls} ; rdfs:label \"object {i}\" ; rdfs:comment \"synthetic\" ;\n"
                f"    pc:position \"{rnd.uniform(-5, 5):.4f} {rnd.uniform(-5, 5):.4f} 0.75 0 0 "
                f"{rnd.uniform(-180, 180):.2f}\" ;\n"
                f"    pc:probability {rnd.random():.3f} ; p:on w:o{rnd.randrange(n_instances)} ;\n"
                f"    p:near {near} .\n")
        (folder / f"world_{start // per_file:02d}.ttl").write_text("".join(out))
    store = ox.Store()
    for f in sorted(folder.glob("*.ttl")):
        store.load(path=str(f), format=ox.RdfFormat.TURTLE)
    return len(store)


def median_time(fn: Callable[[], object], runs: int) -> float:
    """Median wall time of ``runs`` calls of ``fn``, in seconds."""
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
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


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--classes", type=int, default=300)
    ap.add_argument("--instances", type=int, default=10_000)
    ap.add_argument("--runs", type=int, default=5, help="runs per measurement (median)")
    ap.add_argument("--depth", type=int, default=3000, help="levels of the deep subclass chain (0: skip)")
    args = ap.parse_args(argv)

    with tempfile.TemporaryDirectory(prefix="pragmata-bench-") as tmp:
        folder = Path(tmp)
        t0 = time.perf_counter()
        n = build(folder, args.classes, args.instances)
        files = ontology_files([PACKAGED_ONTOLOGY]) + sorted(folder.glob("*.ttl"))
        print(f"synthetic kb: {n} triples ({args.classes} classes, {args.instances} instances), "
              f"built in {time.perf_counter() - t0:.1f} s; {args.runs} runs per measurement\n")

        rows: list[tuple[str, float, float]] = []
        kb_holder: list[KnowledgeBase] = []

        def load_pragmata() -> None:
            kb_holder[:] = [load_kb([folder], use_env=False)]

        t_kb = median_time(load_pragmata, args.runs)
        raw = raw_load(files)
        t_raw = median_time(lambda: raw_load(files), args.runs)
        rows.append(("load (all Turtle files)", t_kb, t_raw))
        kb = kb_holder[0]
        assert len(kb.store) == len(raw), (len(kb.store), len(raw))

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
        classes = [f"bc{i}" for i in range(args.classes)]
        mass = ox.NamedNode(CORE + "mass")

        def cold_get_prop() -> None:
            kb._values.clear()
            kb._raw.clear()
            for c in classes:
                kb.get_prop(c, "mass")

        t_cold = median_time(cold_get_prop, args.runs) / len(classes)
        t_warm = per_call(lambda c: kb.get_prop(c, "mass"), classes, args.runs)
        t_rawp = per_call(lambda c: list(raw.quads_for_pattern(ox.NamedNode(OBJ + c), mass, None)), classes,
                          args.runs)
        rows.append(("get_prop(class, 'mass'), first lookup per class", t_cold, t_rawp))
        rows.append(("get_prop(class, 'mass'), cached", t_warm, t_rawp))
        deep = depth_rows(folder, args.depth, max(1, args.runs // 2)) if args.depth > 0 else []

    width = max(len(r[0]) for r in rows)
    print(f"{'operation'.ljust(width)}  {'pragmata':>10}  {'raw pyoxigraph':>14}  {'ratio':>7}")
    print(f"{'-' * width}  {'-' * 10}  {'-' * 14}  {'-' * 7}")
    for name, a, b in rows:
        print(f"{name.ljust(width)}  {fmt(a):>10}  {fmt(b):>14}  {a / b:>6.2f}x")
    print("\nratio = pragmata / raw pyoxigraph (same store engine; the difference is pragmata's own work: "
          "named graphs per file, hierarchy and world checks, parsing values, caching)")
    if deep:
        ds = depths(args.depth)
        heads = [f"depth {d}" for d in ds]
        width = max(len(r[0]) for r in deep)
        print(f"\nsubclass chain depth, same run (a physical class below N abstract levels), medians\n")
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
