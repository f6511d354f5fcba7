"""``python -m planner``: the ``optimize`` command (which sits on top of planner and sim)."""

import sys

from dwellplan.cli import main

sys.exit(main())
