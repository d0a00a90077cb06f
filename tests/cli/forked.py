"""``pragmata`` in fresh processes without paying for a new interpreter each time.

One interpreter imports the entry point (what every ``pragmata`` process does
first) and then forks a process for each command: that process starts in
exactly the state a new interpreter would have after the import, runs the
command with its stdout and stderr in files of its own and, if asked, lists
the modules it imported. A command can also run with some modules hidden from
the import system, as when their distribution is not installed: every finder
on ``sys.meta_path`` is wrapped so that it does not find them (imports fail
with :class:`ModuleNotFoundError`, :func:`importlib.util.find_spec` answers
``None``); the process refuses to run if one of them was imported already.
"""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent.parent

#: the finder wrapper that hides modules (also run by itself before a new interpreter's imports)
WITHOUT = """
import sys


class Without:
    def __init__(self, finder, hidden):
        self.finder, self.hidden = finder, hidden

    def __getattr__(self, name):  # find_distributions, invalidate_caches, ...
        return getattr(self.finder, name)

    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in self.hidden:
            return None
        return self.finder.find_spec(name, path, target)
"""

#: the forking interpreter: a request is a JSON line (arguments, folder, hidden and listed module names, the
#: files to write); the answer a line with the exit code once the forked process ended
_SERVER = WITHOUT + """
import json, os, threading
from reasoner.cli import main
if threading.active_count() != 1:
    sys.exit('the entry point started threads: forking from it is not a fresh interpreter')
sys.stdout.flush(); sys.stderr.flush()
for line in iter(sys.stdin.readline, ''):
    req = json.loads(line)
    pid = os.fork()
    if pid == 0:
        code = 99
        try:
            os.chdir(req['cwd'])
            for fd, name in ((1, 'stdout'), (2, 'stderr')):
                os.dup2(os.open(req[name], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644), fd)
            hidden, listed = set(req['hidden']), set(req['listed'])
            early = sorted(m for m in sys.modules if m.split('.')[0] in hidden)
            if early:
                print(f'imported before they were hidden: {early}', file=sys.stderr)
            else:
                if hidden:
                    sys.meta_path[:] = [Without(f, hidden) for f in sys.meta_path]
                try:
                    code = main(req['args'])
                except SystemExit as e:
                    code = e.code if isinstance(e.code, int) else 1
                with open(req['modules'], 'w') as f:
                    json.dump(sorted(m for m in sys.modules if m.split('.')[0] in listed or m in listed), f)
        finally:
            sys.stdout.flush(); sys.stderr.flush()
            os._exit(code)
    print(os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]), flush=True)
"""


@dataclass(frozen=True)
class Forked:
    """What one forked ``pragmata`` process did; ``modules``: those it imported of the names listed."""

    returncode: int
    stdout: str
    stderr: str
    modules: list[str]


class Forker:
    """The forking interpreter, started in ``ROOT`` with ``env``; its files go to ``folder``."""

    def __init__(self, folder: Path, env: dict[str, str]) -> None:
        self.folder, self.count = folder, 0
        self.import_stderr = folder / "import.stderr"
        with self.import_stderr.open("w") as err:
            self.proc = subprocess.Popen([sys.executable, "-c", _SERVER], cwd=ROOT, env=env, stdin=subprocess.PIPE,
                                         stdout=subprocess.PIPE, stderr=err, text=True)

    def run(self, *args: str, cwd: Path = ROOT, hidden: tuple[str, ...] = (),
            listed: tuple[str, ...] = ()) -> Forked:
        """``pragmata *args`` in a forked process in ``cwd``, with the ``hidden`` top-level modules hidden;
        the modules it imported whose name or top-level package is in ``listed``."""
        assert self.proc.stdin is not None and self.proc.stdout is not None
        self.count += 1
        files = {k: self.folder / f"{self.count}.{k}" for k in ("stdout", "stderr", "modules")}
        req = {"args": list(args), "cwd": str(cwd), "hidden": list(hidden), "listed": list(listed),
               **{k: str(v) for k, v in files.items()}}
        self.proc.stdin.write(json.dumps(req) + "\n")
        self.proc.stdin.flush()
        answer = self.proc.stdout.readline()
        assert answer.strip().lstrip("-").isdigit(), self.import_stderr.read_text()
        modules = json.loads(files["modules"].read_text()) if files["modules"].is_file() else []
        return Forked(int(answer), files["stdout"].read_text(), files["stderr"].read_text(), modules)

    def close(self) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.close()
        self.proc.wait()
