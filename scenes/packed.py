"""PDDLStream's ``packed``: five 0.07 m blocks onto a 0.27 m plate (docs/tamp.md).

Each placement is sampled over the plate's *free* area (its support area shrunk
by the block's footprint, without the footprints of the blocks already there);
when a placement leaves no room for a later block, or the hand, the run
backtracks into earlier placements.

Run: ``python scenes/packed.py [seed]``
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from reasoner.run import run_script  # noqa: E402

# placements on a lattice in packing order, so every later box still finds room
sys.exit(run_script(Path(__file__).with_suffix(".yaml"), sys.argv[1:], settings={"placement": "packing"}))
