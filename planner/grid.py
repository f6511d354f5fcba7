"""The best smootherstep design under given limits, by a grid over weights and cushion depth."""

from __future__ import annotations

import itertools
import math

import numpy as np

from .bounds import BoundModel
from .certificate import certify
from .plan import Plan, _cycles
from .policy import exit_state
from .reference import Geometry, Reference, Segment
from .scenario import Limits, Scenario
from .smootherstep import excursion_segments

__all__ = ["exit_state", "smootherstep_cycles", "best_smootherstep"]


def smootherstep_cycles(scenario: Scenario, partition, cushion: float, *, cycles: int = 2,
                        method: str = "tight", stable_factors=(1.0, 1.25, 1.5, 2.0, 3.0),
                        limits: Limits | None = None):
    """A certified steady run of the paper's design from the exit state, or ``None``.

    Each excursion lasts the max dwell of ``method`` from the bound state, shortened so that
    the reach at its end fits the cushion; each stable phase lasts the min dwell times the
    smallest factor of ``stable_factors`` that passes the certificate.
    """
    bm = BoundModel.from_scenario(scenario, method=method)
    geo = Geometry.from_scenario(scenario)
    exit_depth = scenario.design.exit_depth
    margin = 2e-3
    for factor in stable_factors:
        e1, e2 = exit_state(scenario)
        segs, t, ok = [], 0.0, True
        for _ in range(cycles):
            T = float(bm.max_dwell(e1, e2))
            lo, hi = 0.0, T       # the reach at the end must fit the cushion
            if float(bm.reach(*bm.grow(e1, e2, T))) > cushion - margin:
                for _ in range(60):
                    mid = 0.5 * (lo + hi)
                    fits = float(bm.reach(*bm.grow(e1, e2, mid))) <= cushion - margin
                    lo, hi = (mid, hi) if fits else (lo, mid)
                T = lo
            if T <= 0.05:
                ok = False
                break
            segs += excursion_segments(t, tuple(p * T for p in partition), exit_depth, cushion)
            e1, e2 = (float(v) for v in bm.grow(e1, e2, T))
            t += T
            Ta = max(scenario.design.alpha, float(bm.min_dwell(e1, e2))) * factor
            if not math.isfinite(Ta):
                ok = False
                break
            segs.append(Segment(t, t + Ta, cushion, exit_depth, "stable"))
            e1, e2 = (float(v) for v in bm.decay(e1, e2, Ta))
            t += Ta
        if not ok:
            return None
        ref = Reference(geo, segs)
        cert = certify(ref, scenario, *exit_state(scenario), limits=limits,
                       first_stable_relaxed=False)
        if cert.passed:
            return ref, cert
    return None


def best_smootherstep(scenario: Scenario, *, cycles: int = 2, vmax: float | None = None,
                      amax: float | None = None, method: str = "tight", p1=None, p3=None,
                      cushions=None) -> Plan | None:
    """The best certified smootherstep design under the limits, over a grid of ``p`` and depth.

    Runs start from the exit state (see :func:`exit_state`), like
    ``planner.plan(..., start="exit")``, so both designs are compared on the same steady
    cycles. Returns ``None`` when no grid point passes the certificate.

    Examples
    --------
    >>> from planner.scenario import load_scenario
    >>> best = best_smootherstep(load_scenario("paper-simulation"), cycles=1, vmax=6.0,
    ...                          amax=40.0, p1=[0.3], p3=[0.3], cushions=[0.9])
    >>> best is not None and best.certificate.passed
    True
    """
    R = scenario.region.radius
    p1 = p1 if p1 is not None else np.arange(0.1, 0.51, 0.1)
    p3 = p3 if p3 is not None else np.arange(0.1, 0.51, 0.1)
    cushions = cushions if cushions is not None else np.linspace(0.4 * R, R, 5)
    limits = Limits(vmax if vmax is not None else scenario.limits.speed,
                    amax if amax is not None else scenario.limits.accel)
    best, best_share = None, -1.0
    for a, c, depth in itertools.product(p1, p3, cushions):
        if a + c > 1.0 + 1e-12 or depth > R:
            continue
        part = (float(a), float(max(0.0, 1.0 - a - c)), float(c))
        out = smootherstep_cycles(scenario, part, float(depth), cycles=cycles, method=method,
                                  limits=limits)
        if out is None:
            continue
        ref, cert = out
        share = ref.on_path_time() / ref.t_end
        if share > best_share:
            best_share = share
            best = Plan(scenario, "smootherstep", method, ref, _cycles(ref), cert,
                        {"grid": {"partition": part, "cushion": float(depth)}},
                        exit_state(scenario))
    return best
