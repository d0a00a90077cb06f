"""mplib's C++ core (``mplib.pymp``: FCL, the planning world, the articulated model) without its Python planner.

Importing this module makes ``mplib`` importable *lazily*: ``mplib/__init__.py``
imports ``mplib.planner``, which imports toppra, and toppra imports
matplotlib.pyplot and scipy.interpolate — about 9 s of an 11.6 s ``import
mplib`` on a loaded machine of this kind (``python -X importtime``), none of
which this project uses (it plans with OMPL and times paths with Ruckig).
``mplib.pymp`` and its submodules are all it needs, so here the package is
entered into ``sys.modules`` without running its ``__init__``
(:func:`kb.lazy_import.lazy`); the first access of any other name of ``mplib``
(``mplib.Planner``, ``from mplib import ...``, ``mplib.__version__``) runs the
``__init__`` then, so code elsewhere that wants the whole package still gets it.

Import this module before the first ``from mplib.pymp import ...``; if
``mplib`` is already imported it does nothing.
"""

from __future__ import annotations

from .lazy_import import lazy

__all__: list[str] = []

lazy("mplib")
