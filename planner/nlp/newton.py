"""The warm solve's fast path: Newton's method on the KKT conditions of an active set."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spl

from .evaluate import BufferedFunction

__all__ = ["active_set_newton", "SparseKKT"]

_ACT_TOL = 1e-8
"""A multiplier above this (in magnitude) marks its constraint active."""

_SLACK = 1e-7
"""How far a point may lie outside a bound and still count as feasible (IPOPT's tolerance)."""


def _on(v, up, lo, hi):
    """Where ``v`` lies on its active side's bound (to IPOPT's tolerance, relative)."""
    return np.abs(v - np.where(up, hi, lo)) <= 1e-6 * np.maximum(1.0, np.abs(v))


def _fraction_to_bounds(program, x, dx, B):
    """The longest fraction of the step ``dx`` (at most 1) that keeps the free variables
    strictly within their bounds within them, by a margin: far from the solution a full step
    can leave the domain where the program's expressions mean anything (a negative duration).
    The variables held at a bound (``B``) and those already on one are left out."""
    lo, hi = program.lbw, program.ubw
    free = (x > lo) & (x < hi)
    free[B] = False
    with np.errstate(divide="ignore", invalid="ignore"):
        room = np.where(dx < 0, (lo - x) / dx, np.where(dx > 0, (hi - x) / dx, np.inf))
    room = room[free & np.isfinite(room)]
    alpha = float(room.min()) if room.size else np.inf
    return 1.0 if alpha > 1.0 else 0.9 * alpha


class _SparseLayout:
    """Where each entry of the active-set KKT matrix ``K`` (:func:`_kkt_step`) lies in its
    compressed-column arrays, for one structure of ``H``, ``JA`` and ``B``: Newton's
    iterations on one active set change the values only, and each then fills ``K`` by one
    sum (``np.bincount``) instead of a sort of its triplets. ``K`` is the matrix scipy's
    ``coo -> csc`` conversion builds, entry for entry (the same indices and pointers, the same
    values but the sign of a zero: the sum starts at ``+0.0``, so an entry of ``-0.0`` off
    the diagonal is ``+0.0`` here): the entries that share a place are a diagonal of ``H``
    and its regularisation, whose sum is exact in either order."""

    def __init__(self, H, JA, B):
        n, nA, nB = H.shape[0], JA.shape[0], B.size
        N = n + nA + nB
        iB, diag = n + nA + np.arange(nB), np.arange(N)
        rows = np.concatenate([H.row, n + JA.row, JA.col, iB, B, diag])
        cols = np.concatenate([H.col, JA.col, n + JA.row, B, iB, diag])
        place, self.where = np.unique(cols.astype(np.int64) * N + rows, return_inverse=True)
        self.indices = (place % N).astype(np.int32)
        self.indptr = np.concatenate([[0], np.cumsum(np.bincount(place // N, minlength=N))]
                                     ).astype(np.int32)
        self.fixed = np.concatenate([np.ones(2 * nB), np.where(diag < n, 1e-10, -1e-10)])
        self.N, self.size = N, place.size

    def matrix(self, H, JA):
        data = np.bincount(self.where, np.concatenate([H.data, JA.data, JA.data, self.fixed]),
                           minlength=self.size)
        return sp.csc_matrix((data, self.indices, self.indptr), shape=(self.N, self.N))


def _kkt_step(H, JA, B, res, layout=None):
    """The Newton step ``K d = -res`` of the active-set KKT matrix
    ``K = [[H, JA', EB'], [JA, 0, 0], [EB, 0, 0]]`` (``EB`` the rows of the identity at the
    held variables ``B``), dense or sparse as ``H`` is; ``None`` when it is singular or not
    finite. A tiny primal-dual regularisation (1e-10) keeps ``K`` regular when the active
    constraints are dependent (Newton's residual is still evaluated exactly). ``layout``
    (sparse ``H`` only): the :class:`_SparseLayout` of this structure, else it is made."""
    n, nA, nB = H.shape[0], JA.shape[0], B.size
    if not np.all(np.isfinite(res)):
        return None
    if sp.issparse(H):
        H, JA = H.tocoo(), sp.coo_matrix(JA)
        K = (layout or _SparseLayout(H, JA, B)).matrix(H, JA)
        if not np.all(np.isfinite(K.data)):
            return None
        try:
            step = spl.splu(K).solve(-res)
        except RuntimeError:        # SuperLU: "Factor is exactly singular"
            return None
        return step if np.all(np.isfinite(step)) else None
    K = np.zeros((n + nA + nB, n + nA + nB))
    K[:n, :n] = H
    K[:n, n:n + nA] = JA.T
    K[n:n + nA, :n] = JA
    K[:n, n + nA:][B, np.arange(nB)] = 1.0
    K[n + nA:, :n][np.arange(nB), B] = 1.0
    if not np.all(np.isfinite(K)):
        return None
    K[np.arange(n), np.arange(n)] += 1e-10
    K[np.arange(n, K.shape[0]), np.arange(n, K.shape[0])] -= 1e-10
    try:
        return np.linalg.solve(K, -res)
    except np.linalg.LinAlgError:
        return None


def _newton(program, x, lamA, lamB, A, bA, B, bB, p_dm, tol, max_iter, stall=False):
    """Newton's method on the KKT conditions with the constraints ``A`` held at ``bA`` and the
    variables ``B`` at ``bB``: ``(x, lamA, lamB, g(x))``, or ``None`` when it does not
    converge (with ``stall``, also as soon as the residual's largest entry has not fallen by
    a tenth in two iterations running: no longer Newton's convergence, and each iteration
    costs)."""
    n, m, nA = x.size, program.lbg.size, A.size
    last, rises, layout = np.inf, 0, None
    # a program that gives its Hessian apart (SparseKKT) is not asked it where the residual
    # ends the loop: the converged or stalled iteration
    apart = hasattr(program, "kkt_hessian")
    for _ in range(max_iter):
        lam = np.zeros(m)
        lam[A] = lamA
        if apart:
            grad, gv, JA = program.kkt_residual(x, lam, p_dm, A)
        else:
            grad, gv, JA, H = program.kkt_system(x, lam, p_dm, A)
        r1 = grad.copy()
        r1[B] += lamB
        res = np.concatenate([r1, gv[A] - bA, x[B] - bB])
        size = np.max(np.abs(res))
        if size < tol:
            return x, lamA, lamB, gv
        rises = rises + 1 if size >= 0.9 * last else 0
        if stall and rises >= 2:
            return None
        last = size
        if apart:
            H = program.kkt_hessian(x, lam, p_dm)
        if sp.issparse(H) and layout is None:     # one structure on this active set
            layout = _SparseLayout(H.tocoo(), sp.coo_matrix(JA), B)
        step = _kkt_step(H, JA, B, res, layout)
        if step is None:
            return None
        done = np.max(np.abs(step)) < 1e-10
        step *= _fraction_to_bounds(program, x, step[:n], B)
        x = x + step[:n]
        lamA = lamA + step[n:n + nA]
        lamB = lamB + step[n + nA:]
        if done:
            # converged quadratically: the residual after this step is of order step^2
            return x, lamA, lamB, program.constraints(x, p_dm)
    return None


def active_set_newton(program, x0, lam_x0, lam_g0, p, *, g0=None, tol=1e-7, max_iter=12,
                      rounds=3, stall=False):
    """Re-solve the KKT conditions of ``program`` from the active set of a previous solve.

    Newton's method runs on the active set; when its point violates a constraint left out,
    that constraint joins the set, and an active inequality whose multiplier has the wrong
    sign leaves it; then Newton runs again from that point (up to ``rounds`` active sets).
    Returns ``(x, lam_x, lam_g, g)`` (``g``: the constraint values) when it ends at a point
    that satisfies every constraint with multipliers of the right signs (so it is the same
    optimum IPOPT would find), else ``None``.

    Parameters
    ----------
    program : ExcursionProgram
        Gives the bounds (``lbw, ubw, lbg, ubg``), :meth:`~ExcursionProgram.kkt_system` and
        :meth:`~ExcursionProgram.constraints`; or, instead of ``kkt_system``,
        ``kkt_residual(x, lam, p, A)`` and ``kkt_hessian(x, lam, p)`` (its parts, the Hessian
        asked only where a step is taken: :class:`planner.nlp.plane_newton.PlaneKKT`).
    x0, lam_x0, lam_g0 : arrays
        The previous solution and its multipliers (IPOPT's: positive at upper bounds).
    p : array
        The parameters of this solve.
    g0 : array, optional
        The constraint values at ``x0`` in the previous solve: a constraint starts active
        only where it also lay on its bound (an interior-point solution leaves multipliers of
        order ``mu / slack`` on constraints it does not touch).
    rounds : int
        Active sets tried (1: only the previous solve's).
    stall : bool
        Give up an active set as soon as Newton's residual has not fallen in two iterations
        running (:func:`_newton`), rather than after ``max_iter``.

    Examples
    --------
    >>> from planner.nlp import ExcursionProgram, NlpOptions
    >>> prog = ExcursionProgram("paper-simulation", "XS", NlpOptions())
    >>> sol = prog.solve(3.0, 1e-3, 0.01, 0.04, vmax=5.54, amax=37.6)
    >>> ws = sol.warm_start
    >>> p = prog.parameters(3.0, 1e-3, 0.011, 0.04, 5.54, 37.6)
    >>> x, lam_x, lam_g, g = active_set_newton(prog, ws.x, ws.lam_x, ws.lam_g, p, g0=ws.g)
    >>> bool(abs(x[0] - ws.x[0]) < 0.1)
    True
    """
    lbg, ubg, lbw, ubw = program.lbg, program.ubg, program.lbw, program.ubw
    eq, fixed = lbg == ubg, lbw == ubw
    # the active sets as masks, and the active side (IPOPT: positive multipliers at upper)
    up_g, up_x = eq | (lam_g0 > 0), fixed | (lam_x0 > 0)
    act_g = eq | ((np.abs(lam_g0) > _ACT_TOL) & (True if g0 is None else _on(g0, up_g, lbg, ubg)))
    act_x = fixed | ((np.abs(lam_x0) > _ACT_TOL) & _on(x0, up_x, lbw, ubw))
    x, lam_g, lam_x = x0.copy(), lam_g0.copy(), lam_x0.copy()
    p_dm = program.newton_parameters(p)   # converted once: they do not change in the loop
    for _ in range(rounds):
        A, B = np.flatnonzero(act_g), np.flatnonzero(act_x)
        bA = np.where(up_g[A], ubg[A], lbg[A])
        bB = np.where(up_x[B], ubw[B], lbw[B])
        if not (np.all(np.isfinite(bA)) and np.all(np.isfinite(bB))):
            return None
        out = _newton(program, x, lam_g[A], lam_x[B], A, bA, B, bB, p_dm, tol, max_iter,
                      stall)
        if out is None:
            return None
        x, lamA, lamB, gv = out
        lam_g, lam_x = np.zeros(lbg.size), np.zeros(lbw.size)
        lam_g[A], lam_x[B] = lamA, lamB
        # constraints left out that the point violates join, on the side they cross
        over_g, under_g = gv > ubg + _SLACK, gv < lbg - _SLACK
        over_x, under_x = x > ubw + _SLACK, x < lbw - _SLACK
        # active inequalities whose multipliers have the wrong sign leave
        wrong_g = act_g & ~eq & np.where(up_g, lam_g < -_ACT_TOL, lam_g > _ACT_TOL)
        wrong_x = act_x & ~fixed & np.where(up_x, lam_x < -_ACT_TOL, lam_x > _ACT_TOL)
        join_g, join_x = (over_g | under_g) & ~act_g, (over_x | under_x) & ~act_x
        if not (np.any(join_g) or np.any(join_x) or np.any(wrong_g) or np.any(wrong_x)):
            if np.any(over_g | under_g) or np.any(over_x | under_x):
                return None    # an active constraint held at its bound and still violated
            return x, lam_x, lam_g, gv
        act_g = (act_g & ~wrong_g) | join_g
        act_x = (act_x & ~wrong_x) | join_x
        up_g = np.where(join_g, over_g, up_g)
        up_x = np.where(join_x, over_x, up_x)
        lam_g[wrong_g] = 0.0
        lam_x[wrong_x] = 0.0
    return None


class SparseKKT:
    """A program's KKT system from its IPOPT solver's own derivative functions, sparse, for
    :func:`active_set_newton` on programs too large for a dense one (the ``"optimal"``
    family's: hundreds of variables and rows, a few percent of the Jacobian and Hessian
    nonzero).

    CasADi's ``nlpsol`` builds, for IPOPT, the objective's gradient (``nlp_grad_f``), the
    constraints and their Jacobian (``nlp_jac_g``) and the upper triangle of the Hessian of
    the Lagrangian ``f + lam' G`` (``nlp_hess_l``); these are the fast path's too: nothing is
    built again, and Newton's method and IPOPT differentiate the same expressions.
    :meth:`system` gives what a program's ``kkt_system`` does, the matrices as
    :class:`scipy.sparse.coo_matrix` (the Hessian whole, symmetric).

    Examples
    --------
    >>> import casadi as ca
    >>> w, p = ca.SX.sym("w", 2), ca.SX.sym("p")
    >>> nlp = {"x": w, "p": p, "f": ca.sumsqr(w), "g": w[0] + w[1] - p}
    >>> kkt = SparseKKT(ca.nlpsol("s", "ipopt", nlp, {"ipopt.print_level": 0,
    ...                                               "print_time": False}))
    >>> grad, g, JA, H = kkt.system(np.array([1.0, 2.0]), np.array([-2.0]), [3.0], [0])
    >>> grad.tolist(), g.tolist(), JA.toarray().tolist(), H.toarray().tolist()
    ([0.0, 2.0], [0.0], [[1.0, 1.0]], [[2.0, 0.0], [0.0, 2.0]])
    """

    def __init__(self, solver):
        grad = solver.get_function("nlp_grad_f")    # (x, p) -> f, df/dx
        jac = solver.get_function("nlp_jac_g")      # (x, p) -> g, dg/dx
        hess = solver.get_function("nlp_hess_l")    # (x, p, lam_f, lam_g) -> triu(d2L/dx2)
        self.n, self.m = jac.sparsity_out(1).size2(), jac.sparsity_out(1).size1()
        self._grad = BufferedFunction(grad, sparse_out=True)
        self._jac = BufferedFunction(jac, sparse_out=True)
        self._hess = BufferedFunction(hess, sparse_out=True)
        self._J = tuple(np.array(v, int) for v in jac.sparsity_out(1).get_triplet())
        r, c = (np.array(v, int) for v in hess.sparsity_out(0).get_triplet())
        off = r != c        # the lower triangle mirrored
        self._H = (np.concatenate([r, c[off]]), np.concatenate([c, r[off]]), off)

    def system(self, x, lam, p, A):
        """``(gradient of the Lagrangian, constraints, Jacobian rows A, Hessian of the
        Lagrangian)`` at ``x`` with the multipliers ``lam``: :meth:`residual`, then
        :meth:`hessian`."""
        return (*self.residual(x, lam, p, A), self.hessian(x, lam, p))

    def residual(self, x, lam, p, A):
        """``(gradient of the Lagrangian, constraints, Jacobian rows A)`` at ``x`` with the
        multipliers ``lam``: what Newton's residual and step ask but the Hessian."""
        g, J = self._jac(x, p)
        # the gradient of the Lagrangian: the objective's, plus J' lam
        grad = self._grad(x, p)[1] + np.bincount(self._J[1], J * lam[self._J[0]],
                                                 minlength=self.n)
        A = np.asarray(A, int)
        where = np.full(self.m, -1)
        where[A] = np.arange(A.size)
        row = where[self._J[0]]
        keep = row >= 0
        JA = sp.coo_matrix((J[keep], (row[keep], self._J[1][keep])), shape=(A.size, self.n))
        return grad, g, JA

    def hessian(self, x, lam, p):
        """The Hessian of the Lagrangian ``f + lam' G`` at ``x``, whole and symmetric."""
        (h,) = self._hess(x, p, 1.0, lam)
        r, c, off = self._H
        return sp.coo_matrix((np.concatenate([h, h[off]]), (r, c)), shape=(self.n, self.n))

    def constraints(self, x, p) -> np.ndarray:
        """The constraint values at ``x``."""
        return self._jac(x, p)[0]
