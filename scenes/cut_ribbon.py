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

from reasoner.run import run_script  # noqa: E402

sys.exit(run_script(Path(__file__).with_suffix(".yaml"), sys.argv[1:]))
