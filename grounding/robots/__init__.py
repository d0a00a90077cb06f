"""Robot files: the generated URDF + SRDF of ``justin`` and ``single_arm`` (:mod:`grounding.robots.build`),
the processing every robot's files go through before loading (:mod:`grounding.robots.prepare`), and a
hand's geometry measured from its URDF (:mod:`grounding.robots.measure`).

Which robots exist, and everything about them, is stated in the ontology
(``ontology/robots.ttl``, ``ontology/robots/*.ttl``; read by :mod:`kb.robots`).
"""

from __future__ import annotations

from pathlib import Path

ROBOT_DIR: Path = Path(__file__).resolve().parent
"""Folder of the generated ``.urdf`` / ``.srdf`` files (``package://grounding/robots/...``)."""

__all__ = ["ROBOT_DIR"]
