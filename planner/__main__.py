"""``python -m planner``: deprecated spelling of ``python -m dwellplan`` (the ``optimize`` command).

The planner does not depend on the command; this alias only runs the ``dwellplan`` module, as
``python -m dwellplan`` would, after a one-line deprecation notice on stderr. It goes in the
next release.
"""

import runpy
import sys

print("optimize: warning: 'python -m planner' is deprecated and goes in the next release: use "
      "'python -m dwellplan' or the 'optimize' command", file=sys.stderr)
sys.argv[0] = "dwellplan"
runpy.run_module("dwellplan", run_name="__main__", alter_sys=True)
