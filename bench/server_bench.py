"""Benchmark of the shared world on an Oxigraph server against the embedded store, in the same run.

Starts ``oxigraph serve`` on a free loopback port (database on disk) and measures:

1. point queries and updates per second, embedded (pyoxigraph in process) and
   over HTTP (one request each), and the world's read (one query) and commit
   (one conditional update + one check) of a shared world;
2. a pick-and-place run (``scenes/pick_and_place.yaml``, execution in physics
   included) embedded vs over the server (read, run on the replica, commit),
   interleaved, median of ``--runs`` (target: within 1.3x);
3. how long a failure fact written by robot A takes to be seen by robot B
   (A commits, B polls the version and pulls), median over ``--flows``;
4. a load test: ``--clients`` threads, each committing ``--commits``
   transactions (retrying on conflicts, bounded), on loopback — once new
   failure facts (records: no version check), once changes of the world (a
   counter every client rewrites: version check, conflicts): commits per
   second, latency per commit (including retries), conflicts, and a check that
   the final graph equals the start plus the committed transactions and that
   the versions are 1, 2, 3, ... with none twice;
5. why commits take a lock: ``--clients`` threads each increment one counter
   ``--race`` times with raw conditional updates (read, ``DELETE/INSERT WHERE
   {value = read}``, "did it apply?", retry) — on the on-disk server and on an
   in-memory one — and the same under :class:`kb.lock.BakeryLock`: how many of
   the "successful" increments were lost.

Usage::

    python bench/server_bench.py                   # about a minute
    python bench/server_bench.py --runs 5 --clients 8 --commits 20
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Callable

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))


from kb import KnowledgeBase, load_kb, load_scene  # noqa: E402
from kb.records import FailureReason, FailureRecord  # noqa: E402
from kb.remote import TX_GRAPH, Commit, SharedWorld, SparqlClient, state_quads  # noqa: E402
from kb.lock import BakeryLock  # noqa: E402
from kb.namespaces import WORLD  # noqa: E402
from kb.server import OxigraphServer, free_port, serve_kb  # noqa: E402
from reasoner.cli.common import table_text  # noqa: E402
from reasoner.run import run_task  # noqa: E402
from reasoner.shared import run_shared  # noqa: E402

SCENE = Path(__file__).resolve().parent.parent / "scenes" / "pick_and_place.yaml"
GOAL = "(on small_bottle tray)"
POINT = "SELECT ?p WHERE { w:small_bottle pc:position ?p }"


def unreachable(why: str) -> FailureRecord:
    return FailureRecord("unreachable", ("small_bottle", "right_arm"), FailureReason("no_alternative", text=why),
                         depends_on=("small_bottle",))


def rate(fn: Callable[[int], object], n: int) -> tuple[float, float]:
    """(calls per second, median ms per call) of ``fn(i)`` over ``n`` calls."""
    times = []
    for i in range(n):
        t = time.perf_counter()
        fn(i)
        times.append(time.perf_counter() - t)
    return n / sum(times), statistics.median(times) * 1000


def fresh_world(url: str, name: str) -> tuple[KnowledgeBase, SharedWorld]:
    kb = load_kb(use_env=False)
    shared = SharedWorld(kb, SparqlClient(url), name=name)
    shared.pull()
    return kb, shared


def micro(url: str, n: int) -> list[list[str]]:
    local = load_kb(use_env=False)
    load_scene(local, SCENE)
    client = SparqlClient(url)
    rows = []
    for label, emb, rem in [
        ("point query (SELECT one pose)", lambda i: local.query(POINT), lambda i: client.query(POINT)),
        ("update (INSERT DATA one triple)",
         lambda i: local.store.update(f"INSERT DATA {{ w:bench pc:n {i} }}"),
         lambda i: client.update(f"INSERT DATA {{ w:bench pc:n {i} }}")),
    ]:
        e, em = rate(emb, n)
        r, rm = rate(rem, n)
        rows.append([label, f"{e:,.0f}", f"{em:.3f}", f"{r:,.0f}", f"{rm:.3f}"])
    client.update("DELETE WHERE { w:bench pc:n ?n }")
    kb, shared = fresh_world(url, "bench")
    pull, pm = rate(lambda i: shared.pull(), max(5, n // 10))

    def commit(i: int) -> None:
        kb.world.add_failure(unreachable(why=f"bench {i}"))
        shared.push()

    snap = kb.world.snapshot()

    def local_read(i: int) -> None:
        kb.world.restore(snap)
        kb.world.snapshot()

    e, em = rate(local_read, max(5, n // 10))
    c, cm = rate(commit, max(5, n // 10))
    rows.append(["read the world (snapshot / one-query pull)", f"{e:,.0f}", f"{em:.3f}", f"{pull:,.0f}", f"{pm:.3f}"])
    rows.append(["commit a failure fact (lock, versioned update, check: 5 requests)", "", "", f"{c:,.0f}",
                 f"{cm:.3f}"])
    return rows


def runs(url: str, n: int) -> tuple[list[list[str]], float]:
    emb: list[float] = []
    srv: list[float] = []
    emb_kb: list[float] = []  # the run's wall time outside run_task: load the kb and the world, write it back
    srv_kb: list[float] = []
    warm = load_kb(use_env=False)  # imports and the first simulator start-up are not counted
    load_scene(warm, SCENE)
    run_task(warm, GOAL, seed=0)
    def embedded(seed: int) -> int:
        t = time.perf_counter()
        kb = load_kb(use_env=False)
        load_scene(kb, SCENE)
        res = run_task(kb, GOAL, seed=seed)
        assert res.success, res.message
        emb.append(time.perf_counter() - t)
        emb_kb.append(emb[-1] - res.trace.times["total"])
        return len(res.trace.attempts)

    def served(seed: int) -> int:
        client = SparqlClient(url)
        client.update("DROP SILENT DEFAULT; DROP SILENT GRAPH w:failures; DROP SILENT GRAPH w:experience; "
                      "DROP SILENT GRAPH w:transactions")
        serve_kb(load_kb(use_env=False), client, SCENE)  # the same start world on the server
        t = time.perf_counter()
        kb = load_kb(use_env=False)
        shared = SharedWorld(kb, SparqlClient(url), name="bench")
        run = run_shared(shared, GOAL, seed=seed)
        assert run.result.success and run.commit is not None and run.attempts == 1
        srv.append(time.perf_counter() - t)
        srv_kb.append(srv[-1] - run.result.trace.times["total"])
        return len(run.result.trace.attempts)

    same = 0
    for seed in range(n):  # interleaved, alternating which goes first
        a, b = (embedded(seed), served(seed)) if seed % 2 == 0 else (served(seed), embedded(seed))[::-1]
        same += a == b  # the same seed should give the same attempts (unless a planner's clock differs)
    e, s = statistics.median(emb), statistics.median(srv)
    return [["pick-and-place run (load kb, read, plan, ground, execute, write)", f"{e:.2f}", f"{s:.2f}",
             f"{s / e:.2f}x", f"{same}/{n}"],
            ["  of which the knowledge base (load, read the world, write it back)",
             f"{statistics.median(emb_kb):.3f}", f"{statistics.median(srv_kb):.3f}",
             f"{statistics.median(srv_kb) / statistics.median(emb_kb):.2f}x", ""]], s / e


def flow(url: str, n: int) -> list[list[str]]:
    kb_a, a = fresh_world(url, "A")
    _, b = fresh_world(url, "B")
    delays, polls = [], []
    for i in range(n):
        kb_a.world.add_failure(unreachable(why=f"flow {i}"))
        t = time.perf_counter()
        commit = a.push()
        assert commit is not None
        k = 0
        for k in range(1, 1001):  # B polls the version, then pulls
            if b.refresh():
                break
        assert b.version == commit.version
        delays.append(time.perf_counter() - t)
        polls.append(k)
    return [["A writes a failure fact -> B sees it (commit + B's poll and pull)",
             f"{statistics.median(delays) * 1000:.1f}", f"{max(delays) * 1000:.1f}", str(max(polls))]]


def load(url: str, clients: int, commits: int, records: bool) -> tuple[list[list[str]], bool]:
    start = state_quads(SparqlClient(url).dataset())
    done: list[list[Commit]] = [[] for _ in range(clients)]
    lat: list[float] = []
    conflicts = [0] * clients
    attempts = (clients - 1) * commits + 1  # enough: every conflict is another client's commit
    barrier = threading.Barrier(clients)

    errors: list[BaseException] = []

    def client(i: int) -> None:
        try:
            run_client(i)
        except BaseException as e:  # reported below: a client that failed fails the benchmark
            errors.append(e)

    def run_client(i: int) -> None:
        kb, shared = fresh_world(url, f"client{i}")
        barrier.wait()
        for k in range(commits):
            t = time.perf_counter()

            def work(kb: KnowledgeBase, k: int = k) -> None:
                if records:  # a new record: commits on the basis that its name is free
                    kb.world.add_failure(unreachable(why=f"client{i} {k}"))
                else:  # a change of the world: needs the version it was read at
                    kb.update(f"DELETE WHERE {{ w:counter ?p ?o }}; INSERT DATA {{ w:counter pc:count {k} ; "
                              f"pc:by \"client{i}\" }}")

            def count(e: object) -> None:
                conflicts[i] += 1

            _, c = shared.transact(work, attempts=attempts, on_conflict=count)
            assert c is not None
            done[i].append(c)
            lat.append(time.perf_counter() - t)

    threads = [threading.Thread(target=client, args=(i,)) for i in range(clients)]
    t0 = time.perf_counter()
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    wall = time.perf_counter() - t0
    expected = set(start)
    for c in sorted((c for d in done for c in d), key=lambda c: c.version):
        expected = (expected - set(c.removed)) | set(c.added)
    final = state_quads(SparqlClient(url).dataset())
    versions = sorted(c.version for d in done for c in d)
    log = SparqlClient(url).query(f"SELECT ?v WHERE {{ GRAPH <{TX_GRAPH}> {{ ?t a pc:Transaction ; pc:version ?v }} }}")
    every = sorted(int(v.value) for (v,) in log.rows)
    distinct = len(set(every)) == len(every) == every[-1] and versions == every[-len(versions):]
    ok = final == expected and distinct and not errors
    for e in errors:
        print(f"client failed: {type(e).__name__}: {e}", file=sys.stderr)
    n = clients * commits
    lat.sort()
    rows = [["new failure facts" if records else "world changes", str(clients), str(n), f"{n / wall:.1f}", f"{statistics.median(lat) * 1000:.1f}",
             f"{lat[int(0.95 * (len(lat) - 1))] * 1000:.1f}", str(sum(conflicts)),
             "yes" if final == expected else "NO", "yes" if distinct else "NO"]]
    return rows, ok


def race(url: str, clients: int, each: int, *, locked: bool) -> tuple[int, int]:
    """``clients`` threads increment one counter ``each`` times (read, conditional update, check, retry).

    Returns (increments that reported success, the counter's final value); with ``locked``, each
    increment holds the commit lock (:class:`~kb.lock.BakeryLock`) around its conditional update.
    """
    key = f"w:race_{'locked' if locked else 'raw'}"
    SparqlClient(url).update(f"DELETE WHERE {{ {key} pc:count ?n }} ; INSERT DATA {{ {key} pc:count 0 }}")
    wins = [0] * clients
    barrier = threading.Barrier(clients)
    errors: list[BaseException] = []

    def worker(k: int) -> None:
        try:
            c = SparqlClient(url)
            lock = BakeryLock(c, name=f"race{k}", polls=100_000)
            barrier.wait()
            for i in range(each):
                for _ in range(100_000):  # bounded retries: each failed one means another thread's success
                    ticket = lock.acquire() if locked else ""
                    v = int(c.query(f"SELECT ?n WHERE {{ {key} pc:count ?n }}").rows[0][0].value)
                    mark = f"w:race_{k}_{i}"
                    c.update(f"DELETE {{ {key} pc:count ?o }} INSERT {{ {key} pc:count ?n . {mark} pc:count ?n }} "
                             f"WHERE {{ {key} pc:count ?o FILTER(?o = {v}) BIND(?o + 1 AS ?n) }}"
                             + (f" ; {lock.release_text(ticket)}" if locked else ""))
                    if c.query(f"ASK {{ {mark} pc:count ?n }}").boolean:
                        wins[k] += 1
                        break
        except BaseException as e:  # reported below
            errors.append(e)

    threads = [threading.Thread(target=worker, args=(k,)) for k in range(clients)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    for e in errors:
        print(f"race client failed: {type(e).__name__}: {e}", file=sys.stderr)
    final = int(SparqlClient(url).query(f"SELECT ?n WHERE {{ {key} pc:count ?n }}").rows[0][0].value)
    SparqlClient(url).update(f"DELETE {{ ?s pc:count ?n }} WHERE {{ ?s pc:count ?n "
                             f"FILTER(STRSTARTS(STR(?s), \"{WORLD}race_\")) }}")
    return sum(wins), final


def races(url: str, clients: int, each: int) -> tuple[list[list[str]], bool]:
    rows = []
    ok = True
    memory = OxigraphServer(None, f"127.0.0.1:{free_port()}").start()
    try:
        for label, where, locked in [("raw conditional update", url, False), ("raw conditional update", memory.url,
                                                                              False),
                                     ("conditional update under the commit lock", url, True)]:
            t = time.perf_counter()
            wins, final = race(where, clients, each, locked=locked)
            wall = time.perf_counter() - t
            store = "in memory" if where == memory.url else "on disk"
            rows.append([label, store, str(clients), str(wins), str(final), str(wins - final),
                         f"{wins / wall:.0f}"])
            ok = ok and wins == clients * each and (final == wins or not locked)
    finally:
        memory.stop()
    return rows, ok


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--queries", type=int, default=500, help="point queries and updates per store")
    ap.add_argument("--runs", type=int, default=3, help="pick-and-place runs per store")
    ap.add_argument("--flows", type=int, default=20, help="A-to-B knowledge flows timed")
    ap.add_argument("--clients", type=int, default=4, help="concurrent clients in the load test")
    ap.add_argument("--commits", type=int, default=10, help="transactions per client in the load test")
    ap.add_argument("--race", type=int, default=150, help="increments per client in the lost-update race")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        server = OxigraphServer(Path(tmp) / "db", f"127.0.0.1:{free_port()}").start()
        try:
            serve_kb(load_kb(use_env=False), SparqlClient(server.url), SCENE)
            print(f"Oxigraph server at {server.url} (database on disk), embedded pyoxigraph in process\n")
            print(table_text(["operation", "embedded /s", "ms", "server /s", "ms"], micro(server.url, args.queries)))
            print()
            rows, ratio = runs(server.url, args.runs)
            print(table_text(["run (median of %d)" % args.runs, "embedded s", "server s", "ratio", "same attempts"], rows))
            print(f"within 1.3x: {'yes' if ratio <= 1.3 else 'NO'}\n")
            print(table_text(["knowledge flow (%d times)" % args.flows, "median ms", "max ms", "max polls"],
                             flow(server.url, args.flows)))
            print()
            rows, ok = load(server.url, args.clients, args.commits, records=True)
            more, ok2 = load(server.url, args.clients, args.commits, records=False)
            ok = ok and ok2
            print(table_text(["load test: transactions", "clients", "commits", "commits/s", "median ms", "p95 ms", "conflicts",
                              "final = start + commits", "versions 1..K once"], rows + more))
            print()
            rows, ok3 = races(server.url, args.clients, args.race)
            ok = ok and ok3
            print(table_text([f"lost updates: {args.clients} clients x {args.race} increments", "store", "clients",
                              "succeeded", "final", "lost", "incr/s"], rows))
        finally:
            server.stop()
    if not ok or ratio > 1.3:
        sys.exit(1)


if __name__ == "__main__":
    main()
