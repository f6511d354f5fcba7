"""The optimize command run inside the test's process, seen as a shell sees it: exit status,
standard output and standard error.

``dwellplan.cli.main`` turns every error into its one line and an exit status (a bug included:
exit 1, "internal error"), so running it here checks what a user's shell would get, without a
new interpreter (0.4-0.8 s each). The tests that check the interpreter's own entry points
(``python -m dwellplan``, ``python -m planner``, the console script's version, a pipe) still
start one.
"""

from __future__ import annotations

import contextlib
import io
import os
from dataclasses import dataclass

from dwellplan.cli import main

__all__ = ["Completed", "optimize"]


@dataclass(frozen=True)
class Completed:
    """What the command gave: the fields of :class:`subprocess.CompletedProcess` a test reads."""

    returncode: int
    stdout: str
    stderr: str


def optimize(*args: str, cwd: str | os.PathLike | None = None) -> Completed:
    """Run ``optimize ARGS`` (from the folder ``cwd``) in this process."""
    out, err = io.StringIO(), io.StringIO()
    with (contextlib.chdir(cwd) if cwd is not None else contextlib.nullcontext(),
          contextlib.redirect_stdout(out), contextlib.redirect_stderr(err)):
        code = main([str(a) for a in args])
    return Completed(code, out.getvalue(), err.getvalue())
