"""Rigid transforms: :class:`Pose` (position + unit quaternion ``w x y z``).

Lexical form in ontology and scene files: ``"x y z roll pitch yaw"`` with metres
and degrees, fixed-axis X-Y-Z (``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``); three
numbers are a pure translation. The quaternion order is SAPIEN's (``w`` first).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Iterable, Sequence

import numpy as np


def _quat_mul(a: Sequence[float], b: Sequence[float]) -> tuple[float, float, float, float]:
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def _normalise(q: Sequence[float]) -> tuple[float, float, float, float]:
    n = math.sqrt(sum(c * c for c in q))
    if n < 1e-12:
        raise ValueError(f"quaternion {tuple(q)} has zero length")
    w, x, y, z = (c / n for c in q)
    if w < 0:  # one canonical sign, so equal rotations compare equal
        w, x, y, z = -w, -x, -y, -z
    return (w, x, y, z)


def quat_from_rpy(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """Quaternion ``(w, x, y, z)`` of fixed-axis X-Y-Z angles in radians."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return _normalise((
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ))


def quat_from_axis_angle(axis: Sequence[float], angle: float) -> tuple[float, float, float, float]:
    """Quaternion of a rotation by ``angle`` radians about ``axis``."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    s = math.sin(angle / 2)
    return _normalise((math.cos(angle / 2), a[0] * s, a[1] * s, a[2] * s))


@dataclass(frozen=True)
class Pose:
    """A rigid transform; ``a * b`` composes (``b`` expressed in ``a``'s frame)."""

    p: tuple[float, float, float] = (0.0, 0.0, 0.0)
    q: tuple[float, float, float, float] = field(default=(1.0, 0.0, 0.0, 0.0))

    def __post_init__(self) -> None:
        if len(self.p) != 3 or len(self.q) != 4:
            raise ValueError(f"a pose needs 3 position and 4 quaternion values, got {self.p} {self.q}")
        object.__setattr__(self, "p", tuple(float(c) for c in self.p))
        object.__setattr__(self, "q", _normalise([float(c) for c in self.q]))

    # construction -------------------------------------------------------
    @classmethod
    def from_xyz_rpy(cls, xyz: Sequence[float], rpy_deg: Sequence[float] = (0, 0, 0)) -> "Pose":
        """A pose from a position and fixed-axis roll, pitch, yaw in degrees."""
        r, p, y = (math.radians(a) for a in rpy_deg)
        return cls(tuple(xyz), quat_from_rpy(r, p, y))  # type: ignore[arg-type]

    @classmethod
    def parse(cls, text: str) -> "Pose":
        """Parse ``"x y z [roll pitch yaw]"`` (metres, degrees); raise ``ValueError``."""
        parts = text.replace(",", " ").split()
        try:
            nums = [float(s) for s in parts]
        except ValueError:
            raise ValueError(f"pose {text!r} is not 3 or 6 numbers ('x y z roll pitch yaw')") from None
        if len(nums) == 3:
            return cls.from_xyz_rpy(nums)
        if len(nums) == 6:
            return cls.from_xyz_rpy(nums[:3], nums[3:])
        raise ValueError(f"pose {text!r} has {len(nums)} numbers; expected 3 or 6 ('x y z roll pitch yaw')")

    @classmethod
    def from_matrix(cls, m: np.ndarray) -> "Pose":
        """A pose from a 4x4 homogeneous matrix (its rotation block must be orthonormal)."""
        r = np.asarray(m, dtype=float)[:3, :3]
        t = np.asarray(m, dtype=float)[:3, 3]
        tr = r[0, 0] + r[1, 1] + r[2, 2]
        if tr > 0:
            s = math.sqrt(tr + 1.0) * 2
            q = (0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s)
        elif r[0, 0] > r[1, 1] and r[0, 0] > r[2, 2]:
            s = math.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2]) * 2
            q = ((r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s)
        elif r[1, 1] > r[2, 2]:
            s = math.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2]) * 2
            q = ((r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s)
        else:
            s = math.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1]) * 2
            q = ((r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s)
        return cls((t[0], t[1], t[2]), q)

    # algebra -------------------------------------------------------------
    def rotation(self) -> np.ndarray:
        """The 3x3 rotation matrix."""
        w, x, y, z = self.q
        return np.array([
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ])

    def matrix(self) -> np.ndarray:
        """The 4x4 homogeneous matrix."""
        m = np.eye(4)
        m[:3, :3] = self.rotation()
        m[:3, 3] = self.p
        return m

    def __mul__(self, other: "Pose") -> "Pose":
        if not isinstance(other, Pose):
            return NotImplemented
        p = np.asarray(self.p) + self.rotation() @ np.asarray(other.p)
        return Pose(tuple(p), _quat_mul(self.q, other.q))  # type: ignore[arg-type]

    def inv(self) -> "Pose":
        """The inverse transform (``p * p.inv()`` is the identity)."""
        w, x, y, z = self.q
        qi = (w, -x, -y, -z)
        p = -(Pose((0, 0, 0), qi).rotation() @ np.asarray(self.p))
        return Pose(tuple(p), qi)  # type: ignore[arg-type]

    def apply(self, point: Iterable[float]) -> np.ndarray:
        """Transform a point from this frame into the parent frame."""
        return np.asarray(self.p) + self.rotation() @ np.asarray(list(point), dtype=float)

    def distance(self, other: "Pose") -> tuple[float, float]:
        """(translation distance in metres, rotation angle in radians) to ``other``."""
        d = float(np.linalg.norm(np.asarray(self.p) - np.asarray(other.p)))
        dot = abs(sum(a * b for a, b in zip(self.q, other.q)))
        return d, 2 * math.acos(min(1.0, dot))

    def rpy_deg(self) -> tuple[float, float, float]:
        """Fixed-axis roll, pitch, yaw in degrees (yaw takes all of it at gimbal lock)."""
        r = self.rotation()
        pitch = math.asin(max(-1.0, min(1.0, -r[2, 0])))
        if abs(math.cos(pitch)) > 1e-9:
            roll = math.atan2(r[2, 1], r[2, 2])
            yaw = math.atan2(r[1, 0], r[0, 0])
        else:  # gimbal lock: put everything into yaw
            roll = 0.0
            yaw = math.atan2(-r[0, 1], r[1, 1])
        return (math.degrees(roll), math.degrees(pitch), math.degrees(yaw))

    def lexical(self) -> str:
        """The ``"x y z roll pitch yaw"`` form that :meth:`parse` reads back."""
        nums = [*self.p, *self.rpy_deg()]
        return " ".join(_fmt(n) for n in nums)

    def __str__(self) -> str:
        return self.lexical()


def _fmt(x: float) -> str:
    text = f"{x:.6f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


IDENTITY = Pose()
