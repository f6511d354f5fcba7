"""The warm solve's fast path: Newton's method on the KKT conditions of the last active set."""

from __future__ import annotations

import casadi as ca
import numpy as np

__all__ = ["active_set_newton"]


def active_set_newton(program, x0, lam_x0, lam_g0, p, *, tol=1e-7, max_iter=8):
    """Re-solve the KKT conditions of ``program`` on the active set of a previous solve.

    Returns ``(x, lam_x, lam_g)`` when Newton's method converges to a point that satisfies
    every constraint and whose multipliers have the right signs (so it is the same optimum
    IPOPT would find), else ``None``.

    Parameters
    ----------
    program : ExcursionProgram
        Gives the bounds (``lbw, ubw, lbg, ubg``), :meth:`~ExcursionProgram.kkt` and
        :meth:`~ExcursionProgram.constraints`.
    x0, lam_x0, lam_g0 : arrays
        The previous solution and its multipliers (IPOPT's: positive at upper bounds).
    p : array
        The parameters of this solve.
    """
    lbg, ubg, lbw, ubw = program.lbg, program.ubg, program.lbw, program.ubw
    act_tol = 1e-8
    eq = lbg == ubg
    A = np.flatnonzero(eq | (np.abs(lam_g0) > act_tol))
    fixed = lbw == ubw
    B = np.flatnonzero(fixed | (np.abs(lam_x0) > act_tol))
    # which side is active: IPOPT's multipliers are positive at upper bounds
    bA = np.where(eq[A] | (lam_g0[A] > 0), ubg[A], lbg[A])
    bB = np.where(fixed[B] | (lam_x0[B] > 0), ubw[B], lbw[B])
    if not (np.all(np.isfinite(bA)) and np.all(np.isfinite(bB))):
        return None
    n, nA, nB, m = x0.size, A.size, B.size, lbg.size
    x, lamA, lamB = x0.copy(), lam_g0[A].copy(), lam_x0[B].copy()
    p_dm = ca.DM(p)     # converted once: the parameters do not change in the loop
    for _ in range(max_iter):
        lam = np.zeros(m)
        lam[A] = lamA
        out = program.kkt(x, lam, p_dm).full().ravel()
        grad, gv = out[:n], out[n:n + m]
        J = out[n + m:n + m + m * n].reshape(m, n)
        H = out[n + m + m * n:].reshape(n, n)
        r1 = grad.copy()
        r1[B] += lamB
        res = np.concatenate([r1, gv[A] - bA, x[B] - bB])
        if np.max(np.abs(res)) < tol:
            break
        K = np.zeros((n + nA + nB, n + nA + nB))
        K[:n, :n] = H
        K[:n, n:n + nA] = J[A].T
        K[n:n + nA, :n] = J[A]
        K[:n, n + nA:][B, np.arange(nB)] = 1.0
        K[n + nA:, :n][np.arange(nB), B] = 1.0
        if not (np.all(np.isfinite(K)) and np.all(np.isfinite(res))):
            return None
        # a tiny primal-dual regularisation keeps K regular when the active constraints
        # are dependent (Newton's residual is still evaluated exactly)
        K[np.arange(n), np.arange(n)] += 1e-10
        K[np.arange(n, K.shape[0]), np.arange(n, K.shape[0])] -= 1e-10
        try:
            step = np.linalg.solve(K, -res)
        except np.linalg.LinAlgError:
            return None
        x = x + step[:n]
        lamA = lamA + step[n:n + nA]
        lamB = lamB + step[n + nA:]
        if np.max(np.abs(step)) < 1e-10:
            # converged quadratically: the residual after this step is of order step^2
            gv = program.constraints(x, p)
            break
    else:
        return None
    slack = 1e-7
    if np.any(gv < lbg - slack) or np.any(gv > ubg + slack):
        return None
    if np.any(x < lbw - slack) or np.any(x > ubw + slack):
        return None
    ineqA = ~eq[A]
    sideA = lam_g0[A] > 0
    if np.any(ineqA & sideA & (lamA < -act_tol)) or np.any(ineqA & ~sideA & (lamA > act_tol)):
        return None
    sideB = lam_x0[B] > 0
    freeB = ~fixed[B]
    if np.any(freeB & sideB & (lamB < -act_tol)) or np.any(freeB & ~sideB & (lamB > act_tol)):
        return None
    lam_g = np.zeros(m)
    lam_g[A] = lamA
    lam_x = np.zeros(lbw.size)
    lam_x[B] = lamB
    return x, lam_x, lam_g
