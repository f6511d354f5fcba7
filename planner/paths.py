"""Desired paths g(t) in the position plane: circle, lemniscate, constant-speed waypoint route."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import ClassVar

import casadi as ca
import numpy as np

from .checks import dot, finite, nonzero, pair, positive, set_fields

__all__ = ["CirclePath", "Lemniscate", "WaypointRoute", "PATH_KINDS", "heading_rates"]

_EPS = float(np.finfo(float).eps)


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def heading_rates(v, a, j):
    """The tangent angle's rate ``(v x a) / |v|^2`` and acceleration ``(v x j)/|v|^2 - 2 (v x
    a)(v . a)/|v|^4`` of a motion's velocity, acceleration and jerk (0 where it stands).

    Examples
    --------
    >>> [float(x) for x in heading_rates(np.array([1.0, 0.0]), np.array([0.0, 2.0]),
    ...                                  np.zeros(2))]
    [2.0, 0.0]
    """
    v2 = dot(v, v)
    ok = v2 > 0
    v2s = np.where(ok, v2, 1.0)
    rate = np.where(ok, _cross(v, a) / v2s, 0.0)
    accel = np.where(ok, _cross(v, j) / v2s - 2.0 * rate * dot(v, a) / v2s, 0.0)
    return rate, accel


class _Path:
    """Methods shared by the paths; subclasses provide ``_derivs(t)`` -> ``(p, v, a, j)``."""

    @property
    def _lap(self) -> float:
        return self.period if self.closed else self.duration

    def position(self, t):
        """Position ``g(t)``, shape ``(..., 2)`` for times of shape ``(...)``.

        Examples
        --------
        >>> CirclePath((0.0, 0.0), 2.0, 0.5).position([[0.0, math.pi]]).round(12).tolist()
        [[[2.0, 0.0], [0.0, 2.0]]]
        """
        return self._derivs(t)[0]

    def velocity(self, t):
        """Velocity ``g'(t)``, shape ``(..., 2)``."""
        return self._derivs(t)[1]

    def acceleration(self, t):
        """Acceleration ``g''(t)``, shape ``(..., 2)``."""
        return self._derivs(t)[2]

    def jerk(self, t):
        """Jerk ``g'''(t)``, shape ``(..., 2)``."""
        return self._derivs(t)[3]

    def state(self, t):
        """``(position, velocity, acceleration)`` in one evaluation, each ``(..., 2)``.

        Examples
        --------
        >>> p, v, a = CirclePath((0.0, 0.0), 2.0, 0.5).state(0.0)
        >>> [(x.round(12) + 0.0).tolist() for x in (p, v, a)]
        [[2.0, 0.0], [0.0, 1.0], [-0.5, 0.0]]
        """
        return self._derivs(t)[:3]

    def sample(self, n: int = 400) -> np.ndarray:
        """``(n, 2)`` points at equal times over one lap (closed: the last equals the first) or
        over the whole route."""
        return self.position(np.linspace(0.0, self._lap, n))

    # heading --------------------------------------------------------------------------------

    @cached_property
    def _heading_table(self):
        """Unwrapped tangent angle on a grid over one lap, fine enough that it moves < 1 rad."""
        T = self._lap
        n = 4096
        while True:
            tt = np.linspace(0.0, T, n + 1)
            v = self._derivs(tt)[1]
            unw = np.unwrap(np.arctan2(v[:, 1], v[:, 0]))
            if np.max(np.abs(np.diff(unw))) < 1.0 or n >= 2 ** 22:
                return tt, unw
            n *= 4

    def heading(self, t):
        """Tangent angle ``atan2(vy, vx)``, unwrapped to be continuous in ``t``, shape ``(...)``.

        Exact (``atan2`` of the velocity) plus the multiple of ``2 pi`` that a grid of the
        unwrapped angle over one lap selects; a closed path gains its total turning per lap.
        An open route keeps its end headings before 0 and after ``duration``.

        Examples
        --------
        >>> g = Lemniscate((0.0, 0.0), 1.0, 1.0)
        >>> round(float(g.heading(0.0)), 12), round(float(g.heading(g.period)), 12)
        (1.570796326795, 1.570796326795)
        """
        t = np.asarray(t, dtype=float)
        T = self._lap
        tt, unw = self._heading_table
        if self.closed:
            k = np.floor(t / T)
            tau = np.clip(t - k * T, 0.0, T)
        else:
            k = np.zeros_like(t)
            tau = np.clip(t, 0.0, T)
        v = self._derivs(tau)[1]
        raw = np.arctan2(v[..., 1], v[..., 0])
        ref = np.interp(tau, tt, unw)
        return raw + 2 * np.pi * np.round((ref - raw) / (2 * np.pi)) + k * (unw[-1] - unw[0])

    def _heading_derivs(self, t):
        return heading_rates(*self._derivs(t)[1:])

    def heading_rate(self, t):
        """``d heading/dt = (v x a) / |v|^2``, exact, shape ``(...)`` (0 where the path stands).

        Examples
        --------
        >>> round(float(Lemniscate((0.0, 0.0), 1.0, 1.0).heading_rate(0.0)), 12)
        3.0
        """
        return self._heading_derivs(t)[0]

    def heading_accel(self, t):
        """``d^2 heading/dt^2 = (v x j)/|v|^2 - 2 (v x a)(v . a)/|v|^4``, exact, shape ``(...)``."""
        return self._heading_derivs(t)[1]

    # peaks ----------------------------------------------------------------------------------

    def _peak(self, fn, n=4096):
        """Max of ``fn`` over one lap: dense sampling, the best local maxima refined by a bounded
        scalar search (Brent) to ~1e-12 in time, so the value to well below 1e-9 relative."""
        from scipy.optimize import minimize_scalar
        T = self._lap
        tt = np.linspace(0.0, T, n + 1)
        f = fn(tt)
        best = float(np.max(f))
        left, right = np.roll(f, 1), np.roll(f, -1)
        if not self.closed:
            left[0], right[-1] = -np.inf, -np.inf
        cand = np.flatnonzero((f >= left) & (f >= right))
        cand = cand[np.argsort(f[cand])[::-1][:8]]
        h = T / n
        for k in cand:
            lo = -h if (self.closed or k > 0) else 0.0
            hi = h if (self.closed or k < n) else 0.0
            if hi <= lo:
                continue
            res = minimize_scalar(lambda x: -float(fn(np.array(tt[k] + x))), bounds=(lo, hi),
                                  method="bounded", options={"xatol": 1e-12 * T})
            best = max(best, -float(res.fun))
        return best


# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CirclePath(_Path):
    """A circle at a constant rate: ``g(t) = c + R (cos phi, sin phi)``, ``phi = phase + rate t``.

    ``rate`` in rad/s, its sign the direction. ``peak_speed = |rate| R`` and
    ``peak_accel = rate^2 R`` are exact.

    Examples
    --------
    >>> g = CirclePath((0.0, 0.0), 2.0, math.pi / 5, 0.0)
    >>> g.peak_speed, round(g.peak_accel, 4), g.period
    (1.2566370614359172, 0.7896, 10.0)
    >>> g.position(2.5).round(12).tolist()
    [0.0, 2.0]
    """

    center: tuple[float, float]
    radius: float
    rate: float
    phase: float = 0.0

    kind: ClassVar[str] = "circle"
    closed: ClassVar[bool] = True
    duration: ClassVar[float] = math.inf

    def __post_init__(self):
        c = pair(self.center, "center")
        set_fields(self, center=(float(c[0]), float(c[1])), radius=positive(self.radius, "radius"),
             rate=nonzero(self.rate, "rate"), phase=finite(self.phase, "phase"))
        set_fields(self, _c=c)

    def angle(self, t):
        """Polar angle ``phi(t) = phase + rate t`` (continuous), shape ``(...)``."""
        if isinstance(t, (ca.SX, ca.MX, ca.DM)):
            return self.phase + self.rate * t
        return self.phase + self.rate * np.asarray(t, dtype=float)

    def state(self, t):
        """``(position, velocity, acceleration)``; also of a CasADi time (2x1 columns).

        Examples
        --------
        >>> p, v, a = CirclePath((0.0, 0.0), 2.0, 0.5).state(0.0)
        >>> [(x.round(12) + 0.0).tolist() for x in (p, v, a)]
        [[2.0, 0.0], [0.0, 1.0], [-0.5, 0.0]]
        """
        if not isinstance(t, (ca.SX, ca.MX, ca.DM)):
            return super().state(t)
        phi = self.angle(t)
        R, w = self.radius, self.rate
        u = ca.vertcat(ca.cos(phi), ca.sin(phi))
        un = ca.vertcat(-ca.sin(phi), ca.cos(phi))
        return ca.DM(list(self.center)) + R * u, R * w * un, -R * w * w * u

    def _derivs(self, t):
        phi = self.angle(t)
        R, w = self.radius, self.rate
        u = np.stack([np.cos(phi), np.sin(phi)], axis=-1)
        un = np.stack([-u[..., 1], u[..., 0]], axis=-1)
        return self._c + R * u, R * w * un, -R * w * w * u, -R * w ** 3 * un

    def heading(self, t):
        """Tangent angle ``phi(t) + sign(rate) pi/2`` (continuous), shape ``(...)``."""
        return self.angle(t) + math.copysign(math.pi / 2, self.rate)

    def heading_rate(self, t):
        """``rate``, shape ``(...)``."""
        return np.full(np.shape(t), self.rate)

    def heading_accel(self, t):
        """0, shape ``(...)``."""
        return np.zeros(np.shape(t))

    @property
    def period(self) -> float:
        """Time of one lap, ``2 pi / |rate|`` (s)."""
        return 2 * math.pi / abs(self.rate)

    @property
    def peak_speed(self) -> float:
        """``|rate| R`` (m/s), exact (the speed is constant)."""
        return abs(self.rate) * self.radius

    @property
    def peak_accel(self) -> float:
        """``rate^2 R`` (m/s^2), exact."""
        return self.rate ** 2 * self.radius


