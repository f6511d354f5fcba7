"""The asv suite (airspeed velocity): the key figures of :mod:`benchmarks.suite` per commit.

asv installs each commit it measures into its own environment and imports this package from
the working tree. The figures come from the *measured* commit's own ``benchmarks/suite.py``
(:func:`suite`): each figure is written once, there, and an older commit is measured by its
own definitions. A figure whose function a commit does not have is skipped for that commit.
Run it with ``asv continuous main HEAD`` (docs/benchmarks.md).
"""

from __future__ import annotations

import importlib
import os
import sys
from pathlib import Path


def source_root() -> Path:
    """The checkout of the commit being measured: the folder that holds ``benchmarks/suite.py``
    beside the imported ``planner`` (a checkout on ``PYTHONPATH`` or an editable install), else
    asv's build folder of that commit (``$ASV_BUILD_DIR``, or ``$ASV_ENV_DIR/project``)."""
    import planner

    candidates = [Path(planner.__file__).resolve().parents[1]]
    for var, sub in (("ASV_BUILD_DIR", ""), ("ASV_ENV_DIR", "project")):
        if os.environ.get(var):
            candidates.append(Path(os.environ[var]) / sub)
    for root in candidates:
        if (root / "benchmarks" / "suite.py").is_file():
            return root
    raise NotImplementedError(f"no benchmarks/suite.py beside planner ({candidates})")


def suite():
    """The measured commit's :mod:`benchmarks.suite`."""
    root = str(source_root())
    mod = sys.modules.get("benchmarks.suite")
    if mod is not None and Path(mod.__file__).resolve().parents[1] == Path(root):
        return mod
    for name in [m for m in sys.modules if m == "benchmarks" or m.startswith("benchmarks.")]:
        del sys.modules[name]
    sys.path.insert(0, root)
    return importlib.import_module("benchmarks.suite")


def need(name: str):
    """The suite's function ``name``; a commit without it skips the benchmark."""
    fn = getattr(suite(), name, None)
    if fn is None:
        raise NotImplementedError(f"benchmarks.suite.{name} is not in this commit")
    return fn
