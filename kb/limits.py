"""Limits on input: file sizes and the ranges of numbers read from ontology and scene files.

Every number that describes geometry passes through these checks where it is
read (:mod:`kb.props`, :mod:`kb.values`, :mod:`kb.scene`, the world checks of
:class:`kb.KnowledgeBase`), so NaN, infinities and absurd values (``1e308``)
never reach planning or the simulator, where they used to cause fake
collisions and false ``(unreachable ...)`` facts. The checks raise
``ValueError`` with a message naming the value; the caller adds the file and
line. The list for users is ``docs/input-limits.md``.

The ranges are not stated here: each is a value kind of the SHACL shapes
(``kb/shapes/pragmata.ttl``: ``pcs:Coordinate``, ``pcs:Length``, ``pcs:Mass``, ...),
which ``pragmata lint`` validates the files against, and this module reads
their bounds (:func:`kb.shacl.bounds`), so a bound is stated once. What stays
here is what a shape cannot say about a value already converted: a float that
is NaN or infinite (a decimal never is), a pose's rotation, the file sizes.

Comparisons are written ``not lo <= x <= hi`` so that NaN (which compares
false with everything) is rejected too.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from .pose import Pose
from .shacl import bounds

__all__ = ["BY_KIND", "MAX_ANGLE", "MAX_COORDINATE", "MAX_COUNT", "MAX_MASS", "MAX_MODULUS", "MAX_RDF_FILE_BYTES",
           "MAX_SCENE_BYTES", "MAX_VOLUME", "angle", "check_file", "check_pose", "coordinate", "count", "length",
           "mass", "modulus", "nonnegative", "number", "parse_pose", "probability", "shown", "volume"]


def _upper(kind: str) -> float:
    """The upper bound of the shapes' value kind ``pcs:<kind>``; the import fails, naming it, if there is none
    (a missing bound would otherwise refuse every value of the kind, far from its cause)."""
    high = bounds(kind)[1]
    if high is None:
        raise KeyError(f"kb/shapes/pragmata.ttl states no upper bound (sh:maxInclusive or sh:maxExclusive) "
                       f"for pcs:{kind}, which kb.limits needs")
    return float(high)


#: metres: every position coordinate (poses, offsets, frames, ``at:``) lies within ±this (``pcs:Coordinate``)
MAX_COORDINATE = _upper("Coordinate")
#: degrees: roll, pitch and yaw lie within ±this (ten full turns; ``pcs:Angle``)
MAX_ANGLE = _upper("Angle")
#: kilograms (``pcs:Mass``)
MAX_MASS = _upper("Mass")
#: how many grasps a pattern may generate, segments a ring wall may have, steps an articulation may take
MAX_COUNT = int(_upper("Count"))
#: litres (``pcs:Volume``)
MAX_VOLUME = _upper("Volume")
#: bytes of one YAML scene file (PyYAML parses about 0.1-0.3 MB/s on this machine kind: ~15k objects)
MAX_SCENE_BYTES = 1 << 20
#: bytes of one Turtle ontology file or saved world (pyoxigraph reads ~1 MB/s with pragmata's bookkeeping)
MAX_RDF_FILE_BYTES = 16 << 20


def shown(value: Any, width: int = 40) -> str:
    """``repr(value)`` cut to ``width`` characters (a message never quotes a huge value whole)."""
    if isinstance(value, (list, dict, tuple, set)):
        return f"<a {type(value).__name__}>"
    text = repr(value)
    return text if len(text) <= width else text[: width - 3] + "..."


def number(value: Any, what: str) -> float:
    """``value`` as a finite float; ``ValueError`` naming ``what`` for text, booleans, NaN or infinity."""
    if isinstance(value, bool):
        raise ValueError(f"{what} {shown(value)} is not a number")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{what} {shown(value)} is not a number") from None
    if not math.isfinite(x):
        raise ValueError(f"{what} {shown(value)} is not a finite number")
    return x


def coordinate(value: Any, what: str) -> float:
    """A position coordinate in metres, within ±:data:`MAX_COORDINATE`."""
    x = number(value, what)
    if not -MAX_COORDINATE <= x <= MAX_COORDINATE:
        raise ValueError(f"{what} {shown(value)} is out of range: coordinates lie within ±{MAX_COORDINATE:g} m")
    return x


def angle(value: Any, what: str) -> float:
    """An angle in degrees, within ±:data:`MAX_ANGLE`."""
    x = number(value, what)
    if not -MAX_ANGLE <= x <= MAX_ANGLE:
        raise ValueError(f"{what} {shown(value)} is out of range: angles lie within ±{MAX_ANGLE:g} degrees")
    return x


def _positive(value: Any, what: str, limit: float, unit: str) -> float:
    """A positive quantity of at most ``limit`` (in ``unit``)."""
    x = number(value, what)
    if not 0.0 < x <= limit:
        raise ValueError(f"{what} {shown(value)} must be positive and at most {limit:g} {unit}")
    return x


def length(value: Any, what: str) -> float:
    """A size, radius or distance in metres: positive and at most :data:`MAX_COORDINATE`."""
    return _positive(value, what, MAX_COORDINATE, "m")


def nonnegative(value: Any, what: str) -> float:
    """A width or distance in metres that may be zero: within 0..:data:`MAX_COORDINATE`."""
    x = number(value, what)
    if not 0.0 <= x <= MAX_COORDINATE:
        raise ValueError(f"{what} {shown(value)} must be within 0..{MAX_COORDINATE:g} m")
    return x


def mass(value: Any, what: str = "mass") -> float:
    """A mass in kilograms: positive and at most :data:`MAX_MASS`."""
    return _positive(value, what, MAX_MASS, "kg")


#: megapascals: the stiffest material (diamond) has about 1.2e6 (``pcs:Modulus``)
MAX_MODULUS = _upper("Modulus")


def modulus(value: Any, what: str = "elastic modulus") -> float:
    """An elastic modulus in megapascals: positive and at most :data:`MAX_MODULUS`."""
    return _positive(value, what, MAX_MODULUS, "MPa")


def volume(value: Any, what: str = "capacity") -> float:
    """A capacity in litres: positive and at most :data:`MAX_VOLUME`."""
    return _positive(value, what, MAX_VOLUME, "l")


#: value kinds of the shapes (``pcs:checks`` of a class-knowledge property) -> the check of this module
BY_KIND = {"Coordinate": coordinate, "Angle": angle, "Length": length, "NonNegative": nonnegative,
           "Mass": mass, "Modulus": modulus, "Volume": volume}


def probability(value: Any, what: str = "probability") -> float:
    """A probability: a number within 0..1."""
    x = number(value, what)
    if not 0.0 <= x <= 1.0:
        raise ValueError(f"{what} {shown(value)} must be within 0..1")
    return x


def count(value: Any, what: str, low: int = 1) -> int:
    """A whole number within ``low``..:data:`MAX_COUNT`."""
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ValueError(f"{what} {shown(value)} is not a whole number")
    try:
        n = int(value)
    except (TypeError, ValueError):
        raise ValueError(f"{what} {shown(value)} is not a whole number") from None
    if not low <= n <= MAX_COUNT:
        raise ValueError(f"{what} {shown(value)} must be within {low}..{MAX_COUNT}")
    return n


def parse_pose(text: Any, what: str = "pose") -> Pose:
    """Parse ``"x y z [roll pitch yaw]"`` (metres, degrees) with every number finite and in range."""
    parts = str(text).replace(",", " ").split()
    if len(parts) not in (3, 6):
        raise ValueError(f"{what} {shown(text)} has {len(parts)} numbers; expected 3 or 6 ('x y z roll pitch yaw')")
    xyz = [coordinate(p, f"{what} {shown(text)}: coordinate") for p in parts[:3]]
    rpy = [angle(p, f"{what} {shown(text)}: angle") for p in parts[3:]] or [0.0, 0.0, 0.0]
    return Pose.from_xyz_rpy(xyz, rpy)


def check_pose(pose: Pose, what: str = "pose") -> Pose:
    """``pose`` itself if its position is finite and within ±:data:`MAX_COORDINATE` and its rotation finite."""
    for c in pose.p:
        coordinate(c, f"{what}: coordinate")
    if not all(math.isfinite(c) for c in pose.q):
        raise ValueError(f"{what}: rotation {pose.q} is not finite")
    return pose


def check_file(path: Path, limit: int, what: str) -> None:
    """Refuse before reading: a missing file, a folder, or a file over ``limit`` bytes.

    :raises ValueError: saying which (the caller names the file).
    """
    try:
        st = path.stat()
    except FileNotFoundError:
        raise ValueError(f"no such {what}") from None
    except OSError as e:
        raise ValueError(f"cannot read {what}: {e.strerror or e}") from None
    if path.is_dir():
        raise ValueError(f"is a folder, not a {what}")
    if st.st_size > limit:
        raise ValueError(f"{what} of {st.st_size:,} bytes is over the limit of {limit:,} bytes "
                         f"({limit / (1 << 20):g} MiB; see docs/input-limits.md)")
