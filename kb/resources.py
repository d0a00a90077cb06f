"""Files pragmata ships inside its packages, found through :func:`importlib.resources.files`.

Everything a command reads at run time from pragmata itself (the ontology,
the generated robots' URDF and SRDF files, the trace schema, the three.js
viewer) is package data of an importable package: ``ontology`` (the
top-level ``ontology/`` folder), ``grounding.robots``, ``grounding``. It is
found through the import system, never by walking up from a module's file
to a source tree, so a wheel installed anywhere works as a checkout does.

The kb reads these files by path (file and line in every error message), so a
resource must be a file on disk: an install that keeps packages in a zip file
is refused with a clear error.
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path

from .errors import PragmataError

__all__ = ["ResourceError", "package_path"]


class ResourceError(PragmataError):
    """A file pragmata ships that cannot be found in the installed packages.

    :param package: the package that should hold it
    :param parts: the path inside the package
    """

    def __init__(self, message: str, *, package: str, parts: tuple[str, ...] = ()) -> None:
        self.package = package
        self.parts = parts
        super().__init__(message)


def package_path(package: str, *parts: str) -> Path:
    """The file or folder ``parts`` inside the importable package ``package``, as a path on disk.

    The path is absolute and resolved, and returned whether or not it exists (callers say what is missing, and where it came from).

    :param package: a package name, e.g. ``"ontology"`` or ``"grounding.robots"``
    :param parts: path components below the package's folder
    :raises ResourceError: if the package is not installed or is not a folder on disk (e.g. inside a zip file)
    """
    try:
        root = importlib.resources.files(package)
    except ModuleNotFoundError:
        raise ResourceError(f"the package {package!r} that holds pragmata's own files is not installed "
                            "(reinstall pragmata)", package=package, parts=parts) from None
    found = root.joinpath(*parts) if parts else root
    if not isinstance(found, Path):
        raise ResourceError(f"pragmata's package {package!r} is not a folder on disk ({found}); install pragmata "
                            "unpacked (pip install, not a zip file)", package=package, parts=parts)
    return found.resolve()
