"""A robot process for the concurrency tests: ``python worker.py MODE URL NAME [N]``; prints JSON on stdout.

The server's token comes in ``PRAGMATA_KB_TOKEN``. Modes: ``records`` commits N failure facts and N experience records, one
transaction each (retrying on conflicts); ``counter`` increments the world fact
``w:counter pc:count`` N times as soon as the file GO exists (``counter URL NAME N ATTEMPTS GO``), one transaction each (retrying on conflicts); ``fails`` runs the unreachable task
with no replans (it writes ``(unreachable small_bottle right_arm)``);
``waits`` runs the task and, on its first attempt, waits until another robot
has committed before writing — so its write meets a changed basis;
``together GOAL N DIR`` runs GOAL and, on its first attempt, waits until N
robots have run (a file each in DIR) before committing — so all of them worked
on the same version; ``dies STEP`` changes the left arm and a failure fact and
kills itself (SIGKILL) at that step of its commit request (:data:`kb.remote.STEPS`),
after printing the commit's key.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from pathlib import Path

import pyoxigraph as ox
from server_cases import unreachable

from kb import load_kb
from kb.remote import SharedWorld, SparqlClient
from reasoner.run import run_task
from reasoner.shared import run_shared

GOAL = "(on small_bottle tray)"
POLLS = 3000  # at most this many polls, 0.05 s apart, for the other robot's commit


def _quads(quads: tuple[ox.Quad, ...]) -> list[str]:
    return [str(q) for q in quads]


def records(shared: SharedWorld, name: str, n: int, attempts: int) -> dict[str, object]:
    commits = []
    for i in range(n):
        def failure(kb) -> None:  # noqa: ANN001
            kb.world.add_failure(unreachable(why=f"{name} {i}"))

        def experience(kb) -> None:  # noqa: ANN001
            k = len(kb.query("SELECT ?e WHERE { GRAPH w:experience { ?e a pc:Experience } }").rows) + 1
            kb.update(f'INSERT DATA {{ GRAPH w:experience {{ w:experience_{k} a pc:Experience ; '
                      f'pc:template p:_object.pick ; pc:class p:small_bottle ; pc:alternative "{name} {i}" }} }}')

        for work in (failure, experience):
            t = time.perf_counter()
            _, commit = shared.transact(work, attempts=attempts)
            assert commit is not None
            commits.append({"tx": commit.tx, "version": commit.version, "added": _quads(commit.added),
                            "removed": _quads(commit.removed), "seconds": time.perf_counter() - t})
    return {"commits": commits}


def counter(shared: SharedWorld, n: int, attempts: int, go: str) -> dict[str, object]:
    shared.pull()
    print("ready", flush=True)  # loaded: the test starts every client at once by creating the file ``go``
    for _ in range(POLLS):
        if os.path.exists(go):
            break
        time.sleep(0.01)
    commits = []
    for _ in range(n):
        wrote: list[int] = []

        def work(kb) -> None:  # noqa: ANN001 - read the count on the replica, write it one higher
            now = int(kb.query("SELECT ?n WHERE { w:counter pc:count ?n }").column("n")[0] or 0)
            kb.update(f"DELETE WHERE {{ w:counter pc:count ?n }} ; INSERT DATA {{ w:counter pc:count {now + 1} }}")
            wrote.append(now + 1)

        _, commit = shared.transact(work, attempts=attempts)
        assert commit is not None
        commits.append({"tx": commit.tx, "version": commit.version, "added": _quads(commit.added),
                        "removed": _quads(commit.removed), "wrote": wrote[-1]})
    return {"commits": commits}


def fails(shared: SharedWorld) -> dict[str, object]:
    run = run_shared(shared, GOAL, max_replans=0, settings={"execute": False})
    return {"success": run.result.success, "failures": [list(f) for f in run.result.failures],
            "commit": run.commit.tx if run.commit else None, "versions": list(run.versions),
            "written_at": time.time()}


def waits(shared: SharedWorld) -> dict[str, object]:
    attempts: list[dict[str, object]] = []

    def work(kb) -> object:  # noqa: ANN001
        base = shared.version
        res = run_task(kb, GOAL, settings={"execute": False})
        attempts.append({"version": base, "success": res.success, "replans": res.trace.replans,
                         "first_plan": list(res.trace.plans[0].steps) if res.trace.plans else [],
                         "failures": [list(f) for f in res.failures]})
        if len(attempts) == 1:  # make sure another robot commits while this one worked
            for _ in range(POLLS):
                if shared.server_version() != base:
                    break
                time.sleep(0.05)
        return res

    _, commit = shared.transact(work, attempts=3)
    return {"attempts": attempts, "commit": commit.tx if commit else None}


def together(shared: SharedWorld, name: str, goal: str, n: int, folder: str) -> dict[str, object]:
    attempts: list[dict[str, object]] = []

    def work(kb) -> object:  # noqa: ANN001
        res = run_task(kb, goal, settings={"execute": False})
        attempts.append({"version": shared.version, "success": res.success, "ending": res.ending})
        if len(attempts) == 1:  # every robot has read and run before any of them commits
            Path(folder, name).touch()
            for _ in range(POLLS):
                if len(os.listdir(folder)) >= n:
                    break
                time.sleep(0.05)
        return res

    _, commit = shared.transact(work, attempts=3)
    return {"attempts": attempts, "commit": commit.tx if commit else None,
            "version": commit.version if commit else None}


def dies(shared: SharedWorld, step: str) -> dict[str, object]:
    shared.pull()
    shared.kb.world.retract_fact("free", "left_arm")
    shared.kb.world.add_failure(unreachable(why="the client that died"))
    sent = shared.send

    def send(req):  # noqa: ANN001, ANN202 - say the key, then send and die at the step
        print(json.dumps({"tx": req.tx}), flush=True)

        def hook(at: str) -> None:
            if at == step:
                os.kill(os.getpid(), signal.SIGKILL)

        shared.client.fault = hook
        return sent(req)

    shared.send = send  # type: ignore[method-assign]
    shared.push()
    return {"survived": True}


def main(argv: list[str]) -> None:
    mode, url, name = argv[:3]
    shared = SharedWorld(load_kb(use_env=False), SparqlClient(url, token=os.environ["PRAGMATA_KB_TOKEN"]),
                         name=name)
    if mode == "records":
        n = int(argv[3])
        out = records(shared, name, n, attempts=int(argv[4]))
    elif mode == "counter":
        out = counter(shared, int(argv[3]), attempts=int(argv[4]), go=argv[5])
    elif mode == "fails":
        out = fails(shared)
    elif mode == "together":
        out = together(shared, name, argv[3], int(argv[4]), argv[5])
    elif mode == "dies":
        out = dies(shared, argv[3])
    else:
        out = waits(shared)
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1:])
