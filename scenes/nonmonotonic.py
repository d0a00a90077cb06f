"""A non-monotonic problem (Lagriffoul et al., docs/tamp.md): the blocker must leave its goal and come back.

The blocker stands on its goal spot in the opening of a U of walls, in front
of the target, whose goal is the plate. Grounding writes
``(obstructs blocker target table)``; the replanned solution moves the blocker
away, takes the target to the plate and then puts the blocker back on its spot
(the obstacle guard ends once the target has left the table).

Run: ``python scenes/nonmonotonic.py [seed]``
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from reasoner.run import run_script  # noqa: E402

sys.exit(run_script(Path(__file__).with_suffix(".yaml"), sys.argv[1:]))
