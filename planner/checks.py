"""Checks of the regions' and paths' arguments (one clear ValueError line each), and two tiny
helpers they share."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["finite", "positive", "nonzero", "pair", "set_fields", "dot"]


def finite(value, name):
    """``value`` as a finite float, else ``ValueError`` naming ``name``.

    >>> finite("2.5", "radius")
    2.5
    """
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r}: must be a finite number") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} = {x:g}: must be a finite number")
    return x


def positive(value, name):
    """``value`` as a float ``> 0``, else ``ValueError`` naming ``name``."""
    x = finite(value, name)
    if not x > 0:
        raise ValueError(f"{name} = {x:g}: must be > 0")
    return x


def nonzero(value, name):
    """``value`` as a non-zero float (its sign sets a direction)."""
    x = finite(value, name)
    if x == 0:
        raise ValueError(f"{name} = 0: must be non-zero (its sign sets the direction)")
    return x


def pair(value, name):
    """``value`` as an array of 2 finite numbers."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r}: must be 2 finite numbers") from None
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} = {value!r}: must be 2 finite numbers")
    return a


def set_fields(obj, **kw):
    """Set the fields of a frozen dataclass (in its ``__post_init__``)."""
    for k, v in kw.items():
        object.__setattr__(obj, k, v)


def dot(a, b):
    """Row-wise dot product over the last axis."""
    return np.sum(a * b, axis=-1)
