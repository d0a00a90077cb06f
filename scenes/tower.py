"""A tower of three blocks in a given order (docs/tamp.md).

Blocks are ``_block``s: a block's top face is its support area, ``clear``
says nothing stands on it, and ``_block.stack``/``_block.unstack`` (written
only in ontology/objects/tamp.ttl) use the existing place and pick bodies.

Run: ``python scenes/tower.py [seed]``
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from reasoner.run import run_script  # noqa: E402

sys.exit(run_script(Path(__file__).with_suffix(".yaml"), sys.argv[1:]))
