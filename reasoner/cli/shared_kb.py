"""The CLI's link to a shared world: ``pragmata --kb URL ...`` (or ``PRAGMATA_KB``) works on a SPARQL server.

The option is read once per invocation (:func:`set_url`, from the app's
callback in :mod:`.server_cmds`); :func:`attach` is called by
:func:`.common.open_kb` and reads the server's world into the freshly loaded
knowledge base (the local replica). Commands that write (``run``, ``query
--update``) commit through :func:`shared_world`; the others only read.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import TYPE_CHECKING

from kb import KnowledgeBase, Scene, load_scene
from kb.errors import SceneError
from kb.world import Snapshot

if TYPE_CHECKING:  # the HTTP client is imported only when --kb is given (an instant CLI otherwise)
    from kb.remote import SharedWorld

__all__ = ["attach", "scene_header", "set_url", "shared_world", "url"]

_state: dict[str, object] = {"url": None, "shared": None}


def set_url(value: str | None) -> None:
    """Use the server at ``value`` for this invocation (``None``: the embedded store)."""
    _state["url"] = value or None
    _state["shared"] = None


def url() -> str | None:
    """The server's URL if this invocation works on a shared world."""
    value = _state["url"]
    return value if isinstance(value, str) else None


def shared_world() -> "SharedWorld | None":
    """The shared world attached by :func:`attach` in this invocation, if any."""
    value = _state["shared"]
    return value  # type: ignore[return-value]  # set only by attach()


def attach(kb: KnowledgeBase) -> KnowledgeBase:
    """Read the server's world into ``kb`` if ``--kb`` is given (one query); ``kb`` either way.

    :raises RemoteError: for a server that cannot be reached or holds another ontology.
    """
    address = url()
    if address is None:
        return kb
    from kb.remote import SharedWorld, SparqlClient

    client = SparqlClient(address, timeout=_timeout())
    client.token = _token(address)
    shared = SharedWorld(kb, client, name=f"pragmata pid {os.getpid()}")
    shared.pull()
    _state["shared"] = shared
    return kb


def _timeout() -> float:
    """``PRAGMATA_KB_TIMEOUT`` (seconds, default 30).

    :raises RemoteError: kind ``rejected`` for a value that is not a number of seconds above 0.
    """
    from kb.errors import RemoteError

    text = os.environ.get("PRAGMATA_KB_TIMEOUT", "30")
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not math.isfinite(value) or value <= 0:
        raise RemoteError(f"PRAGMATA_KB_TIMEOUT={text!r}: give the seconds a request to the server may take, a "
                          f"number above 0 (default 30)", kind="rejected")
    return value


def _token(address: str) -> str | None:
    """The server's token: ``PRAGMATA_KB_TOKEN``, else the file ``PRAGMATA_KB_TOKEN_FILE``, else the token
    file ``pragmata serve`` writes for that address by default (if this user can read it), else none."""
    from urllib.parse import urlsplit

    from kb.server import default_token_file, token_for

    if os.environ.get("PRAGMATA_KB_TOKEN"):
        return os.environ["PRAGMATA_KB_TOKEN"].strip()
    if os.environ.get("PRAGMATA_KB_TOKEN_FILE"):
        return token_for(Path(os.environ["PRAGMATA_KB_TOKEN_FILE"]))
    parts = urlsplit(address)
    path = default_token_file(parts.hostname or "", parts.port or 80)
    return token_for(path) if path.is_file() else None


def scene_header(kb: KnowledgeBase, path: Path, robot: str | None) -> Scene:
    """A scene's goal and robot for a shared world, whose objects are already on the server.

    The scene file is checked by loading it into an empty scratch world (then the
    replica is put back), and every object it names must be in the shared world.

    :raises SceneError: for a bad scene file or objects the server's world lacks.
    """
    snap = kb.world.snapshot()
    kb.world.restore(Snapshot(()))
    try:
        scene = load_scene(kb, path, robot=robot)
    finally:
        kb.world.restore(snap)
    missing = [o for o in scene.objects if not kb.world.has(o)]
    if missing:
        raise SceneError(f"the shared world at {url()} has no {', '.join(missing)}: its world comes from the "
                         f"server (load a scene there with 'pragmata serve --scene')", path=path)
    return scene
