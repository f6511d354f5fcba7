"""The one root finder: elementwise bisection with a fixed number of halvings.

Every dwell time, hold time and fit time of the planner is the first time a monotone or convex
bound function crosses a level. They all go through :func:`bisect`, whose steps do not depend
on the other elements of the array (a fixed number of halvings, no early exit on the whole
array), so that a run's numbers are the same alone and inside any batch.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["bisect", "bracket", "first_crossing", "least_satisfying"]

HALVINGS = 80
"""Halvings of every bisection: the bracket shrinks by ``2**-80``, below double precision for
any bracket up to ``1e6`` s."""


def bisect(h, lo, hi, *, halvings: int = HALVINGS):
    """Elementwise bisection of ``h`` on ``[lo, hi]``, where ``h(lo) <= 0 < h(hi)``.

    Returns the upper end of the final bracket: the smallest representable point where
    ``h`` is positive, to ``(hi - lo) * 2**-halvings``.

    Parameters
    ----------
    h : callable
        Vectorised: ``h(s)`` for an array ``s`` of the shape of ``lo``.
    lo, hi : float or array
    halvings : int

    Examples
    --------
    >>> round(float(bisect(lambda s: s * s - 2.0, 0.0, 2.0)), 12)
    1.414213562373
    """
    lo, hi = np.broadcast_arrays(np.asarray(lo, float), np.asarray(hi, float))
    if lo.ndim == 0:
        # one element: the same halvings on floats (the same arithmetic, without the cost of
        # array operations on one number)
        a, b = float(lo), float(hi)
        for _ in range(halvings):
            mid = 0.5 * (a + b)
            if h(mid) > 0:
                b = mid
            else:
                a = mid
        return np.asarray(b)
    lo, hi = lo.copy(), hi.copy()
    for _ in range(halvings):
        mid = 0.5 * (lo + hi)
        pos = np.asarray(h(mid)) > 0
        lo, hi = np.where(pos, lo, mid), np.where(pos, mid, hi)
    return hi


def bracket(h, shape, *, start: float = 1.0, limit: float = 1e6):
    """Upper ends ``hi`` with ``h(hi) > 0``, doubling from ``start``; ``inf`` where ``h`` stays
    non-positive up to ``limit``.

    Elementwise: each element doubles until its own ``h`` turns positive.

    Examples
    --------
    >>> bracket(lambda s: s - np.array([3.0, 1e9]), (2,)).tolist()
    [4.0, inf]
    """
    if shape == ():
        # one element: the same doublings on floats
        hi = float(start)
        with np.errstate(over="ignore", invalid="ignore"):
            for _ in range(int(math.ceil(math.log2(limit / start))) + 1):
                if not (h(hi) <= 0 and hi < limit):
                    break
                hi = 2.0 * hi
            return np.asarray(math.inf if h(hi) <= 0 else hi)
    hi = np.full(shape, float(start))
    with np.errstate(over="ignore", invalid="ignore"):
        for _ in range(int(math.ceil(math.log2(limit / start))) + 1):
            low = (np.asarray(h(hi)) <= 0) & (hi < limit)
            if not np.any(low):
                break
            hi = np.where(low, 2.0 * hi, hi)
        never = np.asarray(h(hi)) <= 0
    return np.where(never, math.inf, hi)


def first_crossing(h, shape, *, start: float = 1.0, limit: float = 1e6):
    """Smallest ``s > 0`` where ``h(s)`` turns positive, for ``h(0) <= 0`` and a single sign
    change (``h`` monotone, or convex); ``inf`` where there is none below ``limit``.

    Examples
    --------
    >>> round(float(first_crossing(lambda s: np.exp(s) - 3.0, ())), 12)
    1.098612288668
    """
    hi = bracket(h, shape, start=start, limit=limit)
    finite = np.isfinite(hi)
    safe = np.where(finite, hi, 1.0)
    with np.errstate(over="ignore", invalid="ignore"):
        root = bisect(h, np.zeros(shape), safe)
    return np.where(finite, root, math.inf)


def least_satisfying(ok, x0: float, *, rtol: float = 1e-4, limit: float = 1e4):
    """The least ``x >= x0`` with ``ok(x)``, for a scalar predicate ``ok`` that stays true
    once true (a limit high enough, a margin wide enough): ``x0`` itself, else doubling to a
    bracket and bisecting it to ``rtol`` relative (the upper end, where ``ok`` holds);
    ``None`` where ``ok`` fails up to ``limit * x0``.

    Examples
    --------
    >>> round(least_satisfying(lambda v: v * v >= 2.0, 1.0, rtol=1e-9), 6)
    1.414214
    >>> least_satisfying(lambda v: v >= 1.0, 3.0), least_satisfying(lambda v: False, 1.0)
    (3.0, None)
    """
    if ok(x0):
        return x0
    lo, hi = x0, 2.0 * x0
    while not ok(hi):
        lo, hi = hi, 2.0 * hi
        if hi > limit * x0:
            return None
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi
