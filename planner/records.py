"""Typed records of a plan: its cycles (stable phase and excursion) and its solver's statistics.

The records read like attributes (``plan.cycles[1].excursion.weights``). The dict spelling of
release 0.1 (``plan.cycles[1]["excursion"]["weights"]``, ``plan.solver["success"]``) still works
for one release, with a :class:`DeprecationWarning`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

from .certificate import phase_intervals

__all__ = ["ItemAccess", "StableRecord", "ExcursionRecord", "Cycle", "SolverStats",
           "cycles_of"]


class ItemAccess:
    """The dict spelling of a record's fields, deprecated (one release)."""

    __iter__ = None   # a record is not a sequence: iter() and list() raise TypeError

    def __getitem__(self, key):
        if not isinstance(key, str) or not hasattr(self, key):
            raise KeyError(key)
        warnings.warn(f"{type(self).__name__}[{key!r}] is deprecated and goes in the next "
                      f"release: use .{key}", DeprecationWarning, stacklevel=2)
        return getattr(self, key)


@dataclass(frozen=True)
class StableRecord(ItemAccess):
    """A stable phase of a plan: start, duration (s) and the depth it ends at (m)."""

    t0: float
    duration: float
    exit_depth: float


@dataclass(frozen=True)
class ExcursionRecord(ItemAccess):
    """An excursion of a plan.

    Attributes
    ----------
    t0, duration : float
        Start and duration (s).
    weights : tuple of 3 floats
        Partition weights ``p1, p2, p3`` (exit, on the path, return).
    switching_times : tuple of 4 floats
        Leaving ``F``'s point, reaching the path, leaving it, the end (s).
    cushion : float
        The depth it ends at (m).
    """

    t0: float
    duration: float
    weights: tuple
    switching_times: tuple
    cushion: float


@dataclass(frozen=True)
class Cycle(ItemAccess):
    """One cycle: a stable phase and the excursion after it (``None`` at the plan's end)."""

    stable: StableRecord | None
    excursion: ExcursionRecord | None


@dataclass(frozen=True)
class SolverStats(ItemAccess):
    """How a plan was solved.

    Attributes
    ----------
    status : str
        IPOPT's return status, ``"Active_Set_Newton"``, or ``"closed form"`` for the paper's
        design.
    success : bool
    iterations : int
    solve_ms : float
    attempts : tuple of str
        The retry ladder's attempts, one line each (:class:`planner.nlp.Attempt`).
    """

    status: str
    success: bool
    iterations: int = 0
    solve_ms: float = 0.0
    attempts: tuple = ()


def cycles_of(reference) -> list:
    """Per-cycle switching times, durations, weights and cushion depth of a reference.

    Examples
    --------
    >>> from planner.problem import as_problem
    >>> from planner.reference import Reference, Segment
    >>> from planner.smootherstep import excursion_segments
    >>> ref = Reference(as_problem("paper-simulation").geometry,
    ...                 [Segment(0.0, 1.0, 0.9, 0.0, "stable")]
    ...                 + excursion_segments(1.0, (0.3, 0.4, 0.3), 0.0, 0.9))
    >>> [round(w, 12) for w in cycles_of(ref)[0].excursion.weights]
    [0.3, 0.4, 0.3]
    """
    out = []
    stable = None
    for kind, a, b in phase_intervals(reference):
        segs = [s for s in reference.segments if a - 1e-12 <= s.t0 < b - 1e-12]
        if kind == "stable":
            stable = StableRecord(a, b - a, segs[-1].end)
            continue
        dur = {}
        for s in segs:          # a transition may be made of several blends
            dur[s.phase] = dur.get(s.phase, 0.0) + s.duration
        T = b - a
        T1, T2, T3 = (dur.get(k, 0.0) for k in ("exit", "path", "return"))
        out.append(Cycle(stable, ExcursionRecord(a, T, (T1 / T, T2 / T, T3 / T),
                                                 (a, a + T1, a + T1 + T2, b), segs[-1].end)))
        stable = None
    if stable is not None:
        out.append(Cycle(stable, None))
    return out
