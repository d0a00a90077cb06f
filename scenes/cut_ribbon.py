"""Cut a ribbon with a hedge shear (paper section V-B, Fig. 7).

One hand picks the shear by its first handle and carries it, turned on
its side, in front of the ribbon; the other takes the second handle (its
grasp is tagged ``cut``); both hands open the blades, advance and close
them, each following its handle's arc, so the shear's joint really turns
in the physics.

Run: ``python scenes/cut_ribbon.py [seed]``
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
