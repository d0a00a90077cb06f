"""CLI command ``serve`` and the global ``--kb URL`` option (a shared world on a SPARQL server).

``pragmata serve`` starts ``oxigraph serve`` on a loopback address, puts the
ontology and (with ``--scene``) a scene's world on it and prints the URL; if a
SPARQL server already answers there it attaches to it instead (and puts the
scene's world there if its world is empty). ``pragmata --kb URL <command>``
(or ``PRAGMATA_KB=URL``) makes any command work on that world.
"""

from __future__ import annotations

import signal
from pathlib import Path
from types import FrameType
from typing import Annotated, Optional

import typer

from kb import load_kb

from .common import OntologyOpt, SceneOpt, app, handle_errors

__all__ = ["serve"]


@app.command()
def serve(location: Annotated[Optional[Path], typer.Option("--location", help="Database folder (kept across "
                                                           "restarts); default: in memory.", show_default=False)]
          = None,
          bind: Annotated[str, typer.Option("--bind", help="HOST:PORT to listen on (loopback only).")]
          = "127.0.0.1:7878",
          scene: SceneOpt = None,
          robot: Annotated[Optional[str], typer.Option("--robot", "-r", help="Robot replacing the scene's.")] = None,
          detach: Annotated[bool, typer.Option("--detach", help="Leave the server running and exit (prints its "
                                               "process id).")] = False,
          ontology: OntologyOpt = None) -> None:
    """Start a SPARQL server with the ontology and a scene's world (or attach to one); print its URL."""
    from kb.remote import SparqlClient  # the HTTP client: only for this command (an instant CLI otherwise)
    from kb.server import OxigraphServer, serve_kb

    url = f"http://{bind}"
    with handle_errors():
        kb = load_kb(ontology or [])
        client = SparqlClient(url, timeout=30.0)
        if client.ping():
            fresh, version = serve_kb(kb, client, scene, robot=robot)
            typer.echo(url)
            typer.echo(f"attached to the SPARQL server at {url} ({'ontology loaded' if fresh else 'same ontology'}"
                       f"; world version {version})", err=True)
            return

    def _stop(signum: int, frame: FrameType | None) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, _stop)  # from here on, SIGTERM stops the child too
    server: "OxigraphServer | None" = None
    try:
        with handle_errors():
            server = OxigraphServer(location, bind).start()
            fresh, version = serve_kb(kb, client, scene, robot=robot)
        assert server.proc is not None
        typer.echo(url)
        where = f"database {location}" if location is not None else "in memory"
        typer.echo(f"Oxigraph serving the knowledge base at {url} ({where}, world version {version}); "
                   f"use it with: pragmata --kb {url} ... or PRAGMATA_KB={url}", err=True)
        if detach:
            typer.echo(f"server process {server.proc.pid} keeps running; stop it with: kill {server.proc.pid}",
                       err=True)
            server.proc = None  # leave it running
            return
        server.proc.wait()
        typer.echo("the server stopped", err=True)
        raise typer.Exit(1)
    except KeyboardInterrupt:
        typer.echo("stopping the server", err=True)
    finally:
        if server is not None:
            server.stop()
        signal.signal(signal.SIGTERM, previous)
