"""Baseline: one closed-loop run with the plant integrated by SciPy's ``solve_ivp``.

The same sampled-data loop as :func:`sim.simulate` (the controller and observer inputs held
over each step, the law chosen by the true state, one disturbance draw per step from the
run's generator, the policy replanning at its scheduled switches), written step by step as a
user of SciPy would: the planner's reference sampled at the step ends, the plant and the
estimate integrated over each step by ``solve_ivp`` (RK45) instead of the exact
zero-order-hold transition.
"""

from __future__ import annotations

import time

import numpy as np

from planner.problem import as_problem

__all__ = ["simulate_ivp"]


def simulate_ivp(problem, make_policy, *, seed: int = 0, duration: float = 3.0,
                 dt: float | None = None, rtol: float = 1e-9, atol: float = 1e-12) -> dict:
    """Run the closed loop once with ``solve_ivp``.

    Returns
    -------
    dict
        ``t``, ``x`` (N x n), ``crossings`` (list of ``(t, "in"|"out")``), ``wall_s``,
        ``steps`` (system-steps), ``rhs_evaluations``.
    """
    from scipy.integrate import solve_ivp

    pb = as_problem(problem)
    sc = pb.scenario
    dt = sc.simulation.dt if dt is None else float(dt)
    n = sc.system.dim
    N = int(round(duration / dt)) + 1
    t = np.arange(N) * dt
    A = sc.system.matrix
    k1, k2, dbar = sc.gains.k1, sc.gains.k2, sc.dbar
    sliding = sc.gains.observer == "sliding-mode"
    hg = dbar ** 2 / sc.gains.eps
    low, high = sc.disturbance.low, sc.disturbance.high
    rng = np.random.default_rng(seed)
    P = list(sc.system.position)
    tic = time.perf_counter()
    pol = make_policy(pb)
    F = pol.geometry.region
    x, xh = np.array(sc.system.x0, float), np.array(sc.system.xhat0, float)
    start = pol.start_point(0.0)
    t_next = pol.begin(0.0, float(np.linalg.norm(xh - start)), float(np.linalg.norm(x - xh)))
    X = np.zeros((N, n))
    crossings, was_inside, nfev = [], None, 0
    for k in range(N):
        if t[k] >= t_next - 1e-9:
            xb = pol.reference.sample([t[k]])[0][0]
            t_next = pol.switch(t_next, float(np.linalg.norm(xh - xb)),
                                float(np.linalg.norm(x - xh)))
        inside = bool(F.signed_distance(x[P]) <= 0.0)
        if was_inside is not None and inside != was_inside:
            crossings.append((float(t[k]), "in" if inside else "out"))
        was_inside = inside
        X[k] = x
        if k == N - 1:
            break
        xb0, xb1 = pol.reference.sample([t[k], t[k + 1]])[0]
        e1, e2 = xh - xb0, x - xh
        if inside:
            vr = k2 * e2 + dbar * np.sign(e2) if sliding else (k2 + hg) * e2
        else:
            vr = np.zeros(n)
        v = (xb1 - xb0) / dt - A @ xh - k1 * e1 - vr
        d = rng.uniform(low, high, size=n)
        u = np.concatenate([v + d, v + vr])

        def rhs(_, z, u=u):
            return np.concatenate([A @ z[:n], A @ z[n:]]) + u

        sol = solve_ivp(rhs, (t[k], t[k + 1]), np.concatenate([x, xh]), method="RK45",
                        rtol=rtol, atol=atol)
        nfev += sol.nfev
        x, xh = sol.y[:n, -1].copy(), sol.y[n:, -1].copy()
    wall = time.perf_counter() - tic
    return {"t": t, "x": X, "crossings": crossings, "wall_s": wall, "steps": N - 1,
            "rhs_evaluations": nfev}