@dataclass(frozen=True)
class Lemniscate(_Path):
    """Lemniscate of Bernoulli: ``c + Rot(angle) a (cos s, sin s cos s) / (1 + sin^2 s)``.

    ``s = phase + rate t``, ``a = half_width`` (the distance from the centre to either tip).
    Derivatives are exact: Leibniz's rule on ``numerator = f * (1 + sin^2 s)`` for each
    coordinate, then the chain rule through ``s``. The speed is
    ``|rate| a / sqrt(1 + sin^2 s)``, so ``peak_speed = |rate| a`` exactly (at the tips);
    ``peak_accel`` is sampled and refined (it is ``3 a rate^2``, at the tips).

    Examples
    --------
    >>> g = Lemniscate((0.0, 0.0), 2.0, 0.5, 0.0)
    >>> g.position([0.0, math.pi]).round(12).tolist()
    [[2.0, 0.0], [0.0, 0.0]]
    >>> g.peak_speed, round(g.peak_accel, 9)
    (1.0, 1.5)
    """

    center: tuple[float, float]
    half_width: float
    rate: float
    phase: float = 0.0
    angle: float = 0.0

    kind: ClassVar[str] = "lemniscate"
    closed: ClassVar[bool] = True
    duration: ClassVar[float] = math.inf

    def __post_init__(self):
        c = pair(self.center, "center")
        th = finite(self.angle, "angle")
        set_fields(self, center=(float(c[0]), float(c[1])),
             half_width=positive(self.half_width, "half_width"),
             rate=nonzero(self.rate, "rate"), phase=finite(self.phase, "phase"), angle=th)
        set_fields(self, _c=c, _R=np.array([[math.cos(th), -math.sin(th)],
                                      [math.sin(th), math.cos(th)]]))

    def parameter(self, t):
        """The curve parameter ``s(t) = phase + rate t``, shape ``(...)``."""
        return self.phase + self.rate * np.asarray(t, dtype=float)

    def _derivs(self, t):
        s = self.parameter(t)
        S, C = np.sin(s), np.cos(s)
        S2, C2 = np.sin(2 * s), np.cos(2 * s)
        D = 1.5 - 0.5 * C2                                        # 1 + sin^2 s
        D1, D2, D3 = S2, 2 * C2, -4 * S2
        out = []
        for N, N1, N2, N3 in ((C, -S, -C, S), (0.5 * S2, C2, -2 * S2, -4 * C2)):
            f = N / D
            f1 = (N1 - f * D1) / D
            f2 = (N2 - 2 * f1 * D1 - f * D2) / D
            f3 = (N3 - 3 * f2 * D1 - 3 * f1 * D2 - f * D3) / D
            out.append((f, f1, f2, f3))
        a, w = self.half_width, self.rate
        res = []
        for k in range(4):
            loc = np.stack([out[0][k], out[1][k]], axis=-1) * (a * w ** k)
            res.append(loc @ self._R.T)
        res[0] = res[0] + self._c
        return tuple(res)

    @property
    def period(self) -> float:
        """Time of one lap, ``2 pi / |rate|`` (s)."""
        return 2 * math.pi / abs(self.rate)

    @property
    def peak_speed(self) -> float:
        """``|rate| half_width`` (m/s), exact."""
        return abs(self.rate) * self.half_width

    @cached_property
    def peak_accel(self) -> float:
        """Largest ``|g''|`` (m/s^2), from dense sampling refined to ~1e-12 relative."""
        return self._peak(lambda t: np.sqrt(dot(self.acceleration(t), self.acceleration(t))))


