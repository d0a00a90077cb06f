"""mplib's C++ core (``mplib.pymp``: FCL, the planning world, the articulated model) without its Python planner.

Importing this module makes ``mplib`` importable *lazily*: ``mplib/__init__.py``
imports ``mplib.planner``, which imports toppra, and toppra imports
matplotlib.pyplot and scipy.interpolate — about 9 s of an 11.6 s ``import
mplib`` on a loaded machine of this kind (``python -X importtime``), none of
which this project uses (it plans with OMPL and times paths with Ruckig).
``mplib.pymp`` and its submodules are all it needs, so here the package is
entered into ``sys.modules`` without running its ``__init__``; the first
access of any other name of ``mplib`` (``mplib.Planner``, ``from mplib import
...``, ``mplib.__version__``) runs the ``__init__`` then, so code elsewhere
that wants the whole package still gets it.

Import this module before the first ``from mplib.pymp import ...``; if
``mplib`` is already imported it does nothing.
"""

from __future__ import annotations

import importlib.util
import sys
from types import ModuleType
from typing import Any

__all__: list[str] = []


def _enter_lazily() -> None:
    if "mplib" in sys.modules:
        return
    spec = importlib.util.find_spec("mplib")
    if spec is None or spec.loader is None:
        return  # not installed: the import that follows raises the usual ModuleNotFoundError
    package: ModuleType = importlib.util.module_from_spec(spec)
    loader = spec.loader

    def finish(name: str) -> Any:
        """Run the package's ``__init__`` at the first use of a name it defines, then answer from it."""
        del package.__dict__["__getattr__"]
        loader.exec_module(package)
        return getattr(package, name)

    package.__dict__["__getattr__"] = finish
    sys.modules["mplib"] = package


_enter_lazily()
