"""The checks of a convex polygon's vertices (simple, convex, turning at every vertex), its
corners' tangent lengths, the largest corner radius its edges hold, and the Chebyshev centre
of its half-planes."""

from __future__ import annotations

import itertools

import numpy as np

from .checks import dot

__all__ = ["check_polygon", "corner_tangents", "max_corner_radius", "chebyshev_centre"]


def _segments_meet(p1, p2, q1, q2, tol, eps):
    """True when the closed segments ``p1 p2`` and ``q1 q2`` share a point."""
    def cross(o, p, q):
        return (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0])

    def within(a, b, c):
        return bool(np.all((c >= np.minimum(a, b) - eps) & (c <= np.maximum(a, b) + eps)))

    d1, d2 = cross(q1, q2, p1), cross(q1, q2, p2)
    d3, d4 = cross(p1, p2, q1), cross(p1, p2, q2)
    if (((d1 > tol and d2 < -tol) or (d1 < -tol and d2 > tol))
            and ((d3 > tol and d4 < -tol) or (d3 < -tol and d4 > tol))):
        return True
    return ((abs(d1) <= tol and within(q1, q2, p1)) or (abs(d2) <= tol and within(q1, q2, p2))
            or (abs(d3) <= tol and within(p1, p2, q1)) or (abs(d4) <= tol and within(p1, p2, q2)))


def check_polygon(V, name="vertices"):
    """Validate a simple convex polygon; returns its vertices counter-clockwise."""
    k = len(V)
    scale = max(1.0, float(np.max(np.abs(V))))
    E = np.roll(V, -1, axis=0) - V
    L = np.sqrt(dot(E, E))
    for i in range(k):
        if L[i] <= 1e-12 * scale:
            raise ValueError(f"{name}: vertices {i} and {(i + 1) % k} coincide")
    if np.linalg.svd(V - V.mean(axis=0), compute_uv=False)[-1] <= 1e-12 * scale:
        raise ValueError(f"{name}: the polygon has zero area (its vertices are collinear)")
    tol = 1e-12 * scale * scale
    for i in range(k):
        for j in range(i + 2, k):
            if i == 0 and j == k - 1:
                continue
            if _segments_meet(V[i], V[(i + 1) % k], V[j], V[(j + 1) % k], tol, 1e-12 * scale):
                raise ValueError(f"{name}: the polygon is self-intersecting "
                                 f"(edges {i} and {j} cross)")
    area = 0.5 * float(np.sum(V[:, 0] * np.roll(V[:, 1], -1) - np.roll(V[:, 0], -1) * V[:, 1]))
    T = E / L[:, None]
    Tp = np.roll(T, 1, axis=0)
    turn = Tp[:, 0] * T[:, 1] - Tp[:, 1] * T[:, 0]
    orient = 1.0 if area > 0 else -1.0
    for i in range(k):
        if abs(turn[i]) <= 1e-12:
            raise ValueError(f"{name}: no turn at vertex {i} (it is collinear with its neighbours)")
    for i in range(k):
        if turn[i] * orient < 0:
            raise ValueError(f"{name}: the polygon is not convex (turn at vertex {i})")
    return V if area > 0 else V[::-1].copy()


def corner_tangents(V):
    """``tan(phi_i / 2)`` per vertex, ``phi_i`` the turn between edges ``i - 1`` and ``i``
    (``V`` counter-clockwise): an arc of radius ``r`` at vertex ``i`` touches both edges
    ``r tan(phi_i / 2)`` from it, and its centre is ``r / cos(phi_i / 2)`` inside.

    Examples
    --------
    >>> corner_tangents(np.array([(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (0.0, 1.0)])).round(12)
    array([1., 1., 1., 1.])
    >>> round(float(corner_tangents(np.array([(0.0, 0.0), (1.0, 0.0), (0.5, 0.8)]))[2]), 6)
    1.6
    """
    E = np.roll(V, -1, axis=0) - V
    T = E / np.sqrt(dot(E, E))[:, None]
    Tp = np.roll(T, 1, axis=0)
    return (Tp[:, 0] * T[:, 1] - Tp[:, 1] * T[:, 0]) / (1.0 + dot(Tp, T))


def max_corner_radius(V):
    """Largest corner radius whose arcs fit on every edge (``V`` counter-clockwise)."""
    E = np.roll(V, -1, axis=0) - V
    tan_half = corner_tangents(V)
    return float(np.min(np.sqrt(dot(E, E)) / (tan_half + np.roll(tan_half, -1))))


def chebyshev_centre(A, b):
    """Exact Chebyshev centre of ``{x : A x <= b}`` (rows of ``A`` unit): ``(centre, radius)``.

    The optimum of ``max r s.t. A x + r <= b`` is a vertex of the LP: three active constraints.
    Up to 40 edges all triples are solved exactly; beyond, scipy's LP picks the candidates
    (the 8 tightest constraints at its solution), which are then solved exactly.
    """
    k = len(b)
    idx = np.arange(k)
    if k > 40:
        from scipy.optimize import linprog
        res = linprog(np.r_[0.0, 0.0, -1.0], A_ub=np.c_[A, np.ones(k)], b_ub=b,
                      bounds=[(None, None)] * 3, method="highs")
        slack = b - A @ res.x[:2] - res.x[2]
        idx = np.argsort(slack)[:8]
    tri = np.array(list(itertools.combinations(idx, 3)))
    M = np.concatenate([A[tri], np.ones(tri.shape + (1,))], axis=-1)
    ok = np.abs(np.linalg.det(M)) > 1e-12
    sol = np.linalg.solve(M[ok], b[tri[ok]][..., None])[..., 0]
    scale = max(1.0, float(np.max(np.abs(b))))
    feas = np.all(sol[:, :2] @ A.T + sol[:, 2:3] <= b + 1e-10 * scale, axis=1)
    sol = sol[feas]
    best = sol[np.argmax(sol[:, 2])]
    return best[:2].copy(), float(best[2])
