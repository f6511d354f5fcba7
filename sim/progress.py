"""Progress on stderr: a tqdm bar on a terminal, else one line at most every few seconds."""

from __future__ import annotations

import contextlib
import os
import sys
import time

__all__ = ["EVERY_S", "Lines", "progress_bar", "progress_to"]

_STREAM = None
"""Where progress goes (:func:`progress_to`); ``None``: ``sys.stderr`` at the time."""


def _stream():
    return sys.stderr if _STREAM is None else _STREAM


@contextlib.contextmanager
def progress_to(stream):
    """Send progress to ``stream`` within the block, whatever ``sys.stderr`` becomes (the
    command hides the solver's messages but not its progress).

    Examples
    --------
    >>> import io
    >>> out = io.StringIO()
    >>> with progress_to(out):
    ...     progress_bar(10, "run", "runs") .file is out
    True
    """
    global _STREAM
    old, _STREAM = _STREAM, stream
    try:
        yield stream
    finally:
        _STREAM = old

EVERY_S = float(os.environ.get("DWELLPLAN_PROGRESS_EVERY", "5"))
"""Least time between two progress lines on a pipe or a file (s); the first comes after it.
The environment variable ``DWELLPLAN_PROGRESS_EVERY`` sets it (``inf``: no lines)."""


class Lines:
    """A progress counter that prints ``desc: 42% (1.2e+06 of 3e+06 steps, 12 s)`` on its own
    line, at most once every ``every`` seconds (default :data:`EVERY_S`).

    Examples
    --------
    >>> import io
    >>> out, now = io.StringIO(), iter([0.0, 1.0, 6.0, 7.0])
    >>> bar = Lines(100, "run", "closed loop", every=5.0, file=out, clock=lambda: next(now))
    >>> bar.update(10); bar.update(40); bar.update(10)
    >>> out.getvalue()
    'closed loop: 50% (50 of 100 runs, 6 s)\\n'
    """

    def __init__(self, total: int, unit: str, desc: str, *, every: float | None = None,
                 file=None, clock=time.monotonic):
        self.total, self.unit, self.desc = total, unit, desc
        self.every = EVERY_S if every is None else every
        self.file = _stream() if file is None else file
        self.clock = clock
        self.start = self.last = clock()
        self.done = 0

    def update(self, n: int) -> None:
        self.done += n
        now = self.clock()
        if now - self.last >= self.every:
            self.last = now
            share = self.done / self.total if self.total else 1.0
            print(f"{self.desc}: {share:.0%} ({self.done:.4g} of {self.total:.4g} "
                  f"{self.unit}s, {now - self.start:.0f} s)", file=self.file, flush=True)

    def close(self) -> None:
        """Nothing to clear (lines stay)."""


def progress_bar(total: int, unit: str, desc: str, progress: bool | None = None):
    """The progress counter of a long loop, or ``None``.

    ``progress``: ``None`` (default) a tqdm bar when stderr is a terminal, else
    :class:`Lines`; ``True`` a tqdm bar; ``False`` none.

    Examples
    --------
    >>> progress_bar(10, "step", "closed loop", progress=False) is None
    True
    """
    if progress is False or total <= 0:
        return None
    stream = _stream()
    if progress is None and not (hasattr(stream, "isatty") and stream.isatty()):
        return Lines(total, unit, desc, file=stream)
    from tqdm import tqdm

    return tqdm(total=total, unit=unit, unit_scale=True, desc=desc, leave=False, file=stream)
