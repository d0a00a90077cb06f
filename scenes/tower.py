"""A tower of three blocks in a given order (issue 13, docs/tamp.md).

Blocks are ``_block``s: a block's top face is its support area, ``clear``
says nothing stands on it, and ``_block.stack``/``_block.unstack`` (written
only in ontology/objects/tamp.ttl) use the existing place and pick bodies.

Run: ``python scenes/tower.py [seed]``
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
