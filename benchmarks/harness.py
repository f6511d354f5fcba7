"""Timing helpers of the benchmarks: repeats, medians and spread, a result table."""

from __future__ import annotations

import gc
import math
import time
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Timing", "timed", "repeat", "Row", "format_table"]


@dataclass(frozen=True)
class Timing:
    """Wall times of repeated runs of one thing (s).

    Attributes
    ----------
    samples : tuple of float
    """

    samples: tuple

    @property
    def median(self) -> float:
        return float(np.median(self.samples))

    @property
    def p95(self) -> float:
        return float(np.percentile(self.samples, 95))

    @property
    def spread(self) -> tuple:
        """``(min, max)``."""
        return float(np.min(self.samples)), float(np.max(self.samples))

    @property
    def iqr(self) -> float:
        """Interquartile range."""
        q1, q3 = np.percentile(self.samples, [25, 75])
        return float(q3 - q1)

    def summary(self, scale: float = 1.0) -> dict:
        """Median, p95, min, max, IQR and count, times ``scale`` (1e3 for ms)."""
        lo, hi = self.spread
        return {"median": self.median * scale, "p95": self.p95 * scale, "min": lo * scale,
                "max": hi * scale, "iqr": self.iqr * scale, "n": len(self.samples)}


def timed(fn, *args, **kw):
    """``(result, seconds)`` of one call, the garbage collector held off."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        tic = time.perf_counter()
        out = fn(*args, **kw)
        return out, time.perf_counter() - tic
    finally:
        if enabled:
            gc.enable()


def repeat(fn, repeats: int, *, warmup: int = 0) -> tuple:
    """``(last result, Timing)`` of ``repeats`` calls of ``fn()`` after ``warmup`` calls."""
    out = None
    for _ in range(warmup):
        out = fn()
    samples = []
    for _ in range(repeats):
        out, s = timed(fn)
        samples.append(s)
    return out, Timing(tuple(samples))


@dataclass
class Row:
    """One line of the benchmark table.

    Attributes
    ----------
    name : str
    value : float
    unit : str
    target : str
        The target, as text (``"<= 1"``), empty when none.
    ok : bool or None
        Whether the target is met (``None``: no target).
    note : str
        Spread, baseline or caveat.
    """

    name: str
    value: float
    unit: str
    target: str = ""
    ok: bool | None = None
    note: str = ""
    extra: dict = field(default_factory=dict)


def _fmt(v: float) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    a = abs(v)
    if a >= 1e5:
        return f"{v:.3g}"
    if a >= 100:
        return f"{v:.0f}"
    if a >= 1:
        return f"{v:.3g}"
    return f"{v:.3g}"


def format_table(rows) -> str:
    """The rows as a Markdown table."""
    lines = ["| measure | value | unit | target | met | notes |", "|---|---|---|---|---|---|"]
    for r in rows:
        met = "" if r.ok is None else ("yes" if r.ok else "no")
        lines.append(f"| {r.name} | {_fmt(r.value)} | {r.unit} | {r.target} | {met} | "
                     f"{r.note} |")
    return "\n".join(lines)
