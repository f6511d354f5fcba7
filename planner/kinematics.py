"""The reference's kinematics, defined once: blends between anchors, for floats, numpy and CasADi.

Every piece of the switching trajectory is a *blend* (paper eq. 25-26): over ``[t0, t0 + T]``
the reference moves from an anchor ``A(t)`` to an anchor ``B(t)`` with a weight ``sigma(r)``,
``r = (t - t0)/T``. An anchor is the desired path ``g(t)`` or the point at a depth ``d`` inside
``F`` along the inward normal ``n(t)`` at ``x_b(t)``, the boundary point closest to ``g(t)``.
Written in that frame, an anchor is ``x_b + d n + w (g - x_b)`` with ``(w, d) = (1, 0)`` for
the path and ``(0, depth)`` for a depth point, and so is every point of a blend:

    ``xbar(t) = x_b + d(t) n + w(t) (g - x_b)``,  ``w = wA + sigma (wB - wA)``,
    ``d = dA + sigma (dB - dA)``.

This is the single definition (:func:`blend_state`); velocity and acceleration follow by the
product and chain rules, exactly. The functions use arithmetic only, so one definition
evaluates Python floats (the closed loop, run by run), numpy arrays (the reference's
sampling, the certificate, the metrics, the closed loop's batches) and CasADi expressions (the
NLP). When the path is a circle about a disk's centre, ``x_b = c + R u``, ``n = -u`` and
``g = c + R_p u`` on one ray ``u(t)`` turning at the path's rate, so the blend is the radius
profile ``rho = R - d + w (R_p - R)`` on that ray (:func:`radial_blend`, :func:`radial_norms`):
the same definition in polar coordinates, which the NLP uses for its much smaller expressions.

A *curve* is the other kind of piece: a polynomial in the plane, ``xbar(t0 + tau) =
sum_k c_k tau^k`` (:func:`curve_state`), the transitions that the ``"optimal"`` program family
optimises directly as trajectories (:func:`jerk_piece`: a piece of constant jerk from a
position, velocity and acceleration). Like the blends, it is arithmetic only: floats, numpy and
CasADi alike.
"""

from __future__ import annotations

import numpy as np

__all__ = ["smootherstep", "quintic_coefficients", "hermite_basis", "sigma", "sigma_value",
           "hermite", "blend_state", "blend_position", "radial_blend", "radial_norms",
           "radial_state", "PATH_ANCHOR", "depth_anchor", "curve_state", "curve_position",
           "jerk_piece"]

PATH_ANCHOR = (1.0, 0.0)
"""The path ``g(t)`` as an anchor ``(w, d)``."""


def depth_anchor(depth):
    """The point ``depth`` inside ``F`` along the inward normal, as an anchor ``(w, d)``."""
    return (0.0, depth)


def _smootherstep_value(r):
    return ((r * 6.0 - 15.0) * r + 10.0) * (r * r * r)


def _h0_value(r, r3):
    return ((r * -3.0 + 8.0) * r - 6.0) * r3 + r


def _h1_value(r, r3):
    return ((r * -3.0 + 7.0) * r - 4.0) * r3


def smootherstep(r):
    """``S(r) = 6 r^5 - 15 r^4 + 10 r^3`` and its first two derivatives in ``r``.

    The value is evaluated as ``((6 r - 15) r + 10) r^3`` (the closed loop's order).

    Examples
    --------
    >>> [float(v) for v in smootherstep(0.5)]
    [0.5, 1.875, 0.0]
    """
    s = _smootherstep_value(r)
    ds = 30.0 * r * r * (1.0 - r) * (1.0 - r)
    dds = 60.0 * r * (1.0 - r) * (1.0 - 2.0 * r)
    return s, ds, dds


