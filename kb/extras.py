"""pragmata's optional parts (pip extras) and what each one brings: the one table of them.

The core install loads ontologies, answers SPARQL, lints, builds PDDL and
plans with pyperplan. The heavy parts are extras (``pip install
'pragmata[sim]'``, several at once as ``'pragmata[sim,fd]'``, everything as
``'pragmata[all]'``); ``pyproject.toml`` lists the distributions of each, and
:data:`EXTRAS` lists what a command finds missing without them, so that it can
say which extra to install (:func:`missing`, :func:`from_import_error`).
"""

from __future__ import annotations

import importlib.util

from .errors import MissingExtraError

__all__ = ["EXTRAS", "extra_for", "from_import_error", "install_hint", "missing", "require"]

#: extra -> what it provides: top-level Python modules, ROS packages (``package://NAME``) and programs
EXTRAS: dict[str, tuple[str, ...]] = {
    "sim": ("sapien", "mplib", "ompl", "coacd", "ruckig"),  # physics, IK, collision, motion planning, timing: ``run``
    "fd": ("up_fast_downward",),  # the Fast Downward planner (``--planner fd``)
    "robots": ("example-robot-data",),  # the Panda's and the PR2's URDF, SRDF and meshes
    "films": ("imageio", "imageio_ffmpeg", "matplotlib"),  # pictures and films (``--animate``, scenes/demo.py)
    "owl": ("owlready2",),  # the OWL reasoner HermiT (``pragmata check``)
    "ros": ("rosbags",),  # ROS 2 bags of a run (``pragmata export-bag``)
    "sweep": ("distributed", "dask", "pyarrow", "tqdm"),  # Dask distributed: ``pragmata sweep``; its progress bar
}

_BY_NAME = {name: extra for extra, names in EXTRAS.items() for name in names}


def extra_for(name: str) -> str | None:
    """The extra that provides ``name`` (a module, dotted or not, a ROS package or a program), or ``None``."""
    return _BY_NAME.get(name) or _BY_NAME.get(name.split(".")[0])


def install_hint(name: str) -> str:
    """``" (install it with: pip install 'pragmata[EXTRA]')"`` for what an extra provides, else ``""``."""
    extra = extra_for(name)
    return "" if extra is None else f" (install it with: pip install 'pragmata[{extra}]')"


def missing(name: str, what: str = "this command") -> MissingExtraError:
    """The error for ``name`` missing: which extra to install.

    :raises KeyError: if no extra provides ``name`` (a missing core part is a broken install, not this error)
    """
    extra = extra_for(name)
    if extra is None:
        raise KeyError(name)
    return MissingExtraError(f"{what} needs {name}, which is part of pragmata's optional '{extra}' part and is not "
                             f"installed: pip install 'pragmata[{extra}]'", name=name, extra=extra)


def require(*modules: str, what: str) -> None:
    """Refuse before any work when one of ``modules`` (top-level Python modules of extras) is not installed.

    The modules are located with :func:`importlib.util.find_spec`, not imported.

    :param what: who needs them, for the message (an option such as ``"--animate"``)
    :raises MissingExtraError: for the first one missing
    """
    for name in modules:
        if importlib.util.find_spec(name) is None:
            raise missing(name, what)


def from_import_error(error: ImportError, what: str = "this command") -> MissingExtraError | None:
    """The error for a failed import of a module an extra provides (its ``name``), or ``None`` for any other."""
    name = getattr(error, "name", None)
    if not isinstance(error, ModuleNotFoundError) or not name or extra_for(name) is None:
        return None
    return missing(name.split(".")[0], what)
