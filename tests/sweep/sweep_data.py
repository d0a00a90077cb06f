"""What the sweep tests run: the pick-and-place scene, grounding only (no physics), and how traces are compared."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from reasoner.sweep import Problem, Sweep

ROOT = Path(__file__).resolve().parents[2]
PNP = str(ROOT / "scenes" / "pick_and_place.yaml")
#: two runs that do not learn from each other
SWEEP = Sweep((Problem("pnp", PNP, {"execute": False}),), seeds=(0, 1))


def timeless(trace: dict[str, Any] | None) -> bytes:
    """The trace without its timing fields, as bytes."""
    assert trace is not None
    return json.dumps({k: v for k, v in trace.items() if k != "times"}, sort_keys=True).encode()
