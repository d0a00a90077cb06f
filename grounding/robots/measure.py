"""A robot's hand measured from its URDF by forward kinematics (the API grounding, ``lint`` and ``show`` use).

The measurement itself is :mod:`kb.hands` (the kb derives hand types' geometry from it too); this module is
its stable public face for grounding and the command line: :func:`measure_hand` gives a
:class:`HandMeasure` (opening, closed gap, gap curve, finger depth, tcp inset, pad width, tool frame
between the pads) without importing the simulator.
"""

from __future__ import annotations

from kb.hands import MOVABLE, SAMPLES, HandMeasure, measure_hand, unsupported, urdf_of

__all__ = ["HandMeasure", "MOVABLE", "SAMPLES", "measure_hand", "unsupported", "urdf_of"]
