"""CLI command ``serve`` and the global ``--kb URL`` option (a shared world on a server).

``pragmata serve`` is the server: the process opens the world's pyoxigraph
store (``--location``, else in memory), puts the ontology and (with
``--scene``) a scene's world in it, and answers SPARQL queries and commits on a
loopback address (:mod:`kb.server`) until it gets SIGTERM or Ctrl-C. It prints
its URL once it answers. Commits need the token it keeps in ``--token-file``
(made, readable by this user only, if missing). ``pragmata --kb URL <command>``
(or ``PRAGMATA_KB=URL``) makes any command work on that world.
"""

from __future__ import annotations

import os
import signal
from pathlib import Path
from types import FrameType
from typing import Callable

import click

from kb import load_kb

from .common import PATH, app, echo, handle_errors, ontology_option, scene_option

__all__ = ["serve"]

#: the server's fault-injection hook (for tests): ``stop`` stops the process (SIGSTOP) inside its first
#: commit, before it is applied; ``exit`` ends the process there
FAULT_ENV = "PRAGMATA_SERVER_FAULT"


@app.command()
@click.option("--location", type=PATH, help="Database folder (kept across restarts); default: in memory.")
@click.option("--bind", default="127.0.0.1:7878", help="HOST:PORT to listen on (loopback only).")
@scene_option
@click.option("--robot", "-r", help="Robot replacing the scene's.")
@click.option("--token-file", type=PATH, help="File of the token commits need (made if missing, mode 0600); "
              "default: per address under $XDG_RUNTIME_DIR/pragmata or ~/.cache/pragmata.")
@click.option("--private", is_flag=True, help="Reads need the token too (on a machine shared with others).")
@click.option("--detach", is_flag=True, help="Leave the server running and exit (prints its process id).")
@ontology_option
def serve(location: Path | None, bind: str, scene: Path | None, robot: str | None, token_file: Path | None,
          private: bool, detach: bool, ontology: tuple[Path, ...]) -> None:
    """Serve the shared world (the ontology and a scene's world) on a loopback address; print its URL."""
    from kb.server import WorldServer, commit_scene, default_token_file, open_store, parse_bind, token_for

    with handle_errors():
        host, port = parse_bind(bind)
        tokens = token_file or default_token_file(host, port)
        if detach:
            _detach(location, bind, scene, robot, tokens, private, ontology)
            return
        # the token file first: one others may read refuses the start before the knowledge base loads or a
        # database folder is made
        token = token_for(tokens, create=True)
        kb = load_kb(list(ontology))
        store, fresh = open_store(kb, location)
        if scene is not None:
            commit_scene(store, kb, scene, robot=robot)
        store.fault = _fault()  # armed for the commits of clients only
        server = WorldServer(store, bind, token=token, private=private)

    def _stop(signum: int, frame: FrameType | None) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, _stop)
    try:
        echo(server.url)
        where = f"database {location}" if location is not None else "in memory"
        echo(f"serving the knowledge base at {server.url} ({where}, {'ontology loaded' if fresh else 'same ontology'}"
             f", world version {store.version}); commits need the token in {tokens}"
             f"{' (reads too)' if private else ''}; use it with: pragmata --kb {server.url} ... or "
             f"PRAGMATA_KB={server.url}", err=True)
        server.serve_forever()
    except KeyboardInterrupt:
        echo("stopping the server", err=True)
    finally:
        server.close()
        signal.signal(signal.SIGTERM, previous)


def _fault() -> Callable[[str], None] | None:
    """The server's fault-injection hook named by :data:`FAULT_ENV`, if any (armed for one commit)."""
    how = os.environ.get(FAULT_ENV, "")
    if not how:
        return None
    done: list[bool] = []

    def hook(step: str) -> None:
        if done:
            return
        done.append(True)
        if how == "stop":
            os.kill(os.getpid(), signal.SIGSTOP)
        elif how == "exit":
            os._exit(70)

    return hook


def _detach(location: Path | None, bind: str, scene: Path | None, robot: str | None, tokens: Path, private: bool,
            ontology: tuple[Path, ...]) -> None:
    from .serve_process import ServeProcess

    args = [*(["--scene", str(scene)] if scene else []), *(["--robot", robot] if robot else []),
            *(["--private"] if private else []), *(a for o in ontology for a in ("--ontology", str(o)))]
    proc = ServeProcess(location, bind, token_file=tokens, args=args, detach=True).start()
    assert proc.proc is not None
    echo(proc.url)
    echo(f"server process {proc.proc.pid} keeps running; stop it with: kill {proc.proc.pid}", err=True)
