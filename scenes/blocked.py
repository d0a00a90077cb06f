"""PDDLStream's ``blocked`` (docs/tamp.md): a movable blocker stands in the opening of a U of walls.

Every pick of the target fails on the walls or the blocker; grounding writes
``(obstructs blocker target table)`` and the replanned task moves the blocker
first.

Run: ``python scenes/blocked.py [seed]``
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from reasoner.run import run_script  # noqa: E402

sys.exit(run_script(Path(__file__).with_suffix(".yaml"), sys.argv[1:]))
