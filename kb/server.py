"""Start and stop an Oxigraph SPARQL server (``oxigraph serve``, PyPI ``oxigraph``) for a shared world.

:class:`OxigraphServer` runs the server binary as a child process on a
loopback address and waits until it answers — by a bounded count of polls,
never by the clock alone. :func:`serve_kb` puts a knowledge base on it: the
ontology (once) and optionally a scene's world, as one transaction.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import IO, TYPE_CHECKING

from .errors import RemoteError
from .extras import install_hint
from .remote import SharedWorld, SparqlClient, initialize

if TYPE_CHECKING:
    from .knowledge import KnowledgeBase

__all__ = ["OxigraphServer", "free_port", "oxigraph_binary", "serve_kb"]


def oxigraph_binary() -> str:
    """The ``oxigraph`` executable: beside this Python (its venv), else on ``PATH``.

    :raises RemoteError: kind ``unreachable`` if there is none (``pip install 'pragmata[server]'``).
    """
    here = Path(sys.executable).parent / "oxigraph"
    if here.is_file():
        return str(here)
    found = shutil.which("oxigraph")
    if found:
        return found
    raise RemoteError(f"the Oxigraph server is not installed{install_hint('oxigraph')}", kind="unreachable")


def free_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class OxigraphServer:
    """An ``oxigraph serve`` child process.

    :param location: the database folder (``None``: in memory, lost when it stops).
    :param bind: ``HOST:PORT``; only loopback addresses are accepted unless ``public`` is set.
    :param read_only: run ``oxigraph serve-read-only`` (needs ``location``).
    """

    def __init__(self, location: str | Path | None, bind: str, *, read_only: bool = False,
                 public: bool = False) -> None:
        host = bind.rsplit(":", 1)[0]
        if not public and host not in ("127.0.0.1", "localhost", "::1", "[::1]"):
            raise RemoteError(f"--bind {bind}: only loopback addresses are served (127.0.0.1:PORT)",
                              kind="rejected")
        if read_only and location is None:
            raise RemoteError("a read-only server needs a database folder (--location)", kind="rejected")
        self.location = None if location is None else Path(location)
        self.bind = bind
        self.read_only = read_only
        self.url = f"http://{bind}"
        self.proc: subprocess.Popen[bytes] | None = None
        self._err: IO[bytes] | None = None
        self.log = b""

    def start(self, *, polls: int = 1200, interval: float = 0.05) -> "OxigraphServer":
        """Start the server and wait until it answers (at most ``polls`` polls ``interval`` apart).

        :raises RemoteError: if it exits or does not answer within the polls (with its output).
        """
        cmd = [oxigraph_binary(), "serve-read-only" if self.read_only else "serve", "--bind", self.bind]
        if self.location is not None:
            self.location.mkdir(parents=True, exist_ok=True)
            cmd += ["--location", str(self.location)]
        self._err = tempfile.TemporaryFile()  # not a pipe: a detached server must not block on its output
        self.proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=self._err, start_new_session=True)
        client = SparqlClient(self.url, timeout=2.0)
        for _ in range(polls):
            if self.proc.poll() is not None:
                assert self._err is not None
                self._err.seek(0)
                self.log = self._err.read()
                raise RemoteError(f"the Oxigraph server did not start at {self.url}: "
                                  f"{self.log.decode('utf-8', 'replace').strip()}", kind="unreachable",
                                  url=self.url)
            if client.ping():
                return self
            time.sleep(interval)
        self.stop()
        raise RemoteError(f"the Oxigraph server at {self.url} did not answer after {polls} polls",
                          kind="unreachable", url=self.url)

    def stop(self, *, polls: int = 100) -> None:
        """Stop the server (SIGTERM, then SIGKILL after ``polls`` waits) and reap it."""
        p = self.proc
        if p is None:
            return
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
            for _ in range(polls):
                if p.poll() is not None:
                    break
                time.sleep(0.05)
            else:
                p.kill()
        p.wait()
        self.proc = None

    def pause(self) -> None:
        """Freeze the server process (SIGSTOP): it accepts connections and answers nothing."""
        assert self.proc is not None
        os.kill(self.proc.pid, signal.SIGSTOP)

    def resume(self) -> None:
        """Let a paused server run again (SIGCONT)."""
        assert self.proc is not None
        os.kill(self.proc.pid, signal.SIGCONT)

    @property
    def running(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def __enter__(self) -> "OxigraphServer":
        return self.start() if self.proc is None else self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def serve_kb(kb: "KnowledgeBase", client: SparqlClient, scene: str | Path | None = None, *,
             robot: str | None = None) -> tuple[bool, int]:
    """Put ``kb``'s ontology on the server (if it has none yet) and a scene's world (if given).

    The scene goes in as one transaction, and only into an empty world.
    Returns ``(initialized, version)``.

    :raises RemoteError: kind ``mismatch`` for a server with another ontology, ``rejected`` for a
        scene when the server's world is not empty.
    :raises SceneError: for a bad scene file (nothing is written).
    """
    from .scene import load_scene

    fresh = initialize(kb, client)
    shared = SharedWorld(kb, client, name="pragmata serve")
    version = shared.pull()
    if scene is None:
        return fresh, version
    if kb.world.instances():
        raise RemoteError(f"the world on {client.url} is not empty ({len(kb.world.instances())} instances, "
                          f"version {version}); a scene is loaded only into an empty world", kind="rejected",
                          url=client.url)
    try:
        load_scene(kb, scene, robot=robot)
    except BaseException:
        shared.discard()
        raise
    commit = shared.push()
    return fresh, commit.version if commit else version
