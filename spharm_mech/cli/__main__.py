"""``python -m spharm_mech.cli``: the ``spharm-mech`` command."""

import sys

from spharm_mech.cli import main

sys.exit(main())
