"""Serve ketchup with a squeeze bottle (paper section V-A, Fig. 6 top).

One hand picks the bottle, holds it upside down above the bowl (both
objects' heights from the knowledge base) and squeezes.

Run: ``python scenes/serve_ketchup_bottle.py [seed]``
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from reasoner.run import run_script  # noqa: E402

sys.exit(run_script(Path(__file__).with_suffix(".yaml"), sys.argv[1:]))
