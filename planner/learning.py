"""The learned model of the position error's growth outside ``F``, for the tracked objective only.

Each return into ``F`` measures the state, so it reveals the estimation error the excursion
accumulated. The model is the tight bound's own growth law with the disturbance bound replaced
by an effective drift rate ``rho <= dbar``:

    ||P e2(s)|| = ||P e2(0)|| exp(c s) + rho (exp(c s) - 1)/c        (rho s when c = 0)

fitted to ``||P e2||`` at each re-entry against its value at the exit (:func:`fitted_rate`).
The estimate (:class:`RateEstimator`) starts at the worst case (a prior observation of
``dbar``), forgets old samples by a factor per sample, and plans with a confidence margin of
a number of standard deviations of the forgetting-weighted samples. It feeds the tracked
objective only: every constraint and the certificate stay on the worst-case bounds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["fitted_rate", "growth", "Forgetful", "RateEstimator", "RateSample", "MIN_FIT_S"]

MIN_FIT_S = 0.2
"""Shortest time outside ``F`` a sample is fitted from (s): shorter stays (a chatter at the
boundary) say little about the rate and amplify the measurement's rounding."""


def _expm1_over(c: float, s: float) -> float:
    """``(exp(c s) - 1)/c``, ``s`` when ``c = 0``."""
    return s if abs(c) < 1e-12 else math.expm1(c * s) / c


def growth(c: float, e0: float, rate: float, s: float) -> float:
    """The model's ``||P e2||`` after ``s`` seconds outside ``F`` from ``e0``.

    Examples
    --------
    >>> growth(0.0, 0.01, 0.02, 2.0)
    0.05
    >>> round(growth(0.5, 0.0, 0.05, 1.0), 6)    # 0.05 (e^0.5 - 1)/0.5
    0.064872
    """
    return e0 * math.exp(c * s) + rate * _expm1_over(c, s)


def fitted_rate(c: float, e_exit: float, e_entry: float, s: float) -> float:
    """The drift rate with which the growth law takes ``e_exit`` to ``e_entry`` in ``s``
    seconds (:func:`growth` solved for the rate); negative when the error shrank faster than
    the drift alone allows.

    Examples
    --------
    >>> rho = fitted_rate(0.5, 0.01, growth(0.5, 0.01, 0.042, 1.7), 1.7)
    >>> round(rho, 12)
    0.042
    """
    return (e_entry - e_exit * math.exp(c * s)) / _expm1_over(c, s)


@dataclass(frozen=True)
class RateSample:
    """One excursion's fit: exit and re-entry times, the position errors there, the fitted
    rate, and the estimate and planned rate after it."""

    t_exit: float
    t_entry: float
    e_exit: float
    e_entry: float
    rate: float
    estimate: float
    planned: float


class Forgetful:
    """A forgetting-weighted mean with a prior observation, and the samples' spread.

    After samples ``x_1 .. x_n`` (the latest last) with forgetting factor ``lam`` the weights
    are ``lam^(n-i)`` and the prior has weight ``lam^n``: the mean is over the prior and the
    samples, the spread (standard deviation) over the samples alone (0 before two).

    Examples
    --------
    >>> f = Forgetful(0.1, 0.5)
    >>> for x in (0.02, 0.02, 0.05):
    ...     f.add(x)
    >>> round(f.mean, 6), round(f.spread, 6)    # (0.0125 + 0.005 + 0.01 + 0.05) / 1.875
    (0.041333, 0.014846)
    """

    def __init__(self, prior: float, forgetting: float):
        self.forgetting = float(forgetting)
        self.prior = float(prior)
        self._p = 1.0                          # the prior's weight
        self._w = self._s1 = self._s2 = 0.0    # the samples' weight and weighted sums
        self.n = 0

    @property
    def mean(self) -> float:
        return (self._p * self.prior + self._s1) / (self._p + self._w)

    @property
    def spread(self) -> float:
        """The weighted standard deviation of the samples."""
        if self.n < 2:
            return 0.0
        m = self._s1 / self._w
        return math.sqrt(max(0.0, self._s2 / self._w - m * m))

    def add(self, x: float) -> None:
        lam = self.forgetting
        self._p *= lam
        self._w = lam * self._w + 1.0
        self._s1 = lam * self._s1 + x
        self._s2 = lam * self._s2 + x * x
        self.n += 1


