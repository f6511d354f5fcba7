"""Dwell-time bounds: the paper's (Theorem 1), the Appendix's (single integrator), and tight ones.

Every method propagates a bound state ``(E1, E2)`` on ``(||e1||, ||e2||)`` over a time ``s``
spent outside ``F`` (``grow``) or certainly inside it (``decay``), gives the bound ``Vbar`` on
``V = (||e1||^2 + ||e2||^2)/2`` and the bound ``reach`` on the position error ``||P e||``.
The functions accept numpy arrays and CasADi expressions, so the NLP and the certificate use
the same formulas. The paper's and the Appendix's bounds only track ``V``; for them the
state is stored as ``(0, sqrt(2 V))`` once propagated, and ``reach = 2 sqrt(V)`` (the paper's
cushion rule ``||e|| <= 2 sqrt(V)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .scenario import Scenario

__all__ = ["BoundModel", "METHODS"]

METHODS = ("paper", "single-integrator", "tight")


def _sym(*xs) -> bool:
    return any(isinstance(x, (ca.SX, ca.MX, ca.DM)) for x in xs)


def _exp(x):
    return ca.exp(x) if _sym(x) else np.exp(x)


def _sqrt(x):
    return ca.sqrt(x) if _sym(x) else np.sqrt(x)


def _expm1_over(c: float, s):
    """``(exp(c s) - 1)/c``, equal to ``s`` when ``c = 0``."""
    if abs(c) < 1e-12:
        return s * (1.0 + 0.5 * c * s)
    return (ca.expm1(c * s) if _sym(s) else np.expm1(c * s)) / c


@dataclass(frozen=True)
class BoundModel:
    """The constants of the error bounds, and the three methods of DESIGN section 3.

    Parameters
    ----------
    k1, k2 : float
        Smallest eigenvalues of the control and observer gains.
    c : float
        Lipschitz constant of the drift.
    dbar : float
        Euclidean disturbance bound.
    V_M, V_T : float
        Maximum of ``V`` and the exit threshold.
    method : {"paper", "single-integrator", "tight"}
    observer : {"sliding-mode", "high-gain"}
    eps : float
        High-gain parameter.

    Examples
    --------
    >>> b = BoundModel(3.0, 3.0, 0.5, 0.06 * 3 ** 0.5, 0.2025, 1e-4, "paper")
    >>> b.lam_s, b.lam_u
    (5.0, 2.0)
    >>> round(float(b.max_dwell(0.0, 2e-4 ** 0.5)), 3)
    2.147
    """

    k1: float
    k2: float
    c: float
    dbar: float
    V_M: float
    V_T: float
    method: str = "tight"
    observer: str = "sliding-mode"
    eps: float = 0.1

    @classmethod
    def from_scenario(cls, sc: Scenario, method: str | None = None) -> "BoundModel":
        """The bound model of a scenario, with its own method unless ``method`` is given."""
        method = method or sc.bounds.method
        if method not in METHODS:
            raise ValueError(f"method = {method!r}: allowed: {', '.join(METHODS)}")
        return cls(sc.gains.k1, sc.gains.k2, sc.lipschitz, sc.dbar, sc.bounds.V_M,
                   sc.bounds.V_T, method, sc.gains.observer, sc.gains.eps)

    def with_method(self, method: str) -> "BoundModel":
        """The same constants with another method."""
        return BoundModel(self.k1, self.k2, self.c, self.dbar, self.V_M, self.V_T, method,
                          self.observer, self.eps)

    # -- constants of Theorem 1 --------------------------------------------------------------
    @property
    def lam_s(self) -> float:
        """``2 min(k1, k2 - c)``, the decay rate of ``V`` inside ``F`` (Theorem 1)."""
        return 2.0 * min(self.k1, self.k2 - self.c)

    @property
    def lam_u(self) -> float:
        """``2 c + 1``, the growth rate of ``V`` outside ``F`` (Theorem 1)."""
        return 2.0 * self.c + 1.0

    @property
    def beta(self) -> float:
        """``dbar^2 / (2 lam_u)``."""
        return self.dbar ** 2 / (2.0 * self.lam_u)

    @property
    def inside_rate(self) -> float:
        """Decay rate of the tight ``||e2||`` bound inside ``F``."""
        if self.observer == "high-gain":
            return self.k2 - self.c + self.dbar ** 2 / self.eps
        return self.k2 - self.c

    # -- the tight norm bounds -----------------------------------------------------------------
    def tight_e1(self, E1, s):
        """``||e1(t0+s)|| <= ||e1(t0)|| exp(-k1 s)`` (exact: ``e1' = -k1 e1``)."""
        return E1 * _exp(-self.k1 * s)

    def tight_e2_out(self, E2, s):
        """Outside or uncertain: ``E2 exp(c s) + (dbar/c)(exp(c s) - 1)``."""
        return E2 * _exp(self.c * s) + self.dbar * _expm1_over(self.c, s)

    def tight_e2_in(self, E2, s):
        """Certainly inside: sliding mode ``E2 exp(-(k2-c) s)``; high gain the ODE solution
        of ``E' = -(k2 - c + dbar^2/eps) E + dbar``."""
        lam = self.inside_rate
        if self.observer == "high-gain":
            floor = self.dbar / lam
            return floor + (E2 - floor) * _exp(-lam * s)
        return E2 * _exp(-lam * s)

    # -- one interface for the three methods ---------------------------------------------------
    @staticmethod
    def V(E1, E2):
        """``Vbar = (E1^2 + E2^2)/2``."""
        return 0.5 * (E1 * E1 + E2 * E2)

    def reach(self, E1, E2):
        """Bound on the position error ``||P e||``: ``E1 + E2`` (tight) or ``2 sqrt(V)``."""
        if self.method == "tight":
            return E1 + E2
        return 2.0 * _sqrt(self.V(E1, E2))

    def grow(self, E1, E2, s):
        """Bound state after ``s`` seconds outside ``F`` (or not certainly inside)."""
        if self.method == "tight":
            return self.tight_e1(E1, s), self.tight_e2_out(E2, s)
        if self.method == "paper":
            V0 = self.V(E1, E2)
            g = _exp(self.lam_u * s)
            return 0.0 * E1, _sqrt(2.0 * (V0 * g + self.beta * (g - 1.0)))
        # single-integrator (Appendix): V <= dbar^2 s^2/2 + dbar ||e2|| s + V0,
        # that is exactly (E1^2 + (E2 + dbar s)^2)/2
        return E1 + 0.0 * s, E2 + self.dbar * s

    def decay(self, E1, E2, s):
        """Bound state after ``s`` seconds certainly inside ``F``."""
        if self.method == "tight":
            return self.tight_e1(E1, s), self.tight_e2_in(E2, s)
        V0 = self.V(E1, E2)
        return 0.0 * E1, _sqrt(2.0 * V0 * _exp(-self.lam_s * s))

    # -- dwell times -----------------------------------------------------------------------
    def max_dwell(self, E1, E2):
        """Longest time outside ``F`` before ``Vbar`` exceeds ``V_M``, from ``(E1, E2)``.

        Closed forms: eq. (22) for the paper's method, the Appendix's root for the single
        integrator; the tight bound by bisection (``Vbar`` is convex in ``s``, so the level
        set is an interval). Zero when already above ``V_M``.
        """
        E1 = np.asarray(E1, float)
        E2 = np.asarray(E2, float)
        V0 = self.V(E1, E2)
        with np.errstate(divide="ignore", invalid="ignore"):
            if self.method == "paper":
                out = np.log((self.V_M + self.beta) / (V0 + self.beta)) / self.lam_u
            elif self.method == "single-integrator":
                out = (np.sqrt(np.maximum(E2 ** 2 - 2.0 * (V0 - self.V_M), 0.0)) - E2) / self.dbar
            else:
                out = _first_crossing(lambda s: self.V(*self.grow(E1, E2, s)) - self.V_M,
                                      E1, E2, above=True)
        return np.where(V0 >= self.V_M, 0.0, out)

    def min_dwell(self, E1, E2):
        """Shortest time certainly inside ``F`` for ``Vbar`` to fall to ``V_T``.

        Eq. (21) for the paper's and the Appendix's methods (the Appendix gives no min dwell
        of its own); the tight bound by bisection (``Vbar`` decreases monotonically).
        """
        E1 = np.asarray(E1, float)
        E2 = np.asarray(E2, float)
        V0 = self.V(E1, E2)
        if self.method != "tight":
            with np.errstate(divide="ignore", over="ignore"):
                return -np.log(np.minimum(self.V_T / V0, 1.0)) / self.lam_s
        return np.where(V0 <= self.V_T, 0.0,
                        _first_crossing(lambda s: self.V_T - self.V(*self.decay(E1, E2, s)),
                                        E1, E2, above=False))


def _first_crossing(h, E1, E2, *, above: bool, iters: int = 200):
    """Smallest ``s > 0`` where ``h(s)`` turns positive (vectorised bisection)."""
    shape = np.broadcast(E1, E2).shape
    lo = np.zeros(shape)
    hi = np.ones(shape)
    for _ in range(200):   # bracket
        bad = h(hi) <= 0
        if not np.any(bad):
            break
        hi = np.where(bad, hi * 2.0, hi)
        if np.all(hi > 1e6):
            return np.full(shape, math.inf)
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        pos = h(mid) > 0
        lo, hi = np.where(pos, lo, mid), np.where(pos, mid, hi)
        if np.all(hi - lo < 1e-13 * np.maximum(1.0, hi)):
            break
    return hi