def hermite_basis(r):
    """The quintic Hermite terms ``h0 = r - 6r^3 + 8r^4 - 3r^5`` and ``h1 = -4r^3 + 7r^4 - 3r^5``
    with their derivatives: ``h0'(0) = 1``, ``h1'(1) = 1``, every other end value, slope and
    second derivative zero.

    Examples
    --------
    >>> (h0, dh0, _), (h1, dh1, _) = hermite_basis(1.0)
    >>> float(h0), float(dh0), float(h1), float(dh1)
    (0.0, 0.0, 0.0, 1.0)
    """
    r2 = r * r
    r3 = r2 * r
    h0 = _h0_value(r, r3)
    dh0 = 1.0 - 18.0 * r2 + 32.0 * r3 - 15.0 * r3 * r
    ddh0 = -36.0 * r + 96.0 * r2 - 60.0 * r3
    h1 = _h1_value(r, r3)
    dh1 = -12.0 * r2 + 28.0 * r3 - 15.0 * r3 * r
    ddh1 = -24.0 * r + 84.0 * r2 - 60.0 * r3
    return (h0, dh0, ddh0), (h1, dh1, ddh1)


def _is_zero(x) -> bool:
    return isinstance(x, (int, float)) and x == 0


def sigma_value(r, s0=0.0, s1=0.0):
    """The blend weight ``sigma(r) = S(r) + s0 h0(r) + s1 h1(r)`` alone (the closed loop needs
    no derivative: its feedforward is the reference's increment over a step)."""
    s = _smootherstep_value(r)
    if _is_zero(s0) and _is_zero(s1):
        return s
    r3 = r * r * r
    return s + _h0_value(r, r3) * s0 + _h1_value(r, r3) * s1


def sigma(r, s0=0.0, s1=0.0):
    """The blend weight and its derivatives in ``r``: smootherstep plus end slopes.

    ``sigma(0) = 0``, ``sigma(1) = 1``, ``sigma'(0) = s0``, ``sigma'(1) = s1``,
    ``sigma''(0) = sigma''(1) = 0``; with ``s0 = s1 = 0`` the paper's smootherstep.

    Examples
    --------
    >>> [round(float(v), 6) for v in sigma(1.0, 0.5, 2.0)]
    [1.0, 2.0, 0.0]
    """
    s, ds, dds = smootherstep(r)
    if _is_zero(s0) and _is_zero(s1):
        return s, ds, dds
    (h0, dh0, ddh0), (h1, dh1, ddh1) = hermite_basis(r)
    return s + h0 * s0 + h1 * s1, ds + s0 * dh0 + s1 * dh1, dds + s0 * ddh0 + s1 * ddh1


def hermite(r, T, a, b, v0=0.0, v1=0.0):
    """The quintic from ``a`` to ``b`` over ``T`` with end rates ``v0``, ``v1`` (per second) and
    zero end second derivatives: value and first two time derivatives at fraction ``r``.

    The same curve as a blend of fixed anchors with slopes ``s_i = v_i T / (b - a)``, written
    without the division, so that it stays smooth where ``b - a`` vanishes.

    Examples
    --------
    >>> [round(float(v), 6) for v in hermite(1.0, 2.0, 0.0, 1.0, 0.0, 3.0)]
    [1.0, 3.0, 0.0]
    """
    S, dS, ddS = smootherstep(r)
    (h0, dh0, ddh0), (h1, dh1, ddh1) = hermite_basis(r)
    dr = b - a
    x = a + S * dr + T * (v0 * h0 + v1 * h1)
    xd = dS * dr / T + v0 * dh0 + v1 * dh1
    xdd = ddS * dr / (T * T) + (v0 * ddh0 + v1 * ddh1) / T
    return x, xd, xdd


def blend_position(s, frame_point, normal, path_point, wA, dA, dW, dD):
    """Position of a blend from its weight ``s = sigma(r)``: ``x_b + d n + w (g - x_b)`` with
    ``w = s dW + wA``, ``d = s dD + dA`` (``dW = wB - wA``, ``dD = dB - dA``).

    Evaluated as ``d n + x_b + w (g - x_b)``, in that order, for every caller.
    """
    w = s * dW + wA
    d = s * dD + dA
    return d * normal + frame_point + w * (path_point - frame_point)


