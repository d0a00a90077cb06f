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

from kb import load_kb, load_scene  # noqa: E402
from reasoner.progress import to_stderr  # noqa: E402
from reasoner.run import report, run_task  # noqa: E402

kb = load_kb()
scene = load_scene(kb, Path(__file__).with_suffix(".yaml"))
result = run_task(kb, scene.goal, seed=int(sys.argv[1]) if len(sys.argv) > 1 else 0, scene=scene.name,
                  progress=to_stderr())  # progress on stderr; PRAGMATA_QUIET=1 turns it off
print(report(result, kb))
sys.exit(0 if result.success else 1)
