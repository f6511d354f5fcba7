"""The path as the ``"optimal"`` family's program sees it (:mod:`planner.nlp.plane`): the path's
state ``(g, g', g'')`` and the signed distance ``sd_F(g(t))`` at a symbolic time, exact for a
circle (and a disk region, or a moving one whose motion has a closed form), from a cubic
B-spline table otherwise."""

from __future__ import annotations

import math
from collections import OrderedDict

import casadi as ca
import numpy as np

from ..paths import CirclePath
from ..regions import Disk

__all__ = ["path_model", "horizon"]


class _PathModel:
    """The path's state ``(g, g', g'')`` and the signed distance ``sd_F(g(t))`` for the program:
    exact for a circle (and a disk region), from a cubic B-spline table otherwise."""

    STEP = 4e-3
    """Table step (s)."""

    def __init__(self, geometry, horizon: float = 0.0):
        self.geo = geometry
        path, region = geometry.path, geometry.region
        self.exact = isinstance(path, CirclePath)
        # a moving region whose translation has a closed form (a circle, a constant velocity):
        # the symbolic path in its symbolic frame
        closed_form = geometry.moving and all(m.motion.kind in ("circle", "linear")
                                              for m in geometry.members)
        # the symbolic distance only where it is smooth and closed-form: disks
        disks = all(isinstance(getattr(m, "region", m), Disk) for m in geometry.members)
        self.exact_sd = self.exact and disks and (isinstance(region, Disk) or closed_form)
        if self.exact and self.exact_sd:
            return
        if geometry.moving:
            # sd(g(t), t) repeats with neither the path nor the motion alone: one table over
            # the plans' horizon
            self.period = None
            lo, hi = -1.0, float(horizon) + 1.0
        elif path.closed:
            self.period = float(path.period)
            lo, hi = -0.125 * self.period, 1.125 * self.period
        else:
            self.period = None
            lo, hi = -1.0, float(path.duration) + 1.0
        self.lo, self.hi = lo, hi
        n = int(math.ceil((hi - lo) / self.STEP)) + 1
        t = np.linspace(lo, hi, n)
        g, gd, gdd = path.state(t)
        sd = np.asarray(geometry.signed_distance(g, t), float)
        data = np.column_stack([g, gd, gdd, sd])        # (n, 7)
        self.table = ca.interpolant("path_table", "bspline", [t], data.ravel(order="C"))

    def _local(self, t):
        if self.period is not None:
            return t - self.period * ca.floor(t / self.period)
        return ca.fmin(ca.fmax(t, self.lo), self.hi)

    def state(self, t):
        """``vertcat(g, g', g'')`` at a symbolic time."""
        if self.exact:
            return ca.vertcat(*self.geo.path.state(t))
        return self.table(self._local(t))[:6]

    def sd(self, t):
        """``sd_F(g(t))``."""
        if self.exact_sd:
            return self.geo.signed_distance(ca.vertcat(*self.geo.path.state(t))[:2], t)
        return self.table(self._local(t))[6]


_PATH_MODELS: OrderedDict = OrderedDict()


def path_model(pb) -> _PathModel:
    """The path model of a problem, built once (its table is the costly part)."""
    if pb not in _PATH_MODELS:
        _PATH_MODELS[pb] = _PathModel(pb.geometry, horizon=horizon(pb))
        while len(_PATH_MODELS) > 8:
            _PATH_MODELS.popitem(last=False)
    return _PATH_MODELS[pb]


def horizon(pb) -> float:
    """The times a moving region's program plans over: the mission and a minute more (s)."""
    return max(float(pb.scenario.simulation.duration), 120.0) + 60.0