def blend_state(sig, T, frame, path, A, B):
    """Position, velocity and acceleration of a blend (the single definition).

    Parameters
    ----------
    sig : (sigma, sigma', sigma'')
        The weight and its derivatives in ``r`` (:func:`sigma`; zeros for the derivatives
        outside the blend, where it holds an anchor).
    T : duration of the blend (s).
    frame : (x_b, x_b', x_b'', n, n', n'')
        The closest boundary point and the inward unit normal with their time derivatives.
    path : (g, g', g'')
    A, B : (w, d)
        The anchors (:data:`PATH_ANCHOR`, :func:`depth_anchor`).

    Examples
    --------
    >>> import numpy as np
    >>> frame = (np.array([1.0, 0.0]), np.zeros(2), np.zeros(2), np.array([-1.0, 0.0]),
    ...          np.zeros(2), np.zeros(2))
    >>> path = (np.array([2.0, 0.0]), np.zeros(2), np.zeros(2))
    >>> pos, vel, acc = blend_state(sigma(0.5), 1.0, frame, path, depth_anchor(0.5), PATH_ANCHOR)
    >>> pos.tolist(), vel.tolist()
    ([1.25, 0.0], [2.8125, 0.0])
    """
    s, ds, dds = sig
    xb, xbd, xbdd, n, nd, ndd = frame
    g, gd, gdd = path
    (wA, dA), (wB, dB) = A, B
    dW, dD = wB - wA, dB - dA
    w = s * dW + wA
    d = s * dD + dA
    wd, dd = ds * dW / T, ds * dD / T
    wdd, ddd = dds * dW / (T * T), dds * dD / (T * T)
    gap, gapd, gapdd = g - xb, gd - xbd, gdd - xbdd
    pos = d * n + xb + w * gap
    vel = xbd + dd * n + d * nd + wd * gap + w * gapd
    acc = xbdd + ddd * n + 2.0 * dd * nd + d * ndd + wdd * gap + 2.0 * wd * gapd + w * gapdd
    return pos, vel, acc


def radial_blend(r, T, ra, rb, s0=0.0, s1=0.0):
    """The blend on a turning ray: the radius ``rho = ra + sigma (rb - ra)`` and its two time
    derivatives (:func:`blend_state` in polar coordinates, ``rho = R - d + w (R_p - R)``)."""
    s, ds, dds = sigma(r, s0, s1)
    dr = rb - ra
    return ra + s * dr, ds * dr / T, dds * dr / (T * T)


def radial_state(center, rho, rho_d, rho_dd, angle, w):
    """Position, velocity and acceleration of ``c + rho u(t)``, ``u = (cos angle, sin angle)``
    turning at rate ``w`` (numpy arrays ``(N,)``; results ``(N, 2)``): ``rho' u + rho w u_perp``
    and ``(rho'' - rho w^2) u + 2 rho' w u_perp``, whose norms :func:`radial_norms` gives.

    Examples
    --------
    >>> import numpy as np
    >>> pos, vel, acc = radial_state((0.0, 0.0), np.array([2.0]), np.array([0.0]),
    ...                              np.array([0.0]), np.array([0.0]), 0.5)
    >>> pos.tolist(), vel.tolist(), acc.tolist()
    ([[2.0, 0.0]], [[0.0, 1.0]], [[-0.5, 0.0]])
    """
    import numpy as np

    c, s = np.cos(angle), np.sin(angle)
    u, up = np.stack([c, s], axis=-1), np.stack([-s, c], axis=-1)
    col = lambda a: a[:, None]  # noqa: E731
    pos = np.asarray(center, float) + col(rho) * u
    vel = col(rho_d) * u + col(rho * w) * up
    acc = col(rho_dd - rho * w * w) * u + col(2.0 * rho_d * w) * up
    return pos, vel, acc


