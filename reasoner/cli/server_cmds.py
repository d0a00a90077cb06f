"""CLI command ``serve`` and the global ``--kb URL`` option (a shared world on a SPARQL server).

``pragmata serve`` starts ``oxigraph serve`` on a loopback address, puts the
ontology and (with ``--scene``) a scene's world on it and prints the URL; if a
SPARQL server already answers there it attaches to it instead (and puts the
scene's world there if its world is empty). ``pragmata --kb URL <command>``
(or ``PRAGMATA_KB=URL``) makes any command work on that world; ``pragmata --kb
URL unlock`` removes the commit lock tickets a crashed client left there.
"""

from __future__ import annotations

import signal
from pathlib import Path
from types import FrameType

import click

from kb import load_kb

from .common import PATH, app, echo, fail, handle_errors, ontology_option, scene_option
from .shared_kb import url as shared_url

__all__ = ["serve", "unlock"]


@app.command()
@click.option("--location", type=PATH, help="Database folder (kept across restarts); default: in memory.")
@click.option("--bind", default="127.0.0.1:7878", help="HOST:PORT to listen on (loopback only).")
@scene_option
@click.option("--robot", "-r", help="Robot replacing the scene's.")
@click.option("--detach", is_flag=True, help="Leave the server running and exit (prints its process id).")
@ontology_option
def serve(location: Path | None, bind: str, scene: Path | None, robot: str | None, detach: bool,
          ontology: tuple[Path, ...]) -> None:
    """Start a SPARQL server with the ontology and a scene's world (or attach to one); print its URL."""
    from kb.lock import break_lock
    from kb.remote import SparqlClient  # the HTTP client: only for this command (an instant CLI otherwise)
    from kb.server import OxigraphServer, serve_kb

    url = f"http://{bind}"
    with handle_errors():
        kb = load_kb(list(ontology))
        client = SparqlClient(url, timeout=30.0)
        if client.ping():
            fresh, version = serve_kb(kb, client, scene, robot=robot)
            echo(url)
            echo(f"attached to the SPARQL server at {url} ({'ontology loaded' if fresh else 'same ontology'}"
                       f"; world version {version})", err=True)
            return

    def _stop(signum: int, frame: FrameType | None) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, _stop)  # from here on, SIGTERM stops the child too
    server: "OxigraphServer | None" = None
    try:
        with handle_errors():
            server = OxigraphServer(location, bind).start()
            stale = break_lock(client)  # no client of this new server holds a ticket: those are a previous run's
            if stale:
                echo(f"removed {len(stale)} commit lock ticket(s) of a previous run: "
                     f"{', '.join(t.describe() for t in stale)}", err=True)
            fresh, version = serve_kb(kb, client, scene, robot=robot)
        assert server.proc is not None
        echo(url)
        where = f"database {location}" if location is not None else "in memory"
        echo(f"Oxigraph serving the knowledge base at {url} ({where}, world version {version}); "
                   f"use it with: pragmata --kb {url} ... or PRAGMATA_KB={url}", err=True)
        if detach:
            echo(f"server process {server.proc.pid} keeps running; stop it with: kill {server.proc.pid}",
                       err=True)
            server.proc = None  # leave it running
            return
        server.proc.wait()
        echo("the server stopped", err=True)
        raise click.exceptions.Exit(1)
    except KeyboardInterrupt:
        echo("stopping the server", err=True)
    finally:
        if server is not None:
            server.stop()
        signal.signal(signal.SIGTERM, previous)


@app.command()
def unlock() -> None:
    """Remove the commit lock's tickets from the shared world (--kb): for clients that crashed while committing.

    Prints each ticket removed (client, process id, host). Run it only when no client is committing:
    a live client's ticket removed lets another commit at the same time.
    """
    from kb.lock import break_lock
    from kb.remote import SparqlClient

    address = shared_url()
    if address is None:
        raise fail("unlock works on a shared world: give its server with --kb URL (or PRAGMATA_KB)")
    with handle_errors():
        gone = break_lock(SparqlClient(address, timeout=30.0))
    for t in gone:
        echo(f"removed {t.describe()}")
    echo(f"{len(gone)} ticket(s) removed; the commit lock of {address} is free", err=True)
