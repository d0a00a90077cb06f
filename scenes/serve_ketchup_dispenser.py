"""Serve ketchup with a dispenser (paper section V-A, Fig. 6 bottom).

One hand holds the bowl under the nozzle, the other presses the pump with the
dispenser's ``serve``-tagged grasp. The bowl's grasps from above come first;
with them the hand holding the bowl hits the dispenser's hood, so the run
backtracks into the bowl's ``pick`` until a grasp from the side is chosen.

Run: ``python scenes/serve_ketchup_dispenser.py [seed]``
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from reasoner.run import run_script  # noqa: E402

sys.exit(run_script(Path(__file__).with_suffix(".yaml"), sys.argv[1:]))