def radial_norms(rho, rho_d, rho_dd, w):
    """Squared speed and acceleration of ``c + rho u(t)``, ``u`` turning at rate ``w``:
    ``|v|^2 = rho'^2 + (rho w)^2`` and ``|a|^2 = (rho'' - rho w^2)^2 + (2 rho' w)^2``."""
    return (rho_d * rho_d + (rho * w) ** 2,
            (rho_dd - rho * w * w) ** 2 + (2.0 * rho_d * w) ** 2)


def curve_state(coeffs, tau):
    """Position, velocity and acceleration of the polynomial ``sum_k c_k tau^k`` at ``tau``.

    Horner's scheme for the value and its first two derivatives, arithmetic only: ``coeffs``
    are the coefficients ``c_0, c_1, ...`` (floats, arrays broadcastable with ``tau``, or
    CasADi expressions), lowest degree first.

    Examples
    --------
    >>> [float(v) for v in curve_state((1.0, 2.0, 3.0, 4.0), 2.0)]
    [49.0, 62.0, 54.0]
    """
    pos, vel, acc = coeffs[-1], 0.0 * coeffs[-1], 0.0 * coeffs[-1]
    for c in reversed(coeffs[:-1]):
        acc = acc * tau + vel
        vel = vel * tau + pos
        pos = pos * tau + c
    return pos, vel, 2.0 * acc


def curve_position(coeffs, tau):
    """The position alone of :func:`curve_state` (the closed loop's feedforward needs no
    derivative).

    Examples
    --------
    >>> float(curve_position((1.0, 2.0, 3.0, 4.0), 2.0))
    49.0
    """
    pos = coeffs[-1]
    for c in reversed(coeffs[:-1]):
        pos = pos * tau + c
    return pos


def quintic_coefficients(z0, z1, T):
    """The quintic from the state ``z0`` to ``z1`` (position, velocity, acceleration, each
    ``(2,)``: ``z = (px, py, vx, vy, ax, ay)``) over ``T``: its coefficients ``c_0 .. c_5``
    (``(6, 2)``, lowest degree first, as :func:`curve_state` takes them).

    ``c_0 = p0``, ``c_1 = v0``, ``c_2 = a0 / 2``; ``c_3, c_4, c_5`` solve the three end
    conditions.

    Examples
    --------
    >>> c = quintic_coefficients([0, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0], 1.0)
    >>> (c[:, 0].round(12) + 0.0).tolist()     # the smootherstep 10 t^3 - 15 t^4 + 6 t^5
    [0.0, 0.0, 0.0, 10.0, -15.0, 6.0]
    """
    z0, z1 = np.asarray(z0, float), np.asarray(z1, float)
    p0, v0, a0 = z0[:2], z0[2:4], z0[4:]
    p1, v1, a1 = z1[:2], z1[2:4], z1[4:]
    M = np.array([[T ** 3, T ** 4, T ** 5], [3 * T ** 2, 4 * T ** 3, 5 * T ** 4],
                  [6 * T, 12 * T ** 2, 20 * T ** 3]])
    rhs = np.stack([p1 - p0 - v0 * T - 0.5 * a0 * T * T, v1 - v0 - a0 * T, a1 - a0])
    return np.vstack([p0, v0, 0.5 * a0, np.linalg.solve(M, rhs)])


def jerk_piece(p, v, a, j, h):
    """A piece of constant jerk ``j`` from position ``p``, velocity ``v`` and acceleration
    ``a`` over ``h`` seconds: its coefficients ``(p, v, a/2, j/6)`` and its end state.

    Examples
    --------
    >>> coeffs, end = jerk_piece(0.0, 1.0, 0.0, 6.0, 1.0)
    >>> [float(c) for c in coeffs], [float(e) for e in end]
    ([0.0, 1.0, 0.0, 1.0], [2.0, 4.0, 6.0])
    """
    coeffs = (p, v, 0.5 * a, j / 6.0)
    return coeffs, curve_state(coeffs, h)
