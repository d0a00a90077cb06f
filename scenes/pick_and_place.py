"""Pick and place with geometric backtracking (paper Fig. 4 and 5).

The big bottle blocks most of the tray: placement samples (three per
call) fail until another grasp of the small bottle leaves room.

Run: ``python scenes/pick_and_place.py [seed]``
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from reasoner.run import run_script  # noqa: E402

sys.exit(run_script(Path(__file__).with_suffix(".yaml"), sys.argv[1:]))