class RateEstimator:
    """The learned error model: the drift rate and the position error at the exits.

    Two forgetting-weighted estimates (:class:`Forgetful`: the prior weighs as one sample at
    first and is forgotten like the samples), each planned with a confidence margin of
    ``margin`` standard deviations of its samples:

    - the drift rate, prior ``dbar``: the planned rate is ``min(dbar, max(floor, m + margin
      sd))`` of the rates fitted at each re-entry (:func:`fitted_rate`, clipped to
      ``[0, dbar]``);
    - the position error ``||P e2||`` where the state leaves ``F``, prior ``exit_prior`` (the
      worst the exit condition ``V <= V_T`` allows, ``sqrt(2 V_T)``): the objective grows the
      error from the least of this and the bound state (the worst-case decay inside ``F`` is
      slow next to the observer's, and a longer stable phase must not look like more tracked
      time);
    - where in the exit blend the state leaves ``F``, as a fraction of the blend (prior 0: at
      its start, the worst case): the error grows from the crossing, the observer holds it
      before; planned as the estimate *minus* the margin, within ``[0, 1]``
      (:meth:`exit_fraction`).

    Parameters
    ----------
    dbar : float
        The disturbance bound: the prior and the largest rate.
    c : float
        The drift's Lipschitz constant (the growth law's rate).
    exit_prior : float
        The prior of the exit error.
    margin : float
        Confidence margin, in standard deviations (``design.error_margin``).
    forgetting : float
        Weight kept by the older samples at each new one, in ``(0, 1]`` (1: no forgetting).

    Examples
    --------
    >>> est = RateEstimator(0.1, 0.0, 0.01, margin=0.0, forgetting=0.5)
    >>> est.rate, est.exit_error
    (0.1, 0.01)
    >>> est.crossing(1.0, False, 0.002); est.crossing(2.0, True, 0.032)
    >>> est.samples[0].rate, round(est.estimate, 6)    # (0.5 x 0.1 + 0.03) / 1.5
    (0.03, 0.053333)
    """

    FLOOR = 1e-3
    """Smallest planned rate, a fraction of ``dbar`` (the growth law then stays finite)."""

    def __init__(self, dbar: float, c: float, exit_prior: float, *, margin: float = 1.0,
                 forgetting: float = 0.3):
        self.dbar, self.c = float(dbar), float(c)
        self.margin = float(margin)
        self._rate = Forgetful(self.dbar, forgetting)
        self._exit_err = Forgetful(float(exit_prior), forgetting)
        self._fraction = Forgetful(0.0, forgetting)
        self.exit_prior = float(exit_prior)
        self.samples: list[RateSample] = []
        self._exit = None

    @property
    def estimate(self) -> float:
        """The weighted mean of the prior and the fitted rates."""
        return self._rate.mean

    @property
    def spread(self) -> float:
        """The weighted standard deviation of the fitted rates."""
        return self._rate.spread

    @property
    def rate(self) -> float:
        """The rate to plan with: the estimate plus the margin, within ``[floor, dbar]``."""
        planned = self.estimate + self.margin * self.spread
        return min(self.dbar, max(self.FLOOR * self.dbar, planned))

    @property
    def exit_error(self) -> float:
        """The exit error to plan with: its estimate plus the margin, at most the prior."""
        f = self._exit_err
        return min(self.exit_prior, f.mean + self.margin * f.spread)

    @property
    def outside(self) -> bool:
        """An exit is open (the state left ``F`` and has not come back)."""
        return self._exit is not None

    @property
    def exit_fraction(self) -> float:
        """The fraction of the exit blend before the state leaves ``F``, to plan with: the
        estimate minus the margin, within ``[0, 1]``."""
        f = self._fraction
        return min(1.0, max(0.0, f.mean - self.margin * f.spread))

    def exit_at(self, fraction: float) -> None:
        """Take the fraction of the exit blend flown when the state left ``F``."""
        self._fraction.add(min(1.0, max(0.0, float(fraction))))

    def add(self, rate: float) -> None:
        """Take one fitted rate (clipped to ``[0, dbar]``: the bound holds)."""
        self._rate.add(min(self.dbar, max(0.0, float(rate))))

    def crossing(self, t: float, entering: bool, e_pos: float) -> None:
        """A boundary crossing of the true state with ``||P e2|| = e_pos``: an exit opens a
        sample (and is one of the exit error), the next entry closes it (fitted when at least
        :data:`MIN_FIT_S` outside)."""
        if not entering:
            if self._exit is None:
                self._exit = (float(t), float(e_pos))
                self._exit_err.add(min(self.exit_prior, float(e_pos)))
            return
        if self._exit is None:
            return
        (t0, e0), self._exit = self._exit, None
        s = float(t) - t0
        if s < MIN_FIT_S:
            return
        r = fitted_rate(self.c, e0, float(e_pos), s)
        self.add(r)
        self.samples.append(RateSample(t0, float(t), e0, float(e_pos), r, self.estimate,
                                       self.rate))
