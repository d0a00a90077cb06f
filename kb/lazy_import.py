"""A package entered into ``sys.modules`` now and executed on the first use of a name it defines.

Two packages cost a ``pragmata run`` process seconds to import for nothing it
uses (``python -X importtime``, a loaded machine of this kind): ``mplib``,
whose ``__init__`` imports its Python planner with toppra, matplotlib.pyplot
and scipy.interpolate (about 9 s; :mod:`kb.mplib_core`), and ``trimesh``,
which SAPIEN's URDF loader (its copy of urchin) imports at the top and which
imports ``scipy.spatial`` (about 1.3 s), although the loader reads every mesh
by file name and calls trimesh for none of the robots loaded here.

:func:`lazy` enters the package into ``sys.modules`` without running its
``__init__``; the first access of any name the ``__init__`` defines
(``trimesh.load``, ``from trimesh import Trimesh``, ``mplib.Planner``,
``mplib.__version__``) runs it then, so code that wants the whole package
still gets it. Submodules import as usual (``mplib.pymp``, the C++ core, is
what the collision layer uses). The standard library's
``importlib.util.LazyLoader`` does not do here: CPython reads ``__spec__`` of a
module on every ``import`` statement naming it, which makes that loader run the
module at the first ``import trimesh`` already.
"""

from __future__ import annotations

import importlib.util
import sys
from types import ModuleType
from typing import Any

__all__ = ["lazy"]


def lazy(name: str) -> ModuleType | None:
    """``sys.modules[name]``, entered lazily if it was not imported yet; ``None`` if it is not installed
    (the import that follows then raises the usual ``ModuleNotFoundError``).

    :param name: a top-level package name (``"trimesh"``).
    """
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.find_spec(name)
    if spec is None or spec.loader is None:
        return None
    package: ModuleType = importlib.util.module_from_spec(spec)
    loader = spec.loader

    def finish(attr: str) -> Any:
        """Run the package's ``__init__`` at the first use of a name it defines, then answer from it."""
        del package.__dict__["__getattr__"]
        loader.exec_module(package)
        return getattr(package, attr)

    package.__dict__["__getattr__"] = finish
    sys.modules[name] = package
    return package
