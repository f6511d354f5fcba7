"""Starts of the ``"optimal"`` family's program (:mod:`planner.nlp.plane`): the quintic guess of
a transition, a point at a depth, and a start's knots made continuous.

**Continuity.**
A transition of the program (:meth:`planner.nlp.plane.PlaneProgram._block`) is ``N`` pieces of
duration ``h`` and constant jerk from its start state ``z_0 = (p_0, v_0, a_0)``; the knots
``z_k`` are variables and its rows ask, per piece (the jerk ``(a_k - a_{k-1}) / h``),

    v_k = v_{k-1} + h (a_{k-1} + a_k) / 2,
    p_k = p_{k-1} + h v_{k-1} + h^2 (a_{k-1} / 3 + a_k / 6).

Given the knots' accelerations, these determine the positions and velocities uniquely: that is
the repair of a transition whose end is free. Where the end is fixed (``z_N`` the path's state
at the exit's end, the rest point at the brake's end), ``(p_N, v_N)`` is affine in the inner
accelerations ``a_1 .. a_{N-1}`` per axis; the least change of them (minimum norm) that meets
the end is added first. A shifted or spliced start (:meth:`~planner.nlp.plane.PlaneProgram.
shifted`) breaks these rows where its phases were moved by different rigid motions or start
from a measured state that is not the old one: repaired, the warm solve starts on them.
"""

from __future__ import annotations

import numpy as np

from ..kinematics import curve_state, quintic_coefficients
from .plane_models import seen_signed_distance

__all__ = ["integrate", "continuous", "quintic_guess", "at_depth"]


def integrate(z0, accels, h):
    """Positions and velocities ``(N, 2)`` each at the knots ``1..N`` of pieces of constant
    jerk from ``z0 = (p, v, a)`` (6,) through the knot accelerations ``accels`` (``(N, 2)``).

    Examples
    --------
    >>> p, v = integrate(np.array([0, 0, 1.0, 0, 0, 0]), np.zeros((2, 2)), 0.5)
    >>> p[:, 0].tolist(), v[:, 0].tolist()
    ([0.5, 1.0], [1.0, 1.0])
    """
    z0 = np.asarray(z0, float)
    p, v, a = z0[0:2].copy(), z0[2:4].copy(), z0[4:6].copy()
    P, V = [], []
    for a1 in np.asarray(accels, float):
        p = p + h * v + h * h * (a / 3.0 + a1 / 6.0)
        v = v + 0.5 * h * (a + a1)
        a = a1
        P.append(p)
        V.append(v)
    return np.array(P).reshape(-1, 2), np.array(V).reshape(-1, 2)


def continuous(z0, accels, h, end=None):
    """The knots ``(N, 6)`` of a transition made continuous from ``z0``: with ``end = None``
    the accelerations ``accels`` (``(N, 2)``) kept and the positions and velocities integrated;
    with ``end`` (the fixed final state, (6,)) the inner accelerations ``accels[:N-1]`` moved
    the least that lands on ``end`` (the last row is ``end``).

    Examples
    --------
    >>> Z = continuous(np.zeros(6), np.zeros((4, 2)), 0.25, end=np.array([1.0, 0, 0, 0, 0, 0]))
    >>> np.allclose(Z[-1], [1, 0, 0, 0, 0, 0]), bool(np.all(Z[:-1, 0] < 1))
    (True, True)
    """
    z0 = np.asarray(z0, float)
    acc = np.array(accels, float).reshape(-1, 2)
    if end is not None:
        end = np.asarray(end, float)
        acc[-1] = end[4:6]
        n = acc.shape[0] - 1
        if n > 0:
            # (p_N, v_N) per axis is affine in the inner accelerations: its matrix by columns
            base_p, base_v = (x[-1] for x in integrate(z0, acc, h))
            M = np.zeros((2, n))
            for i in range(n):
                e = acc.copy()
                e[i] += 1.0
                pe, ve = (x[-1] for x in integrate(z0, e, h))
                M[:, i] = [pe[0] - base_p[0], ve[0] - base_v[0]]
            step = np.linalg.pinv(M)
            for axis in range(2):
                miss = np.array([end[axis] - base_p[axis], end[2 + axis] - base_v[axis]])
                acc[:n, axis] += step @ miss
    P, V = integrate(z0, acc, h)
    Z = np.column_stack([P, V, acc])
    if end is not None:
        Z[-1] = end
    return Z


def quintic_guess(z0, z1, T, n):
    """Knot states ``(n + 1, 6)`` and jerks ``(n, 2)`` of the quintic from the state ``z0`` to
    ``z1`` (position, velocity, acceleration) over ``T``: the initial guess of a transition.

    Examples
    --------
    >>> Z, U = quintic_guess(np.zeros(6), np.array([1.0, 0, 0, 0, 0, 0]), 1.0, 4)
    >>> (Z[-1].round(12) + 0.0).tolist(), float(Z[2, 0].round(12))
    ([1.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0.5)
    """
    c = quintic_coefficients(z0, z1, T)
    tau = np.linspace(0.0, T, n + 1)[:, None]
    pos, vel, acc = curve_state(list(c), tau)
    mid = (tau[:-1] + tau[1:]) / 2
    jerk = 6 * c[3] + 24 * c[4] * mid + 60 * c[5] * mid ** 2
    return np.hstack([pos, vel, acc]), jerk


def at_depth(geo, p, depth, t, m):
    """``p`` or, where it is shallower than ``depth`` inside member ``m`` at ``t`` (as the
    program sees it: :func:`~planner.nlp.plane_models.seen_signed_distance`), the first point
    that deep on the segment to the member's deepest point (bisection: the depth is concave
    along it); at most the member's own depth."""
    p = np.asarray(p, float)

    def d(x):
        return -float(seen_signed_distance(geo, x, t, m))

    if d(p) >= depth:
        return p
    member = geo.members[m]
    c = np.asarray(getattr(member, "region", member).deepest_point, float)
    if geo.moving:
        c = np.asarray(member.to_world(c, t), float).ravel()
    if d(c) <= depth:
        return c
    lo, hi = 0.0, 1.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if d(p + mid * (c - p)) >= depth else (mid, hi)
    return p + hi * (c - p)