# ----------------------------------------------------------------------------------------------


_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)

_RECENT, _RECENT_SIZE = 2, 65536
"""A waypoint route keeps its last two evaluations of up to this many times: the reference's
sample asks the path's state and its heading, rate and acceleration at the same times, and
each evaluation inverts the arc length by Newton steps."""


@dataclass(frozen=True)
class WaypointRoute(_Path):
    """A C2 cubic spline through waypoints, followed at constant ``speed`` from the first point.

    The spline is parametrised by cumulative chord length (periodic when ``closed``,
    not-a-knot ends when open; ``scipy.interpolate.CubicSpline``) and reparametrised by arc
    length: each interval's length by Gauss-Legendre quadrature (on equal pieces, refined until
    converged to ~1e-15 relative), ``s = speed t`` inverted by safeguarded Newton steps inside
    the piece to the rounding level. Velocity is ``speed`` times the unit tangent, acceleration
    ``speed^2`` times the curvature vector, jerk ``speed^3 d^3 g/ds^3`` from the spline's
    third derivative, all exact.

    A closed route is periodic with ``period = length / speed`` (``duration = inf``); a
    repeated closing point (last equal to the first) is dropped. An open route is followed
    once, ``duration = length / speed`` (``period = inf``); before 0 and after ``duration`` it
    stays at its end points with zero velocity, acceleration and jerk. ``peak_speed`` is
    ``speed`` (exact); ``peak_accel`` is sampled and refined. ``waypoint_times`` gives when
    each waypoint is passed (arc length / speed).

    Examples
    --------
    >>> g = WaypointRoute([(0, 0), (2, 0), (2, 2), (0, 2)], speed=0.5)
    >>> float(np.linalg.norm(g.velocity(1.234))), g.closed
    (0.5, True)
    >>> bool(np.allclose(g.position(g.waypoint_times), g.points))
    True
    """

    points: tuple
    speed: float
    closed: bool = True

    kind: ClassVar[str] = "waypoints"

    def __post_init__(self):
        try:
            P = np.asarray(self.points, dtype=float)
        except (TypeError, ValueError):
            raise ValueError("points: must be a sequence of (x, y) pairs") from None
        if P.ndim != 2 or P.shape[1] != 2:
            raise ValueError("points: must be a sequence of (x, y) pairs")
        if not np.all(np.isfinite(P)):
            raise ValueError("points: must be finite numbers")
        if not isinstance(self.closed, (bool, np.bool_)):
            raise ValueError(f"closed = {self.closed!r}: must be true or false")
        closed = bool(self.closed)
        if closed and len(P) > 1 and np.array_equal(P[0], P[-1]):
            P = P[:-1]
        if len(P) < 3:
            raise ValueError(f"points: need at least 3 distinct points, got {len(P)}")
        speed = positive(self.speed, "speed")
        Q = np.concatenate([P, P[:1]]) if closed else P
        chord = np.sqrt(np.sum(np.diff(Q, axis=0) ** 2, axis=1))
        scale = max(1.0, float(np.max(np.abs(P))))
        for i in np.flatnonzero(chord <= 1e-12 * scale):
            raise ValueError(f"points: points {i} and {(i + 1) % len(P)} coincide "
                             f"(consecutive points must differ)")
        from scipy.interpolate import CubicSpline
        u = np.concatenate([[0.0], np.cumsum(chord)])
        cs = CubicSpline(u, Q, bc_type="periodic" if closed else "not-a-knot")
        c = cs.c                                                     # (4, m, 2)
        h = np.diff(u)
        set_fields(self, points=tuple((float(x), float(y)) for x, y in P), speed=speed,
             closed=closed)
        A3, B2, C1 = 3 * c[0], 2 * c[1], c[2]
        q = np.stack([np.sum(C1 * C1, -1), 2 * np.sum(B2 * C1, -1),
                      np.sum(B2 * B2, -1) + 2 * np.sum(A3 * C1, -1), 2 * np.sum(A3 * B2, -1),
                      np.sum(A3 * A3, -1)], axis=-1)                 # (m, 5)
        set_fields(self, _c=c, _h=h, _q=q)
        # the spline must not stop (a cusp would make the constant-speed motion singular)
        xs = h[:, None] * np.linspace(0.0, 1.0, 65)[None, :]
        d1 = np.sqrt(np.sum(self._poly(np.repeat(np.arange(len(h)), 65), xs.ravel(), 1) ** 2,
                            axis=-1)).reshape(xs.shape)
        if np.min(d1) < 1e-6:
            i = int(np.unravel_index(np.argmin(d1), d1.shape)[0])
            raise ValueError(f"points: the spline through them stops near point {i} (a cusp)")
        # arc length: each interval cut into K equal pieces, each by 16-point Gauss-Legendre,
        # K doubled until halving every piece changes nothing at 1e-15 of the length
        K = 8
        while True:
            xs = h[:, None] * np.linspace(0.0, 1.0, K + 1)[None, :]
            ii = np.repeat(np.arange(len(h)), K)
            x0, x1 = xs[:, :-1].ravel(), xs[:, 1:].ravel()
            xm = 0.5 * (x0 + x1)
            seg = self._gl(ii, x0, x1)
            seg2 = self._gl(ii, x0, xm) + self._gl(ii, xm, x1)
            if np.max(np.abs(seg2 - seg)) <= 1e-15 * np.sum(seg2) or K >= 1024:
                break
            K *= 2
        tab_s = np.concatenate([[0.0], np.cumsum(seg2)])
        ell = seg2.reshape(len(h), K).sum(axis=1)
        S = tab_s[::K].copy()
        speed0 = np.sqrt(np.sum(self._poly(ii, x0, 1) ** 2, axis=-1))
        speed1 = np.sqrt(np.sum(self._poly(ii, x1, 1) ** 2, axis=-1))
        set_fields(self, _tab=(ii, x0, x1, tab_s, speed0, speed1), _ell=ell, _S=S,
             length=float(S[-1]))

    def _poly(self, i, x, k):
        """``k``-th derivative (k = 0..3) of spline piece ``i`` at local abscissa ``x``."""
        c0, c1, c2, c3 = (self._c[m][i] for m in range(4))
        x = np.asarray(x)[..., None]
        if k == 0:
            return ((c0 * x + c1) * x + c2) * x + c3
        if k == 1:
            return (3 * c0 * x + 2 * c1) * x + c2
        if k == 2:
            return 6 * c0 * x + 2 * c1
        return 6 * c0 + 0 * x

    def _gl(self, i, a, b):
        """Arc length of spline piece ``i`` between local abscissae ``a`` and ``b`` (16-point
        Gauss-Legendre; arrays ``(N,)``)."""
        half = 0.5 * (b - a)
        xi = (0.5 * (a + b))[:, None] + half[:, None] * _GL_X[None, :]
        q = self._q[i]                                # |g'(x)|^2 as a quartic in x
        sq = (((q[:, 4:5] * xi + q[:, 3:4]) * xi + q[:, 2:3]) * xi + q[:, 1:2]) * xi + q[:, 0:1]
        return half * (np.sqrt(np.maximum(sq, 0.0)) @ _GL_W)

    def _invert(self, s):
        """Spline piece and local abscissa at arc length ``s`` (flat ``(N,)``, in ``[0, L]``).

        Start from the cubic Hermite interpolant of ``u(s)`` on the quadrature table (its
        slopes ``1/|g'|`` are exact), then safeguarded Newton steps on
        ``arc(x0, x) = s - s0`` within the table piece, to the rounding level.
        """
        ii, X0, X1, tab_s, m0, m1 = self._tab
        j = np.clip(np.searchsorted(tab_s, s, side="right") - 1, 0, len(ii) - 1)
        i, x0, x1 = ii[j], X0[j], X1[j]
        ds = tab_s[j + 1] - tab_s[j]
        r = np.clip(s - tab_s[j], 0.0, ds)
        tau = r / ds
        h00 = (1 + 2 * tau) * (1 - tau) ** 2
        h10 = tau * (1 - tau) ** 2
        h01 = tau * tau * (3 - 2 * tau)
        h11 = tau * tau * (tau - 1)
        x = np.clip(h00 * x0 + h10 * ds / m0[j] + h01 * x1 + h11 * ds / m1[j], x0, x1)
        lo, hi = x0.copy(), x1.copy()
        act = np.flatnonzero((r > 0) & (r < ds))
        x[r <= 0] = x0[r <= 0]
        x[r >= ds] = x1[r >= ds]
        for _ in range(40):
            if act.size == 0:
                break
            ia, xa, ra = i[act], x[act], r[act]
            f = self._gl(ia, x0[act], xa) - ra
            fp = np.sqrt(np.sum(self._poly(ia, xa, 1) ** 2, axis=-1))
            lo[act] = np.where(f < 0, xa, lo[act])
            hi[act] = np.where(f > 0, xa, hi[act])
            xn = xa - f / fp
            out = (xn < lo[act]) | (xn > hi[act])
            xn = np.where(out, 0.5 * (lo[act] + hi[act]), xn)
            done = ((np.abs(f) <= 64 * _EPS * ds[act])
                    | (np.abs(xn - xa) <= 2 * _EPS * np.maximum(np.abs(xa), x1[act])))
            x[act] = np.where(f == 0, xa, xn)
            act = act[~done]
        return i, x

    def _derivs(self, t):
        t = np.asarray(t, dtype=float)
        if t.size > _RECENT_SIZE:
            return self._derivs_at(t)
        recent = self.__dict__.get("_recent", ())
        for key, val in recent:
            if key.shape == t.shape and np.array_equal(key, t):
                break
        else:       # the reference asks the same times several times
            val = self._derivs_at(t)
            set_fields(self, _recent=((t.copy(), val),) + recent[:_RECENT - 1])
        return tuple(a.copy() for a in val)

    def __getstate__(self):
        return {k: v for k, v in self.__dict__.items() if k != "_recent"}

    def _derivs_at(self, t):
        shape = t.shape
        t = t.ravel()
        V = self.speed
        if self.closed:
            tau = np.mod(t, self.period)
            moving = np.ones(t.shape, bool)
        else:
            tau = np.clip(t, 0.0, self.duration)
            moving = (t >= 0) & (t <= self.duration)
        i, x = self._invert(np.clip(V * tau, 0.0, self.length))
        c0, c1, c2, c3 = self._c[:, i]
        x = x[:, None]
        p = ((c0 * x + c1) * x + c2) * x + c3
        r1 = (3 * c0 * x + 2 * c1) * x + c2
        r2 = 6 * c0 * x + 2 * c1
        r3 = 6 * c0
        m2 = dot(r1, r1)
        m = np.sqrt(m2)
        d12 = dot(r1, r2)[:, None]
        T = r1 / m[:, None]
        K = r2 / m2[:, None] - r1 * d12 / (m2 * m2)[:, None]
        dK = (r3 / m2[:, None] - 3 * r2 * d12 / (m2 * m2)[:, None]
              - r1 * (dot(r2, r2) + dot(r1, r3))[:, None] / (m2 * m2)[:, None]
              + 4 * r1 * d12 ** 2 / (m2 ** 3)[:, None]) / m[:, None]
        mv = moving[:, None]
        v = np.where(mv, V * T, 0.0)
        a = np.where(mv, V * V * K, 0.0)
        j = np.where(mv, V ** 3 * dK, 0.0)
        return tuple(arr.reshape(shape + (2,)) for arr in (p, v, a, j))

    @property
    def period(self) -> float:
        """Time of one lap (closed; s), ``inf`` for an open route."""
        return self.length / self.speed if self.closed else math.inf

    @property
    def duration(self) -> float:
        """Time to follow an open route once (s), ``inf`` for a closed one."""
        return math.inf if self.closed else self.length / self.speed

    @property
    def waypoint_times(self) -> np.ndarray:
        """Times at which the waypoints are passed (first lap), shape ``(n,)``."""
        return self._S[:len(self.points)] / self.speed

    @property
    def peak_speed(self) -> float:
        """``speed`` (m/s), exact."""
        return self.speed

    @cached_property
    def peak_accel(self) -> float:
        """``speed^2`` times the largest curvature, from dense sampling refined to ~1e-12."""
        n = max(4096, 64 * len(self._h))
        return self._peak(lambda t: np.sqrt(dot(self.acceleration(t), self.acceleration(t))), n)


PATH_KINDS = {"circle": CirclePath, "lemniscate": Lemniscate, "waypoints": WaypointRoute}
"""Path classes by the name a scenario uses."""
