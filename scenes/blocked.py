"""PDDLStream's ``blocked`` (issue 11's scene, docs/tamp.md): a movable blocker stands in the opening of a U of walls.

Every pick of the target fails on the walls or the blocker; grounding writes
``(obstructs blocker target table)`` and the replanned task moves the blocker
first.

Run: ``python scenes/blocked.py [seed]``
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
