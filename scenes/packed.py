"""PDDLStream's ``packed``: five 0.07 m blocks onto a 0.27 m plate (issue 13, docs/tamp.md).

Each placement is sampled over the plate's *free* area (its support area shrunk
by the block's footprint, without the footprints of the blocks already there);
when a placement leaves no room for a later block, or the hand, the run
backtracks into earlier placements.

Run: ``python scenes/packed.py [seed]``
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
                  settings={"placement": "packing"},  # placements on a lattice in packing order
                  progress=to_stderr())  # progress on stderr; PRAGMATA_QUIET=1 turns it off
print(report(result, kb))
sys.exit(0 if result.success else 1)
