"""The drift's constants ``c`` and ``mu``, bounded over the states a mission can reach."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .scenario.validation import ScenarioError, fail
from .shapes import extent

__all__ = [
    "DriftConstants", "DRIFT_SAMPLES", "reachable_samples", "box_in_time", "drift_constants",
]


@dataclass(frozen=True)
class DriftConstants:
    """The drift's constants for the bounds.

    Attributes
    ----------
    c, mu : float
        Lipschitz and one-sided Lipschitz constants.
    c_source, mu_source : {"exact", "declared", "estimated"}
        Closed form (linear drift), declared and checked by sampling, or estimated by sampling
        with the safety factor :data:`planner.drift.SAFETY`.
    sampled_c, sampled_mu : float
        The largest values over the samples (the closed forms for a linear drift).
    """

    c: float
    mu: float
    c_source: str
    mu_source: str
    sampled_c: float
    sampled_mu: float

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


DRIFT_SAMPLES = 4096
"""States and times at which the Jacobian of a drift that is not linear is sampled."""


def reachable_samples(sc) -> tuple[np.ndarray, np.ndarray]:
    """States ``(n, N)`` and times ``(N,)`` the mission can reach, drawn uniformly (seed 0).

    The position components fill the bounding box of ``F``, the path, ``x0`` and ``xhat0``,
    widened by the error bounds' reach ``2 sqrt(V_M) + ||x0 - xhat0||``; the others fill
    their range along the reference over the mission (the polar angle, the heading or the
    constants, and ``x0``, ``xhat0``), widened the same; times fill ``[0, duration]``.
    """
    sy, shapes = sc.system, sc.shapes
    x0, xh0 = np.asarray(sy.x0, float), np.asarray(sy.xhat0, float)
    reach = 2.0 * math.sqrt(sc.bounds.V_M) + float(np.linalg.norm(x0 - xh0))
    boxes = [box_in_time(m, shapes.samples[0]) if shapes.moving else m.bounding_box()
             for m in shapes.region.members]
    g = shapes.samples[1]
    P = list(sy.position)
    lo = np.minimum.reduce([np.array(b[:2]) for b in boxes] + [g.min(0), x0[P], xh0[P]])
    hi = np.maximum.reduce([np.array(b[2:]) for b in boxes] + [g.max(0), x0[P], xh0[P]])
    n = sy.dim
    low, high = np.zeros(n), np.zeros(n)
    low[P], high[P] = lo - reach, hi + reach
    others = [i for i in range(n) if i not in P]
    if others:
        T = sc.simulation.duration
        tt = np.linspace(0.0, T, 2001)
        path, spec = shapes.path, sc.path
        if spec.others == "polar-angle":
            vals = path.angle(tt)[:, None]
        elif spec.others == "heading":
            vals = path.heading(tt)[:, None]
        else:
            vals = np.broadcast_to(np.asarray(spec.others, float), (tt.size, len(others)))
        if vals.shape[1] == len(others):
            vals = np.vstack([vals, x0[others], xh0[others]])
            low[others], high[others] = vals.min(0) - reach, vals.max(0) + reach
    rng = np.random.default_rng(0)
    pts = low[:, None] + (high - low)[:, None] * rng.random((n, DRIFT_SAMPLES))
    times = sc.simulation.duration * rng.random(DRIFT_SAMPLES)
    return pts, times


def box_in_time(member, t) -> tuple:
    """A box holding the moving member at every time of ``[t_0, t_N]``: its centre's track
    ``o + c(t_k)``, widened by the extent and the distance the centre moves between samples."""
    c = np.asarray(member.motion.translation(np.asarray(t, float))[0]) + np.asarray(member.centre)
    step = float(np.max(np.diff(t))) if len(t) > 1 else 0.0
    pad = extent(member) + 0.5 * step * float(member.motion.peak_speed(0.0))
    return (*(c.min(0) - pad), *(c.max(0) + pad))


def drift_constants(sc) -> DriftConstants:
    """``c`` and ``mu``: closed forms for a linear drift, else sampled (docs/DESIGN.md, 3)."""
    from .drift import SAFETY, DriftError

    sy = sc.system
    if sy.linear:
        c_s, mu_s = sy.matrix_constants
        where_c = where_mu = "for every x (a linear drift)"
    else:
        pts, times = reachable_samples(sc)
        try:
            c_s, mu_s, (ic, imu) = sy._drift.constants(pts, times)
        except DriftError as exc:
            raise ScenarioError(str(exc)) from None
        at = lambda k: (f"at x = ({', '.join(f'{v:.4g}' for v in pts[:, k])}), "  # noqa: E731
                        f"t = {times[k]:.4g}")
        where_c, where_mu = at(ic), at(imu)
    tol = lambda v: 1e-9 * abs(v) + 1e-12  # noqa: E731
    if sy.lipschitz is not None:
        if sy.lipschitz < c_s - tol(c_s):
            fail("system.lipschitz", sy.lipschitz,
                  f"the drift's Jacobian has 2-norm {c_s:.6g} {where_c}: declare at least that "
                  f"(or leave it out to estimate it)")
        c, c_src = sy.lipschitz, "declared"
    elif sy.linear:
        c, c_src = c_s, "exact"
    else:
        c, c_src = SAFETY * c_s, "estimated"
    if sy.mu is not None:
        if sy.mu < mu_s - tol(mu_s):
            fail("system.mu", sy.mu,
                  f"the drift's Jacobian has logarithmic norm {mu_s:.6g} {where_mu}: declare "
                  f"at least that (or leave it out to estimate it)")
        if sy.mu > c:
            fail("system.mu", sy.mu, f"must be <= the Lipschitz constant c = {c:g}")
        mu, mu_src = sy.mu, "declared"
    elif sy.linear:
        mu, mu_src = mu_s, "exact"
    else:
        mu, mu_src = min(mu_s + (SAFETY - 1.0) * c_s, c), "estimated"
    return DriftConstants(float(c), float(mu), c_src, mu_src, float(c_s), float(mu_s))


# -- TOML ------------------------------------------------------------------------------------
