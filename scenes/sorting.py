"""Sorting in clutter: coloured blocks to the region of their colour among distractors (docs/tamp.md).

The cans are not in the goal, so the planner prunes them from the task; the
geometry keeps them: every grasp and placement is checked against them.

Run: ``python scenes/sorting.py [seed]``
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from reasoner.run import run_script  # noqa: E402

sys.exit(run_script(Path(__file__).with_suffix(".yaml"), sys.argv[1:]))
