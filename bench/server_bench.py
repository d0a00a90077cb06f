"""Benchmark of the shared world on ``pragmata serve`` against the embedded store, in the same run.

Starts ``pragmata serve`` on a free loopback port (database on disk) and measures:

1. point queries per second, embedded (pyoxigraph in process) and over HTTP,
   and the world's read (one query) and a commit (one request) of a shared world;
2. a pick-and-place run (``scenes/pick_and_place.yaml``, execution in physics
   included) embedded vs over the server (read, run on the replica, commit),
   interleaved, median of ``--runs`` (target: within 1.3x);
3. how long a failure fact written by robot A takes to be seen by robot B
   (A commits, B polls the version and pulls), median over ``--flows``;
4. a load test: ``--clients`` threads, each committing ``--commits``
   transactions (retrying on conflicts, bounded), on loopback — new failure
   facts (records: merged, no conflicts), changes of one object every client
   rewrites (conflicts, redone), changes of an object of each client's own (no
   conflicts): commits per second, latency per commit (including redos),
   conflicts, and a check that the final graph equals the start plus the
   committed transactions and that the versions are 1, 2, 3, ... with none twice;
5. why the server is the single writer: ``--clients`` threads each increment one
   counter ``--race`` times with raw conditional SPARQL updates (read,
   ``DELETE/INSERT WHERE {value = read}``, "did it apply?", retry) on
   ``oxigraph serve`` (PyPI ``oxigraph``) on disk and in memory: how many of the
   "successful" increments were lost — and the same increments as
   compare-and-set commits on ``pragmata serve`` (one query, one commit each).

Usage::

    python bench/server_bench.py                   # a few minutes
    python bench/server_bench.py --runs 5 --clients 8 --commits 20
"""

from __future__ import annotations

import argparse
import uuid
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import urllib.parse
import urllib.request
from pathlib import Path
from typing import Callable

import pyoxigraph as ox

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))


from kb import KnowledgeBase, load_kb, load_scene  # noqa: E402
from kb.records import FailureReason, FailureRecord  # noqa: E402
from kb.remote import TX_GRAPH, Commit, SharedWorld, SparqlClient, state_quads  # noqa: E402
from kb.commits import CommitRequest  # noqa: E402
from kb.namespaces import CORE, PREFIXES, WORLD  # noqa: E402
from reasoner.cli.common import table_text  # noqa: E402
from reasoner.cli.serve_process import ServeProcess, free_port  # noqa: E402
from reasoner.run import run_task  # noqa: E402
from reasoner.shared import run_shared  # noqa: E402

SCENE = Path(__file__).resolve().parent.parent / "scenes" / "pick_and_place.yaml"
GOAL = "(on small_bottle tray)"
POINT = "SELECT ?p WHERE { w:small_bottle pc:position ?p }"
INT = ox.NamedNode("http://www.w3.org/2001/XMLSchema#integer")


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


TOKENS: dict[str, str] = {}


def connect(url: str) -> SparqlClient:
    return SparqlClient(url, token=TOKENS.get(url))


def serve(location: Path | None) -> ServeProcess:
    srv = ServeProcess(location, token_file=Path(tempfile.mkdtemp()) / "token", args=["--scene", str(SCENE)],
                       env={"PRAGMATA_QUIET": "1"}).start()
    TOKENS[srv.url] = srv.token or ""
    return srv


def fresh_world(url: str, name: str) -> tuple[KnowledgeBase, SharedWorld]:
    kb = load_kb(use_env=False)
    shared = SharedWorld(kb, connect(url), name=name)
    shared.pull()
    return kb, shared


def micro(url: str, n: int) -> list[list[str]]:
    local = load_kb(use_env=False)
    load_scene(local, SCENE)
    client = connect(url)
    rows = []
    e, em = rate(lambda i: local.query(POINT), n)
    r, rm = rate(lambda i: client.query(POINT), n)
    rows.append(["point query (SELECT one pose)", f"{e:,.0f}", f"{em:.3f}", f"{r:,.0f}", f"{rm:.3f}"])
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
    rows.append(["commit a failure fact (one request)", "", "", f"{c:,.0f}", f"{cm:.3f}"])
    return rows


def runs(n: int) -> tuple[list[list[str]], float]:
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
        server = serve(None)  # the same start world on a server of its own (started before the clock)
        try:
            t = time.perf_counter()
            kb = load_kb(use_env=False)
            shared = SharedWorld(kb, connect(server.url), name="bench")
            run = run_shared(shared, GOAL, seed=seed)
            assert run.result.success and run.commit is not None and run.attempts == 1
            srv.append(time.perf_counter() - t)
            srv_kb.append(srv[-1] - run.result.trace.times["total"])
        finally:
            server.stop()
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


