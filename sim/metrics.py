"""The figures of DESIGN section 8, from closed-loop runs."""

from __future__ import annotations

import math

import numpy as np

from planner.bounds import BoundModel

__all__ = ["FIGURES", "figures", "average_figures", "cycle_crossings", "violations"]

FIGURES = ("on_path_share", "tracked_share", "out_in_ratio", "avg_max_dwell_s",
           "avg_min_dwell_s", "time_out_per_cycle_s", "time_in_per_cycle_s", "max_z_norm",
           "max_V", "crossings_per_cycle", "violations", "peak_speed", "peak_accel",
           "solve_ms_median")
"""Names of the figures, in report order."""


def _excursions(log):
    """Scheduled excursions that start within the run: ``(t0, t1)``."""
    T = log.t[-1]
    return [(r.t0, r.t0 + r.duration) for r in log.policy.schedule
            if r.kind == "excursion" and r.t0 < T]


def cycle_crossings(log) -> list[int]:
    """True-state crossings in each cycle (an excursion and the stable phase that follows).

    Only cycles completed within the run count.
    """
    starts = [a for a, _ in _excursions(log)]
    out = []
    for a, b in zip(starts, starts[1:]):
        out.append(sum(1 for tc, _ in log.crossings if a <= tc < b))
    return out


def violations(log, scenario) -> dict:
    """Count the violations of the guarantees in one run.

    ``V_M``: intervals after the first exit where ``V > V_M``; ``early_exit``: true exits
    while ``V > V_T`` (the min dwell not completed by the true state); ``late_entry``: true
    excursions longer than the max dwell of the tight bound from the errors at the true exit
    (the most permissive valid bound).
    """
    bm = BoundModel.from_scenario(scenario, method="tight")
    V, t = log.V, log.t
    dt = t[1] - t[0]
    outs = [tc for tc, kind in log.crossings if kind == "out"]
    ins = [tc for tc, kind in log.crossings if kind == "in"]
    first_exit = outs[0] if outs else t[-1] + 1
    after = t >= first_exit
    above = after & (V > scenario.bounds.V_M)
    n_vm = int(np.sum(above[1:] & ~above[:-1]) + (1 if above[0] else 0))
    k_of = lambda tc: min(len(t) - 1, int(round(tc / dt)))  # noqa: E731
    early = sum(1 for tc in outs if V[max(0, k_of(tc) - 1)] > scenario.bounds.V_T)
    late = 0
    for tc in outs:
        k = max(0, k_of(tc) - 1)
        allowed = float(bm.max_dwell(log.e1[k], log.e2[k]))
        back = [ti for ti in ins if ti > tc]
        spent = (back[0] if back else t[-1]) - tc
        if spent > allowed + 2 * dt:
            late += 1
    return {"V_M": n_vm, "early_exit": early, "late_entry": late}


def figures(log, scenario, *, tol: float = 0.1) -> dict:
    """The section 8 figures of one run.

    Parameters
    ----------
    log : SimLog
    scenario : Scenario
    tol : float
        Distance to ``g(t)`` that counts as tracking it (m), for ``tracked_share``.
    """
    t = log.t
    T = t[-1]
    dt = t[1] - t[0]
    pol = log.policy
    ref = pol.reference
    on_path = ref.on_path_time(0.0, T)
    P = list(scenario.system.position)
    g = ref.geometry.path.position(t)[0]
    tracked = np.linalg.norm(log.x[:, P] - g, axis=1) <= tol
    sched = pol.schedule
    ex = [r.duration for r in sched if r.kind == "excursion" and r.t0 + r.duration <= T + 1e-9]
    st = [r.duration for r in sched if r.kind == "stable" and r.t0 + r.duration <= T + 1e-9]
    cycles = max(1, len(_excursions(log)))
    outs = [tc for tc, kind in log.crossings if kind == "out"]
    first_exit = outs[0] if outs else T
    after = t >= first_exit
    _, xd, xdd, _ = ref.sample(t)
    viol = violations(log, scenario)
    solve = [r.solve_ms for r in sched]
    avg_max = float(np.mean(ex)) if ex else math.nan
    avg_min = float(np.mean(st)) if st else math.nan
    return {
        "on_path_share": on_path / T,
        "tracked_share": float(np.mean(tracked)),
        "out_in_ratio": avg_max / avg_min if st and ex else math.nan,
        "avg_max_dwell_s": avg_max,
        "avg_min_dwell_s": avg_min,
        "time_out_per_cycle_s": float(np.sum(~log.inside[:-1]) * dt / cycles),
        "time_in_per_cycle_s": float(np.sum(log.inside[:-1]) * dt / cycles),
        "max_z_norm": float(log.z[after].max()) if np.any(after) else float(log.z.max()),
        "max_V": float(log.V[after].max()) if np.any(after) else float(log.V.max()),
        "crossings_per_cycle": len(log.crossings) / cycles,
        "violations": int(sum(viol.values())),
        "peak_speed": float(np.linalg.norm(xd[:, P], axis=1).max()),
        "peak_accel": float(np.linalg.norm(xdd[:, P], axis=1).max()),
        "solve_ms_median": float(np.median(solve)) if solve else 0.0,
    }


def average_figures(logs, scenario, **kw) -> dict:
    """Figures averaged over runs (``violations`` summed, maxima taken as maxima)."""
    per = [figures(log, scenario, **kw) for log in logs]
    out = {}
    for key in FIGURES:
        vals = [p[key] for p in per]
        if key == "violations":
            out[key] = int(sum(vals))
        elif key in ("max_z_norm", "max_V", "peak_speed", "peak_accel"):
            out[key] = float(max(vals))
        else:
            out[key] = float(np.nanmean(vals))
    return out
