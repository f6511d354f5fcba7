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

from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from .roots import bisect, bracket, first_crossing

__all__ = ["BoundModel", "METHODS", "GROWTHS"]

METHODS = ("paper", "single-integrator", "tight")
"""The dwell-time bound methods (``bounds.method``, ``NlpOptions.method``): Theorem 1 of the
paper, its Appendix bound for a single integrator, and the tight bounds of this project
(docs/DESIGN.md, section 3)."""

GROWTHS = ("lipschitz", "one-sided")
"""The tight method's rate of ``||e2||``: the Lipschitz constant ``c`` or the one-sided
Lipschitz constant ``mu <= c`` (docs/DESIGN.md, section 3)."""


def _sym(*xs) -> bool:
    return any(isinstance(x, (ca.SX, ca.MX, ca.DM)) for x in xs)


def _exp(x):
    return ca.exp(x) if _sym(x) else np.exp(x)


def _sqrt(x):
    return ca.sqrt(x) if _sym(x) else np.sqrt(x)


def _operands(*xs):
    """Arrays as given; 0-d ones as floats, so that a root finder's halvings on one element
    do float arithmetic (the same operations, without the cost of 0-d arrays)."""
    return tuple(float(x) if x.ndim == 0 else x for x in xs)


def _expm1_over(c: float, s):
    """``(exp(c s) - 1)/c``, equal to ``s`` when ``c = 0``."""
    if abs(c) < 1e-12:
        return s * (1.0 + 0.5 * c * s)
    return (ca.expm1(c * s) if _sym(s) else np.expm1(c * s)) / c


@dataclass(frozen=True)
class BoundModel:
    """The constants of the error bounds, and the three methods of docs/DESIGN.md, section 3.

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
    mu : float or None
        One-sided Lipschitz constant of the drift (``None``: ``c``).
    growth : {"lipschitz", "one-sided"}
        The tight method's rate of ``||e2||``: ``c``, or ``mu``. The paper's and the
        Appendix's methods always use ``c``.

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
    mu: float | None = None
    growth: str = "lipschitz"

    def __post_init__(self):
        if self.method not in METHODS:
            raise ValueError(f"method = {self.method!r}: allowed: {', '.join(METHODS)}")
        if self.growth not in GROWTHS:
            raise ValueError(f"growth = {self.growth!r}: allowed: {', '.join(GROWTHS)}")
        if self.mu is not None and self.mu > self.c:
            raise ValueError(f"mu = {self.mu!r}: must be <= c = {self.c!r}")

    @property
    def rate(self) -> float:
        """The rate of the tight ``||e2||`` bound outside ``F``: ``max(mu, 0)`` for the
        one-sided growth law, else ``c``. A negative ``mu`` is used as 0 outside: the bound
        would rise only towards ``dbar/|mu|``, and the dwell times (the longest excursion, the
        longest fit) could be infinite; ``E2 + dbar s`` always reaches ``V_M``.

        Examples
        --------
        >>> b = BoundModel(3.0, 3.0, 0.4, 0.1, 0.2, 1e-4, mu=0.0, growth="one-sided")
        >>> b.rate, b.with_growth("lipschitz").rate
        (0.0, 0.4)
        """
        if self.growth == "one-sided" and self.mu is not None:
            return max(self.mu, 0.0)
        return self.c

    @property
    def inside_mu(self) -> float:
        """The drift's rate in the tight decay law inside ``F``: ``mu`` itself for the
        one-sided law (negative too), else ``c``."""
        if self.growth == "one-sided" and self.mu is not None:
            return self.mu
        return self.c

    def with_growth(self, growth: str) -> "BoundModel":
        """The same constants with another growth law."""
        return replace(self, growth=growth)

    def with_method(self, method: str) -> "BoundModel":
        """The same constants with another method."""
        return replace(self, method=method)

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
        """Decay rate of the tight ``||e2||`` bound inside ``F``: ``k2 - m`` (sliding mode),
        ``k2 - m + dbar^2/eps`` (high gain), ``m`` = :attr:`inside_mu`."""
        if self.observer == "high-gain":
            return self.k2 - self.inside_mu + self.dbar ** 2 / self.eps
        return self.k2 - self.inside_mu

    # -- the tight norm bounds -----------------------------------------------------------------
    def tight_e1(self, E1, s):
        """``||e1(t0+s)|| <= ||e1(t0)|| exp(-k1 s)`` (exact: ``e1' = -k1 e1``)."""
        return E1 * _exp(-self.k1 * s)

    def tight_e2_out(self, E2, s):
        """Outside or uncertain: ``E2 exp(r s) + (dbar/r)(exp(r s) - 1)``, ``r`` the
        :attr:`rate` (``c``, or ``mu`` for the one-sided law; ``E2 + dbar s`` at ``r = 0``)."""
        r = self.rate
        return E2 * _exp(r * s) + self.dbar * _expm1_over(r, s)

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

    def reach_time(self, E1, E2, level, rate=None):
        """How long the reach takes to grow to ``level`` outside ``F`` from ``(E1, E2)``: the
        longest ``s`` with ``reach(grow(E1, E2, s)) <= level`` as far as a closed form allows
        (negative when the reach already exceeds ``level``). Numpy and CasADi alike.
        ``rate``: the same growth law with the disturbance bound ``dbar`` replaced by this
        drift rate (the learned error model of the tracked objective, :mod:`planner.learning`;
        ``None``: ``dbar``, the worst case).

        Exact for the paper's and the Appendix's methods; for the tight one the ``e1`` term
        ``E1 exp(-k1 s)`` is replaced by its start value ``E1``, so the time is a lower bound
        (the reach grows like ``(E2 + dbar/c) exp(c s) - dbar/c``).

        Examples
        --------
        >>> bm = BoundModel(3.0, 3.0, 0.5, 0.06 * 3 ** 0.5, 0.2025, 1e-4, "tight")
        >>> s = float(bm.reach_time(0.0, 0.01, 0.1))
        >>> round(s, 6), round(float(bm.reach(*bm.grow(0.0, 0.01, s))), 12)
        (0.691622, 0.1)
        """
        sym = _sym(E1, E2, level, rate)
        log = ca.log if sym else np.log
        sqrt = _sqrt
        fmax = ca.fmax if sym else np.maximum
        d = self.dbar if rate is None else rate
        if self.method == "tight":
            r = self.rate
            if abs(r) < 1e-12:
                return (level - E1 - E2) / d
            k = d / r      # negative for r < 0: the bound rises towards d/|r|
            # (a level at or above that asymptote gives a large finite time: a lower bound)
            return log(fmax((level - E1 + k) / (E2 + k), 1e-300)) / r
        if self.method == "paper":       # reach = 2 sqrt(V), V = V0 g + beta (g - 1)
            V0 = self.V(E1, E2)
            beta = d * d / (2.0 * self.lam_u)
            return log(fmax(level * level / 4.0 + beta, 1e-300)
                       / (V0 + beta)) / self.lam_u
        # single-integrator: reach = 2 sqrt(V), 2V = E1^2 + (E2 + dbar s)^2
        return (sqrt(fmax(level * level / 2.0 - E1 * E1, 0.0)) - E2) / d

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
                e1, e2 = _operands(E1, E2)
                out = first_crossing(lambda s: self.V(*self.grow(e1, e2, s)) - self.V_M,
                                     V0.shape)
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
        e1, e2 = _operands(E1, E2)
        return np.where(V0 <= self.V_T, 0.0,
                        first_crossing(lambda s: self.V_T - self.V(*self.decay(e1, e2, s)),
                                       V0.shape))

    def fit_time(self, E1, E2, depth):
        """Longest time outside ``F`` over which the reach stays within ``depth``: the
        longest excursion whose end fits a cushion ``depth`` deep.

        ``reach(grow(E1, E2, s))`` is convex in ``s``, so from ``reach <= depth`` at ``s = 0``
        the set where it fits is an interval ``[0, s]``. Zero when it does not fit at once.

        Examples
        --------
        >>> bm = BoundModel(3.0, 3.0, 0.5, 0.06 * 3 ** 0.5, 0.2025, 1e-4, "tight")
        >>> round(float(bm.fit_time(0.0, 0.01, 0.64)), 3)
        2.718
        """
        E1 = np.asarray(E1, float)
        E2 = np.asarray(E2, float)
        r0 = self.reach(E1, E2)
        e1, e2 = _operands(E1, E2)
        out = first_crossing(lambda s: self.reach(*self.grow(e1, e2, s)) - depth, r0.shape)
        return np.where(r0 > depth, 0.0, out)

    def hold_time(self, E1, E2, depth):
        """Time the reference must hold at ``depth`` before the state is certainly inside.

        The bound is not certainly inside, so it grows: the time is the first ``s`` where
        ``reach(grow(E1, E2, s)) <= depth``. The reach is convex in ``s``: it falls (the
        ``e1`` bound decays) to its least value at ``s*``, then rises, so the first crossing
        lies in ``[0, s*]``, where the reach is decreasing. Zero when ``reach <= depth``
        already; ``inf`` when even the least reach exceeds ``depth`` (growth wins).

        Examples
        --------
        >>> bm = BoundModel(3.0, 3.0, 0.5, 0.06 * 3 ** 0.5, 0.2025, 1e-4, "tight")
        >>> round(float(bm.hold_time(0.61, 0.54, 0.9)), 3)
        0.333
        """
        E1 = np.asarray(E1, float)
        E2 = np.asarray(E2, float)
        e1, e2 = _operands(E1, E2)
        reach = lambda s: self.reach(*self.grow(e1, e2, s))  # noqa: E731
        r0 = np.asarray(reach(0.0))
        if np.all(r0 <= depth):
            # certainly inside already: no hold
            return np.zeros(np.broadcast_shapes(r0.shape, np.shape(depth)))
        step = 1e-7
        # s*: where the reach stops falling (the sign of its slope; bisection on it)
        slope = lambda s: reach(s + step) - reach(s)  # noqa: E731
        top = bracket(slope, r0.shape, start=1.0, limit=1e3)
        top = np.where(np.isfinite(top), top, 1e3)
        lowest = bisect(slope, np.zeros(r0.shape), top)
        fits = reach(lowest) <= depth
        s = bisect(lambda s: depth - reach(s), np.zeros(r0.shape), np.where(fits, lowest, 1.0))
        return np.where(r0 <= depth, 0.0, np.where(fits, s, np.inf))
