"""A real headless Chromium driven through the DevTools protocol (``websocket-client``), for page tests.

:class:`Browser` starts ``/usr/bin/chromium`` (Debian's package) headless with
a fresh profile and ``--remote-debugging-port=0``, finds the port in the
profile's ``DevToolsActivePort`` file (a bounded number of polls), attaches to
the page target and records console errors, uncaught exceptions and log
entries of level ``error``. Waiting is bounded by counts (polls, messages),
never by a test time limit.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import tempfile
import time
import urllib.request
from pathlib import Path
from typing import Any

import websocket

CHROMIUM = Path("/usr/bin/chromium")
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run", "--remote-debugging-port=0")
POLLS = 400  # waits of POLL_WAIT s for the browser to write its port
POLL_WAIT = 0.05
MESSAGES = 2000  # protocol messages read while waiting for one answer or event


class Browser:
    """One headless Chromium with one page; use as a context manager."""

    def __init__(self) -> None:
        if not CHROMIUM.exists():
            raise RuntimeError(f"{CHROMIUM} is missing: install Debian's chromium (apt-get install -y chromium; "
                               "'make test' does it)")
        self.profile = Path(tempfile.mkdtemp(prefix="pragmata-chromium-"))
        self.proc = subprocess.Popen([str(CHROMIUM), *FLAGS, f"--user-data-dir={self.profile}", "about:blank"],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            port = self._port()
            targets = json.loads(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list").read())
            page = next(t for t in targets if t["type"] == "page")
            self.ws = websocket.create_connection(page["webSocketDebuggerUrl"], suppress_origin=True)
        except BaseException:
            self.proc.kill()
            self.proc.wait()
            shutil.rmtree(self.profile, ignore_errors=True)
            raise
        self.ws.settimeout(60)  # a socket guard against a hung browser, not a limit on the test
        self._id = 0
        self.errors: list[str] = []
        self.events: list[dict[str, Any]] = []
        for domain in ("Runtime", "Log", "Page"):
            self.call(f"{domain}.enable")

    def _port(self) -> int:
        marker = self.profile / "DevToolsActivePort"
        for _ in range(POLLS):
            if marker.exists():
                lines = marker.read_text().split()
                if lines:
                    return int(lines[0])
            if self.proc.poll() is not None:
                raise RuntimeError(f"chromium exited with {self.proc.returncode} before it listened")
            time.sleep(POLL_WAIT)
        raise RuntimeError(f"chromium wrote no DevToolsActivePort after {POLLS} polls")

    def _read(self) -> dict[str, Any]:
        msg = json.loads(self.ws.recv())
        method = msg.get("method", "")
        params = msg.get("params", {})
        if method == "Runtime.exceptionThrown":
            d = params["exceptionDetails"]
            self.errors.append(f"exception: {d.get('exception', {}).get('description') or d.get('text')}")
        elif method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
            self.errors.append("console: " + " ".join(str(a.get("value", a.get("description", "")))
                                                       for a in params.get("args", [])))
        elif method == "Log.entryAdded" and params["entry"].get("level") == "error":
            self.errors.append(f"log: {params['entry'].get('text')} ({params['entry'].get('url', '')})")
        if method:
            self.events.append(msg)
        return msg

    def call(self, method: str, **params: Any) -> dict[str, Any]:
        """Send one command and return its result (events meanwhile are recorded)."""
        self._id += 1
        self.ws.send(json.dumps({"id": self._id, "method": method, "params": params}))
        for _ in range(MESSAGES):
            msg = self._read()
            if msg.get("id") == self._id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return dict(msg.get("result", {}))
        raise RuntimeError(f"no answer to {method} in {MESSAGES} messages")

    def open(self, path: Path) -> None:
        """Navigate to a local file and wait for its load event; :attr:`errors` are then this page's only
        (one browser serves several pages)."""
        self.events.clear()
        self.errors.clear()
        self.call("Page.navigate", url=path.resolve().as_uri())
        for _ in range(MESSAGES):
            if any(e.get("method") == "Page.loadEventFired" for e in self.events):
                break
            self._read()
        else:
            raise RuntimeError(f"{path} did not load in {MESSAGES} messages")
        self.evaluate("0")  # let pending console events arrive

    def evaluate(self, expression: str) -> Any:
        """The value of a JavaScript expression in the page."""
        res = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        if "exceptionDetails" in res:
            raise RuntimeError(f"{expression}: {res['exceptionDetails'].get('text')}")
        return res["result"].get("value")

    def close(self) -> None:
        try:
            self.call("Browser.close")
        except Exception:  # the browser may close the socket before it answers
            pass
        try:
            self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.ws.close()
        shutil.rmtree(self.profile, ignore_errors=True)

    def __enter__(self) -> "Browser":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