LOADS = {"records": "new failure facts", "one": "changes of one object", "own": "changes of each one's object"}


def load(url: str, clients: int, commits: int, kind: str) -> tuple[list[list[str]], bool]:
    start = state_quads(connect(url).dataset())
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
                if kind == "records":  # a new record: merges, never a conflict
                    kb.world.add_failure(unreachable(why=f"client{i} {k}"))
                else:  # a change of an object: needs the object's version it was read at
                    obj = "w:counter" if kind == "one" else f"w:counter_{i}"
                    now = kb.query(f"SELECT ?n WHERE {{ {obj} pc:count ?n }}").column("n")
                    kb.update(f"DELETE WHERE {{ {obj} ?p ?o }}; INSERT DATA {{ {obj} pc:count "
                              f"{int(now[0] or 0) + 1 if now else 1} ; pc:by \"client{i}\" }}")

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
    final = state_quads(connect(url).dataset())
    versions = sorted(c.version for d in done for c in d)
    log = connect(url).query(f"SELECT ?v WHERE {{ GRAPH <{TX_GRAPH}> {{ ?t a pc:Transaction ; pc:version ?v }} }}")
    every = sorted(int(v.value) for (v,) in log.rows)
    distinct = len(set(every)) == len(every) == every[-1] and versions == every[-len(versions):]
    counted = True
    if kind == "one":  # every increment is there: none lost
        got = connect(url).query("SELECT ?n WHERE { w:counter pc:count ?n }").rows
        counted = int(got[0][0].value) == clients * commits
    ok = final == expected and distinct and not errors and counted
    for e in errors:
        print(f"client failed: {type(e).__name__}: {e}", file=sys.stderr)
    n = clients * commits
    lat.sort()
    rows = [[LOADS[kind], str(clients), str(n), f"{n / wall:.1f}", f"{statistics.median(lat) * 1000:.1f}",
             f"{lat[int(0.95 * (len(lat) - 1))] * 1000:.1f}", str(sum(conflicts)),
             "yes" if final == expected and counted else "NO", "yes" if distinct else "NO"]]
    return rows, ok


def oxigraph(location: Path | None) -> tuple[subprocess.Popen[bytes], str]:
    """``oxigraph serve`` (PyPI ``oxigraph``) on a free loopback port, answering (bounded polls)."""
    exe = Path(sys.executable).parent / "oxigraph"
    bind = f"127.0.0.1:{free_port()}"
    cmd = [str(exe), "serve", "--bind", bind, *(["--location", str(location)] if location else [])]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    url = f"http://{bind}"
    for _ in range(1200):
        try:
            if raw(url, "query", "ASK {}"):
                return proc, url
        except OSError:
            time.sleep(0.05)
    proc.kill()
    raise SystemExit(f"oxigraph serve did not answer at {url}")


def raw(url: str, op: str, text: str) -> bytes:
    """One raw SPARQL protocol request (query or update) with the project's prefixes."""
    body = "".join(f"PREFIX {k}: <{v}>\n" for k, v in PREFIXES.items()) + text
    data = urllib.parse.urlencode({op: body}).encode()
    req = urllib.request.Request(f"{url}/{op}", data=data, headers={"Accept": "text/tab-separated-values"})
    with urllib.request.urlopen(req, timeout=60) as resp:
        return resp.read()


