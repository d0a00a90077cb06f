"""PDDLStream's kitchen: clean the cabbage in the sink, then cook it on the stove (docs/tamp.md).

``_food.clean`` and ``_food.cook`` are templates written only in the ontology
(ontology/objects/tamp.ttl); their body is the existing place body, so no
Python was added for them.

Run: ``python scenes/kitchen.py [seed]``
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from reasoner.run import run_script  # noqa: E402

sys.exit(run_script(Path(__file__).with_suffix(".yaml"), sys.argv[1:]))
