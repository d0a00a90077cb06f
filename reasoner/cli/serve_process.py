"""``pragmata serve`` as a child process: for ``serve --detach``, the tests and the benchmark.

:class:`ServeProcess` starts ``python -m reasoner.cli serve`` on a loopback
port and waits for the URL line it prints once it answers (the line comes, or
the process ends: no clock decides). It can pause (SIGSTOP), resume (SIGCONT),
kill and stop the server.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import IO, Sequence

from kb.errors import RemoteError
from kb.server import token_for

__all__ = ["ServeProcess", "free_port"]


def free_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class ServeProcess:
    """A ``pragmata serve`` child process.

    :param location: the database folder (``None``: in memory, lost when it stops).
    :param bind: ``HOST:PORT`` (default: a free port on 127.0.0.1).
    :param token_file: where the server keeps its token (default: beside ``location``, else its default).
    :param args: more options of ``pragmata serve`` (``--scene``, ``--private``, ``-o``, ...).
    :param env: more environment variables for the child (e.g. a fault-injection hook).
    :param detach: start it in a session of its own (it outlives this process and its terminal). Not for
        a server that is paused (SIGSTOP): Linux continues a stopped process whose process group is
        orphaned when a task of that group exits, and a session of its own is such a group.
    """

    def __init__(self, location: str | Path | None, bind: str | None = None, *, token_file: Path | None = None,
                 args: Sequence[str] = (), env: dict[str, str] | None = None, detach: bool = False) -> None:
        self.location = None if location is None else Path(location)
        self.bind = bind or f"127.0.0.1:{free_port()}"
        self.url = f"http://{self.bind}"
        if token_file is None and self.location is not None:
            token_file = self.location.parent / f"{self.location.name}.token"
        self.token_file = token_file
        self.args = tuple(args)
        self.env = dict(env or {})
        self.detach = detach
        self.proc: subprocess.Popen[bytes] | None = None
        self.token: str | None = None
        self.log = ""
        self._err: IO[bytes] | None = None

    def command(self) -> list[str]:
        cmd = [sys.executable, "-m", "reasoner.cli", "serve", "--bind", self.bind, *self.args]
        if self.location is not None:
            cmd += ["--location", str(self.location)]
        if self.token_file is not None:
            cmd += ["--token-file", str(self.token_file)]
        return cmd

    def start(self) -> "ServeProcess":
        """Start the server and wait for its URL line.

        :raises RemoteError: kind ``unreachable`` if it ends first (with what it wrote to stderr).
        """
        self._err = tempfile.TemporaryFile()  # not a pipe: a detached server must not block on its output
        self.proc = subprocess.Popen(self.command(), stdout=subprocess.PIPE, stderr=self._err,
                                     stdin=subprocess.DEVNULL, start_new_session=self.detach, env={**os.environ, **self.env})
        assert self.proc.stdout is not None
        line = self.proc.stdout.readline().decode("utf-8", "replace").strip()
        if line != self.url:
            self.proc.wait()
            self._err.seek(0)
            self.log = self._err.read().decode("utf-8", "replace").strip()
            raise RemoteError(f"pragmata serve did not start at {self.url}: {self.log or line}", kind="unreachable",
                              url=self.url)
        if self.token_file is not None:
            self.token = token_for(self.token_file)
        return self

    def stderr(self) -> str:
        """What the server wrote to stderr so far."""
        if self._err is None:
            return ""
        self._err.seek(0)
        return self._err.read().decode("utf-8", "replace")

    def stop(self, *, polls: int = 200) -> None:
        """Stop the server (SIGCONT and SIGTERM, then SIGKILL after ``polls`` waits) and reap it."""
        p = self.proc
        if p is None:
            return
        if p.poll() is None:
            os.kill(p.pid, signal.SIGCONT)
            p.send_signal(signal.SIGTERM)
            for _ in range(polls):
                if p.poll() is not None:
                    break
                time.sleep(0.05)
            else:
                p.kill()
        p.wait()
        if p.stdout is not None:
            p.stdout.close()
        self.proc = None

    def kill(self) -> None:
        """SIGKILL the server (what a power cut does to it) and reap it."""
        if self.proc is not None:
            self.proc.kill()
            self.proc.wait()
            if self.proc.stdout is not None:
                self.proc.stdout.close()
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

    def __enter__(self) -> "ServeProcess":
        return self.start() if self.proc is None else self

    def __exit__(self, *exc: object) -> None:
        self.stop()