def race(url: str, clients: int, each: int) -> tuple[int, int]:
    """``clients`` threads increment one counter ``each`` times (read, conditional update, check, retry) with
    raw SPARQL updates; (increments that reported success, the counter's final value)."""
    raw(url, "update", "INSERT DATA { w:race pc:count 0 }")
    wins = [0] * clients
    barrier = threading.Barrier(clients)

    def worker(k: int) -> None:
        barrier.wait()
        for i in range(each):
            for _ in range(100_000):  # bounded retries: each failed one means another thread's success
                v = int(raw(url, "query", "SELECT ?n WHERE { w:race pc:count ?n }").split()[-1])
                mark = f"w:race_{k}_{i}"
                raw(url, "update", f"DELETE {{ w:race pc:count ?o }} INSERT {{ w:race pc:count ?n . {mark} pc:count ?n }} "
                    f"WHERE {{ w:race pc:count ?o FILTER(?o = {v}) BIND(?o + 1 AS ?n) }}")
                if raw(url, "query", f"ASK {{ {mark} pc:count ?n }}").strip().endswith(b"true"):
                    wins[k] += 1
                    break

    threads = [threading.Thread(target=worker, args=(k,)) for k in range(clients)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    return sum(wins), int(raw(url, "query", "SELECT ?n WHERE { w:race pc:count ?n }").split()[-1])


def commit_race(url: str, clients: int, each: int) -> tuple[int, int, int]:
    """The race's increments as commits on ``pragmata serve``: read the counter and its version (one query),
    one compare-and-set commit, retry on 409; (increments committed, final value, conflicts)."""
    counter, count = ox.NamedNode(WORLD + "race"), ox.NamedNode(CORE + "count")
    connect(url).commit(CommitRequest(uuid.uuid4().hex, "race", {counter.value: 0}, (),
                                      (ox.Quad(counter, count, ox.Literal("0", datatype=INT)),),
                                      frozenset({counter.value})))
    wins, clashes = [0] * clients, [0] * clients
    barrier = threading.Barrier(clients)
    read = (f"SELECT ?n ?v WHERE {{ <{counter.value}> pc:count ?n . "
            f"GRAPH <{WORLD}versions> {{ <{counter.value}> pc:version ?v }} }}")

    def worker(k: int) -> None:
        c = connect(url)
        barrier.wait()
        for _ in range(each):
            for _ in range(100_000):  # bounded retries: each refused one means another client's commit
                n, v = c.query(read).rows[0]
                old = ox.Quad(counter, count, n)
                new = ox.Quad(counter, count, ox.Literal(str(int(n.value) + 1), datatype=INT))
                code, _ = c.commit(CommitRequest(uuid.uuid4().hex, f"race{k}", {counter.value: int(v.value)},
                                                 (old,), (new,), frozenset({counter.value})))
                if code == 200:
                    wins[k] += 1
                    break
                clashes[k] += 1

    threads = [threading.Thread(target=worker, args=(k,)) for k in range(clients)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    final = int(connect(url).query(read).rows[0][0].value)
    return sum(wins), final, sum(clashes)


def races(url: str, clients: int, each: int) -> list[list[str]]:
    t = time.perf_counter()
    wins, final, clashes = commit_race(url, clients, each)
    wall = time.perf_counter() - t
    rows = [["compare-and-set commits, pragmata serve", "on disk", str(clients), str(wins), str(final),
             str(wins - final), f"{wins / wall:.0f}"]]
    with tempfile.TemporaryDirectory() as tmp:
        for store, location in (("on disk", Path(tmp) / "ox"), ("in memory", None)):
            proc, url = oxigraph(location)
            try:
                t = time.perf_counter()
                wins, final = race(url, clients, each)
                wall = time.perf_counter() - t
            finally:
                proc.terminate()
                proc.wait()
            rows.append(["raw conditional update, oxigraph serve", store, str(clients), str(wins), str(final),
                         str(wins - final), f"{wins / wall:.0f}"])
    return rows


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
        server = serve(Path(tmp) / "db")
        try:
            print(f"pragmata serve at {server.url} (database on disk), embedded pyoxigraph in process\n")
            print(table_text(["operation", "embedded /s", "ms", "server /s", "ms"], micro(server.url, args.queries)))
            print()
            rows, ratio = runs(args.runs)
            print(table_text(["run (median of %d)" % args.runs, "embedded s", "server s", "ratio", "same attempts"], rows))
            print(f"within 1.3x: {'yes' if ratio <= 1.3 else 'NO'}\n")
            print(table_text(["knowledge flow (%d times)" % args.flows, "median ms", "max ms", "max polls"],
                             flow(server.url, args.flows)))
            print()
            ok = True
            rows = []
            for kind in LOADS:
                more, good = load(server.url, args.clients, args.commits, kind)
                rows += more
                ok = ok and good
            print(table_text(["load test: transactions", "clients", "commits", "commits/s", "median ms", "p95 ms",
                              "conflicts", "final = start + commits", "versions 1..K once"], rows))
            print()
            race_rows = races(server.url, args.clients, args.race)
            ok = ok and race_rows[0][5] == "0"  # no commit lost
        finally:
            server.stop()
    print(table_text([f"lost updates: {args.clients} clients x {args.race} increments", "store", "clients",
                      "succeeded", "final", "lost", "incr/s"], race_rows))
    if not ok or ratio > 1.3:
        sys.exit(1)


if __name__ == "__main__":
    main()
