"""The scenario's typed sections of settings: the system, disturbance, gains, bounds, limits,
design and simulation."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from .validation import (
    MAX_STABLE_S,
    MAX_STEPS,
    ScenarioError,
    choice,
    fail,
    finite,
    integer,
    plain,
    vector,
)

__all__ = [
    "DRIFTS", "System", "DISTURBANCE_KINDS", "DISTURBANCE_KEYS", "Disturbance", "Gains",
    "Bounds", "Limits", "DesignSettings", "Simulation",
]


DRIFTS = ("linear", "zero", "expression", "python")
"""The drift kinds: ``f = A x``, ``f = 0``, expressions in ``x1 .. xn, t`` (``system.f``), an
importable Python function of CasADi operations (``system.function``); through the API
``drift`` may also be the function itself."""


@dataclass(frozen=True)
class System:
    """The agent ``x' = f(x, t) + v + d``.

    Attributes
    ----------
    dim : int
        State dimension ``n``.
    drift : {"linear", "zero", "expression", "python"} or callable
        ``f(x) = A x``; ``f = 0`` (single integrator); one expression per component
        (``f``, parsed without ``eval``, :mod:`planner.drift`); the function ``function``
        names. A callable ``drift(x, t)`` of CasADi operations is taken through the API: an
        importable module-level function is stored as ``drift = "python"`` with its
        ``"module:function"`` name (so a job carries it as text), any other callable as is
        (it runs in this process only).
    A : float or tuple of tuples
        Drift matrix, a scalar meaning ``A I``; ignored for the other drifts.
    f : tuple of str
        The expressions of ``drift = "expression"``, one per state component, in ``x1 .. xn``,
        ``t``, ``pi`` and the names of ``parameters``.
    parameters : dict
        Named numbers the expressions may use (a sweep varies them:
        ``"system.parameters.omega"``).
    function : str or None
        ``"module:function"`` of ``drift = "python"``.
    lipschitz : float or None
        The Lipschitz constant ``c`` of ``f`` in ``x`` (Euclidean). Declared, it is checked by
        sampling the Jacobian's 2-norm over the states and times the mission reaches; not
        declared, it is the spectral norm of ``A`` (linear) or estimated by that sampling with
        a safety factor (labelled *estimated*).
    mu : float or None
        The one-sided Lipschitz constant (the largest logarithmic norm of the Jacobian,
        ``lambda_max((J + J^T)/2)``), declared or found like ``lipschitz``; the tight bound's
        ``bounds.growth = "one-sided"`` uses it.
    position : tuple of int
        The state components (two) that the region and the path constrain (``P``).
    x0, xhat0 : tuple of float
        Initial true state and initial estimate.
    """

    dim: int = 3
    drift: Any = "linear"
    A: Any = 0.5
    f: tuple = ()
    parameters: Any = field(default_factory=dict)
    function: str | None = None
    lipschitz: float | None = None
    mu: float | None = None
    position: tuple[int, ...] = (0, 1)
    x0: tuple[float, ...] = (0.1, 0.2, 0.0)
    xhat0: tuple[float, ...] = (0.2, 0.3, math.pi / 6)

    def __post_init__(self):
        from ..drift import function_name

        integer("system.dim", self.dim, 2, 12)
        if callable(self.drift):
            name = function_name(self.drift)
            if name is not None:
                object.__setattr__(self, "drift", "python")
                object.__setattr__(self, "function", name)
        else:
            choice("system.drift", self.drift, DRIFTS)
        n = self.dim
        shape = f"must be a number or a {n}x{n} matrix (a list of {n} rows of {n} numbers)"
        if isinstance(self.A, (list, tuple)):  # checked whatever the drift: it is written back
            if len(self.A) != n or not all(isinstance(r, (list, tuple)) for r in self.A):
                fail("system.A", self.A, shape)
            rows = tuple(vector(f"system.A[{i}]", r, n) for i, r in enumerate(self.A))
            object.__setattr__(self, "A", rows)
        elif isinstance(self.A, bool) or not isinstance(self.A, (int, float)):
            fail("system.A", self.A, shape)
        else:
            object.__setattr__(self, "A", finite("system.A", self.A))
        if isinstance(self.f, list):
            object.__setattr__(self, "f", tuple(self.f))
        if self.drift == "expression":
            if not isinstance(self.f, tuple) or not self.f:
                fail("system.f", self.f, f"drift = 'expression' needs a list of {n} strings, "
                                          f"one expression per state component")
        elif self.f:
            fail("system.f", self.f, "is for system.drift = 'expression' only")
        if not isinstance(self.parameters, dict):
            fail("system.parameters", self.parameters, "must be a table of name = number")
        params = {}
        for key, v in self.parameters.items():
            if (not isinstance(key, str) or not key.isidentifier() or key in ("t", "pi")
                    or (key.startswith("x") and key[1:].isdigit())):
                fail(f"system.parameters.{key}", v, "a parameter name must be an identifier "
                                                     "other than t, pi, x1 .. xn")
            params[key] = finite(f"system.parameters.{key}", v)
        object.__setattr__(self, "parameters", _Params(params))
        if self.drift == "python":
            if not isinstance(self.function, str):
                fail("system.function", self.function, "drift = 'python' needs "
                                                        "'module:function' (importable)")
        elif self.function is not None:
            fail("system.function", self.function, "is for system.drift = 'python' only")
        for name in ("lipschitz", "mu"):
            v = getattr(self, name)
            if v is not None:
                low = 0.0 if name == "lipschitz" else None
                object.__setattr__(self, name, finite(f"system.{name}", v, low=low))
        if self.lipschitz is not None and self.mu is not None and self.mu > self.lipschitz:
            fail("system.mu", self.mu, f"must be <= system.lipschitz = {self.lipschitz:g} "
                                        f"(the logarithmic norm is at most the 2-norm)")
        pos = self.position
        if (not isinstance(pos, (list, tuple)) or len(pos) != 2
                or any(isinstance(i, bool) or not isinstance(i, int) for i in pos)
                or any(not 0 <= i < self.dim for i in pos) or pos[0] == pos[1]):
            fail("system.position", pos,
                  f"must be two distinct integer state indices in 0..{self.dim - 1}")
        object.__setattr__(self, "position", tuple(pos))
        object.__setattr__(self, "x0", vector("system.x0", self.x0, self.dim))
        object.__setattr__(self, "xhat0", vector("system.xhat0", self.xhat0, self.dim))
        object.__setattr__(self, "_drift", self._build_drift())

    def _build_drift(self):
        """The :class:`planner.drift.Drift` of a drift that is not linear (else ``None``)."""
        from ..drift import Drift, DriftError, import_function

        try:
            if self.drift == "expression":
                return Drift.from_expressions(self.f, self.dim, dict(self.parameters))
            if self.drift == "python":
                return Drift.from_callable(import_function(self.function), self.dim)
            if callable(self.drift):
                return Drift.from_callable(self.drift, self.dim)
        except DriftError as exc:
            raise ScenarioError(str(exc)) from None
        return None

    @property
    def drift_function(self):
        """The :class:`planner.drift.Drift` of a drift that is not linear, else ``None``."""
        return self._drift

    @property
    def linear(self) -> bool:
        """The drift is ``A x`` or zero."""
        return self.drift in ("linear", "zero")

    @property
    def matrix(self) -> np.ndarray:
        """The drift matrix ``A`` (zeros for a single integrator)."""
        if self.drift == "zero":
            return np.zeros((self.dim, self.dim))
        if isinstance(self.A, tuple):
            return np.array(self.A, dtype=float)
        return self.A * np.eye(self.dim)

    @property
    def matrix_constants(self) -> tuple[float, float]:
        """``(c, mu)`` of a linear drift in closed form: the spectral norm of ``A`` and the
        largest eigenvalue of its symmetric part.

        Examples
        --------
        >>> System().matrix_constants
        (0.5, 0.5)
        >>> System(A=((0.0, -1.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 0.0))).matrix_constants
        (1.0, 0.0)
        """
        A = self.matrix
        return (float(np.linalg.norm(A, 2)),
                float(np.linalg.eigvalsh(0.5 * (A + A.T))[-1]) + 0.0)

    def f_values(self, x: np.ndarray, t: float = 0.0) -> np.ndarray:
        """Drift ``f(x, t)`` for states stacked along the last axis."""
        if self.drift == "zero":
            return np.zeros_like(x)
        if self.linear:
            if isinstance(self.A, tuple):
                return x @ self.matrix.T
            return self.A * x
        x = np.asarray(x, float)
        return self._drift(x.reshape(-1, self.dim).T, t).T.reshape(x.shape)


class _Params(dict):
    """A dict that hashes (the scenario is a cache key)."""

    def __hash__(self):
        return hash(tuple(sorted(self.items())))


DISTURBANCE_KINDS = ("uniform", "bounded", "adversarial", "none", "gust", "step")
"""The disturbance processes (``disturbance.kind``)."""


DISTURBANCE_KEYS = {"uniform": ("low", "high", "bound"), "bounded": ("low", "high", "bound"),
                    "adversarial": ("low", "high", "bound"), "none": ("low", "high", "bound"),
                    "gust": ("mean", "sigma", "tau", "bound"),
                    "step": ("low", "high", "before", "step_time", "bound")}
"""The keys of each disturbance kind (besides ``kind``)."""


@dataclass(frozen=True)
class Disturbance:
    """The disturbance ``d`` and its Euclidean bound ``dbar``.

    Attributes
    ----------
    kind : {"uniform", "bounded", "adversarial", "none", "gust", "step"}
        ``uniform``: each component uniform on ``[low, high]``, drawn every step (the paper);
        ``bounded``: uniform in the ball of radius ``bound``; ``adversarial``:
        ``d = dbar e2 / ||e2||``, the worst case for the estimation error; ``none``: ``d = 0``;
        ``gust``: coloured noise about a mean, ``d = clip(mean + y)`` with ``y`` an
        Ornstein-Uhlenbeck process per component (stationary standard deviation ``sigma``,
        correlation time ``tau``; started from its stationary law), clipped to the ball of
        radius ``dbar``; ``step``: the uniform process on ``[low, high]`` whose mean is
        ``before`` (each component) until ``step_time`` and ``(low + high)/2`` from then on.
    low, high : float
        Component range of the uniform and step kinds.
    mean : float or tuple of float
        Gust: its mean, one number for every component or one per component.
    sigma : float
        Gust: stationary standard deviation of each component about the mean (>= 0).
    tau : float
        Gust: correlation time (s, > 0): ``E[y(t) y(t+s)] = sigma^2 exp(-s/tau)``.
    before : float
        Step: the component mean before ``step_time``.
    step_time : float
        Step: when the mean changes (s, >= 0).
    bound : float or None
        The Euclidean bound ``dbar``; by default ``sqrt(n) max(|low|, |high|)`` for the
        uniform kind, the same over both ranges for the step kind, and
        ``sqrt(n) (max |mean| + 3 sigma)`` for the gust kind; required for ``bounded`` and
        ``adversarial``.

    Keys of another kind are refused when given (:data:`DISTURBANCE_KEYS`); the object keeps
    its kind's keys only (the others at their defaults).
    """

    kind: str = "uniform"
    low: float = 0.0
    high: float = 0.06
    bound: float | None = None
    mean: Any = 0.0
    sigma: float = 0.0
    tau: float = 1.0
    before: float = 0.0
    step_time: float = 15.0

    def __post_init__(self):
        kind = choice("disturbance.kind", self.kind, DISTURBANCE_KINDS)
        keys = DISTURBANCE_KEYS[kind]
        for f in fields(self):          # the other kinds' keys at their defaults
            if f.name not in ("kind", "bound") and f.name not in keys:
                object.__setattr__(self, f.name, f.default)
        object.__setattr__(self, "low", finite("disturbance.low", self.low))
        object.__setattr__(self, "high", finite("disturbance.high", self.high))
        if self.high < self.low:
            fail("disturbance.high", self.high, f"must be >= disturbance.low = {self.low}")
        if isinstance(self.mean, (list, tuple)):
            object.__setattr__(self, "mean", vector("disturbance.mean", self.mean))
        else:
            object.__setattr__(self, "mean", finite("disturbance.mean", self.mean))
        object.__setattr__(self, "sigma", finite("disturbance.sigma", self.sigma, low=0.0))
        object.__setattr__(self, "tau", finite("disturbance.tau", self.tau, low=0.0,
                                                low_open=True))
        object.__setattr__(self, "before", finite("disturbance.before", self.before))
        object.__setattr__(self, "step_time", finite("disturbance.step_time", self.step_time,
                                                      low=0.0))
        if self.bound is not None:
            object.__setattr__(self, "bound", finite("disturbance.bound", self.bound, low=0.0))
        elif self.kind in ("bounded", "adversarial"):
            fail("disturbance.bound", None, f"is required for kind {self.kind!r}")

    def means(self, dim: int) -> np.ndarray:
        """The gust's mean as ``dim`` components."""
        if isinstance(self.mean, tuple):
            return np.array(self.mean, float)
        return np.full(dim, float(self.mean))

    def _check_dim(self, dim: int) -> None:
        """A uniform (or step) process must stay within an explicitly given bound (its
        largest draw has norm ``sqrt(n) max(|low|, |high|)``, over both ranges for a step); a
        gust's mean must have ``n`` components and lie within the bound."""
        if self.kind == "gust":
            if isinstance(self.mean, tuple) and len(self.mean) != dim:
                fail("disturbance.mean", list(self.mean),
                      f"must be one number or {dim} numbers (system.dim)")
            norm = float(np.linalg.norm(self.means(dim)))
            if norm > self.dbar(dim) * (1 + 1e-12):
                fail("disturbance.mean", plain(self.mean),
                      f"its norm {norm:.6g} exceeds the bound dbar = {self.dbar(dim):.6g}: the "
                      f"clipped process would not have this mean")
        if self.kind in ("uniform", "step") and self.bound is not None:
            largest = self._largest(dim)
            if self.bound < largest * (1 - 1e-12):
                fail("disturbance.bound", self.bound,
                      f"the {self.kind} process on [{self.low:g}, {self.high:g}] in {dim} "
                      f"components reaches norm {largest:.6g}: the bound must be at least that")

    def _largest(self, dim: int) -> float:
        """The largest norm of a uniform (or step) draw."""
        top = max(abs(self.low), abs(self.high))
        if self.kind == "step":
            shift = self.before - 0.5 * (self.low + self.high)
            top = max(top, abs(self.low + shift), abs(self.high + shift))
        return math.sqrt(dim) * top

    def dbar(self, dim: int) -> float:
        """Euclidean bound ``dbar`` used by the bounds and the observer."""
        if self.bound is not None:
            return self.bound
        if self.kind in ("uniform", "step"):
            return self._largest(dim)
        if self.kind == "gust":
            m = self.means(dim) if not isinstance(self.mean, tuple) or len(self.mean) == dim \
                else np.array(self.mean)
            return math.sqrt(dim) * (float(np.max(np.abs(m))) + 3.0 * self.sigma)
        return 0.0

    def as_kind(self, kind: str, dim: int) -> "Disturbance":
        """The disturbance of another kind with this one's range, for an override
        (``--disturbance``): a gust with the uniform's mean and standard deviation, clipped
        to its bound; a step of the uniform's range (mean from ``before`` = 0 at
        ``step_time`` = 15 s); the other kinds with this range and bound.

        Examples
        --------
        >>> g = Disturbance().as_kind("gust", 3)
        >>> g.mean, round(g.sigma, 5), round(g.bound, 5)
        (0.03, 0.01732, 0.10392)
        """
        if kind == self.kind:
            return self
        bound = self.dbar(dim)
        if kind == "gust":
            return Disturbance(kind="gust", mean=0.5 * (self.low + self.high),
                               sigma=(self.high - self.low) / math.sqrt(12.0), bound=bound)
        return Disturbance(kind=kind, low=self.low, high=self.high, bound=bound)

    def as_dict(self) -> dict:
        """The keys of its kind, as the TOML writes them."""
        return {"kind": self.kind, **{k: plain(getattr(self, k))
                                      for k in DISTURBANCE_KEYS[self.kind]}}


@dataclass(frozen=True)
class Gains:
    """Controller and observer gains.

    Attributes
    ----------
    k1, k2 : float
        Smallest eigenvalues of the control and observer gains (scalar gains ``k I``).
    observer : {"sliding-mode", "high-gain"}
        ``v_r = k2 e2 + dbar sgn(e2)`` or ``v_r = k2 e2 + (dbar^2/eps) e2``.
    eps : float
        High-gain parameter ``eps`` (used by the high-gain observer only).
    """

    k1: float = 3.0
    k2: float = 3.0
    observer: str = "sliding-mode"
    eps: float = 0.1

    def __post_init__(self):
        object.__setattr__(self, "k1", finite("gains.k1", self.k1, low=0.0, low_open=True))
        object.__setattr__(self, "k2", finite("gains.k2", self.k2, low=0.0, low_open=True))
        choice("gains.observer", self.observer, ("sliding-mode", "high-gain"))
        object.__setattr__(self, "eps", finite("gains.eps", self.eps, low=0.0, low_open=True))


@dataclass(frozen=True)
class Bounds:
    """The bounds ``V <= V_M`` and the threshold ``V_T``, and the dwell-time method.

    ``V_M`` and ``V_T`` may be given directly or as bounds on ``||z||`` (``z_max``, ``z_min``;
    ``V = ||z||^2/2``) or on ``||e||`` (``e_max``, ``e_min``; ``||e|| <= 2 sqrt(V)``).

    Attributes
    ----------
    V_M, V_T : float
        Maximum of ``V`` and the threshold it must reach before each exit.
    method : {"paper", "single-integrator", "tight"}
        Dwell-time bounds of Theorem 1, of the Appendix, or the tight ones of this project.
    growth : {"lipschitz", "one-sided"}
        The tight bounds' rate of ``||e2||`` (the NLP's and the certificate's): the Lipschitz
        constant ``c`` or the one-sided one ``mu`` (``system.mu``). The paper's and the
        Appendix's methods use ``c``.
    """

    V_M: float = 0.2025
    V_T: float = 1e-4
    method: str = "paper"
    growth: str = "lipschitz"

    def __post_init__(self):
        object.__setattr__(self, "V_M", finite("bounds.V_M", self.V_M, low=0.0, low_open=True))
        object.__setattr__(self, "V_T", finite("bounds.V_T", self.V_T, low=0.0, low_open=True))
        if self.V_T >= self.V_M:
            fail("bounds.V_T", self.V_T, f"must be < bounds.V_M = {self.V_M}")
        choice("bounds.method", self.method, ("paper", "single-integrator", "tight"))
        choice("bounds.growth", self.growth, ("lipschitz", "one-sided"))


@dataclass(frozen=True)
class Limits:
    """Optional limits on the reference's speed and acceleration (position components)."""

    speed: float | None = None
    accel: float | None = None

    def __post_init__(self):
        for name in ("speed", "accel"):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, finite(f"limits.{name}", v, low=0.0,
                                                       low_open=True))


@dataclass(frozen=True)
class DesignSettings:
    """Settings of the switching-trajectory designs (which design reads each key, with its
    unit and allowed values: docs/scenario-reference.md).

    Attributes
    ----------
    partition : tuple of 3 floats
        The paper's weights ``p1, p2, p3`` of the excursion (sum 1).
    cushion : float
        Depth of the cushion point ``x_eps = x_b + Phi`` inside ``F`` (m).
    alpha : float
        Minimum stable duration (Remark 2), s.
    exit_depth : float
        Depth of the exit point inside ``F`` (0: the paper's ``x_b``; 0.3 with a unit disk
        is the experiment's ``x_int = 0.7 x_b``).
    v_cross : float or None
        NLP only: minimum normal speed of the reference where it crosses the boundary.
    cycles : int
        NLP offline plan: number of excursions.
    horizon : int
        NLP online policy: cycles planned ahead at each switch.
    tolerance : float
        Distance to ``x_d(t)`` within which the vehicle counts as tracking the path (m): the
        ``tracked_share`` figures.
    objective : {"on-path", "tracked"}
        What the NLP maximises: the share of time the reference is on ``x_d``, or the share
        in which it is on ``x_d`` with a worst-case position error within ``tolerance`` (the
        certified tracked share).
    error_model : {"learned", "worst-case"}
        The tracked objective's model of the position error outside ``F``: the worst-case
        bound (the tight growth at ``dbar``), or the growth law at a drift rate learned from
        the errors measured at each re-entry into ``F`` (:mod:`planner.learning`), starting
        at ``dbar``. Only the objective reads it: every constraint and the certificate stay
        on the worst-case bounds.
    error_margin : float
        The learned model's confidence margin, in standard deviations of the
        forgetting-weighted fitted rates (and of the exit errors; >= 0, at most 10; the
        planned rate never exceeds ``dbar``).
    error_forgetting : float
        The learned model's forgetting factor: the weight the older samples keep at each
        new one, in ``(0, 1]`` (1: no forgetting).
    anchor_smoothing : float
        Where the closest-point map of ``F`` has kinks (rectangles, polygons: corners, and the
        curvature jump between an edge and a corner arc), the paper's anchors ``x_b(t)`` and the
        cushion point are averaged over this time window (s, a smooth kernel), so that the
        reference's speed and acceleration stay finite; 0: no smoothing (the reference's
        velocity then jumps at the kinks). Disks and ellipses need none.
    """

    partition: tuple[float, float, float] = (0.3, 0.4, 0.3)
    cushion: float = 0.9
    alpha: float = 0.1
    exit_depth: float = 0.0
    v_cross: float | None = None
    cycles: int = 10
    horizon: int = 1
    tolerance: float = 0.1
    objective: str = "on-path"
    error_model: str = "learned"
    error_margin: float = 1.0
    error_forgetting: float = 0.3
    anchor_smoothing: float = 0.25

    def __post_init__(self):
        p = vector("design.partition", self.partition, 3)
        if any(w <= 0 for w in (p[0], p[2])) or p[1] < 0:
            fail("design.partition", list(p), "p1, p3 must be > 0 and p2 >= 0")
        if abs(sum(p) - 1.0) > 1e-9:
            fail("design.partition", list(p), f"weights must sum to 1 (they sum to {sum(p):g})")
        object.__setattr__(self, "partition", p)
        object.__setattr__(self, "cushion", finite("design.cushion", self.cushion, low=0.0,
                                                    low_open=True))
        object.__setattr__(self, "alpha", finite("design.alpha", self.alpha, low=0.0,
                                                  low_open=True))
        if self.alpha > MAX_STABLE_S:
            fail("design.alpha", self.alpha, f"must be <= {MAX_STABLE_S:g} s (the longest "
                                              f"stable phase the NLP plans)")
        object.__setattr__(self, "exit_depth", finite("design.exit_depth", self.exit_depth,
                                                       low=0.0))
        if self.v_cross is not None:
            object.__setattr__(self, "v_cross", finite("design.v_cross", self.v_cross, low=0.0))
        for name, hi in (("cycles", 200), ("horizon", 5)):
            integer(f"design.{name}", getattr(self, name), 1, hi)
        object.__setattr__(self, "tolerance", finite("design.tolerance", self.tolerance,
                                                      low=0.0, low_open=True, high=100.0))
        choice("design.objective", self.objective, ("on-path", "tracked"))
        choice("design.error_model", self.error_model, ("learned", "worst-case"))
        object.__setattr__(self, "error_margin", finite("design.error_margin",
                                                         self.error_margin, low=0.0, high=10.0))
        object.__setattr__(self, "error_forgetting", finite(
            "design.error_forgetting", self.error_forgetting, low=0.0, low_open=True, high=1.0))
        object.__setattr__(self, "anchor_smoothing", finite(
            "design.anchor_smoothing", self.anchor_smoothing, low=0.0, high=10.0))


@dataclass(frozen=True)
class Simulation:
    """Closed-loop simulation settings.

    Attributes
    ----------
    duration : float
        Mission time (s), at least 10 steps and at most ``MAX_STEPS`` steps.
    dt : float
        Fixed step (s), at most 0.05.
    seed : int
        First seed, from 0 to ``2**32 - 1``.
    runs : int
        Closed-loop runs per design, from 1 to 10000 (the simulator refuses batches whose
        logs would not fit in memory, with its estimate).
    """

    duration: float = 30.0
    dt: float = 1e-3
    seed: int = 0
    runs: int = 5

    def __post_init__(self):
        object.__setattr__(self, "duration", finite("simulation.duration", self.duration,
                                                     low=0.0, low_open=True))
        object.__setattr__(self, "dt", finite("simulation.dt", self.dt, low=0.0, low_open=True,
                                               high=0.05))
        steps = self.duration / self.dt
        if steps > MAX_STEPS:
            fail("simulation.dt", self.dt,
                  f"with simulation.duration = {self.duration:g} s gives {steps:.3g} steps per run;"
                  f" at most {MAX_STEPS:.0e} steps are allowed (enlarge dt or shorten the "
                  f"duration)")
        if steps < 10:
            fail("simulation.duration", self.duration,
                  f"must be at least 10 steps of simulation.dt = {self.dt:g} s "
                  f"(at least {10 * self.dt:g} s)")
        integer("simulation.seed", self.seed, 0, 2 ** 32 - 1)
        integer("simulation.runs", self.runs, 1, 10000)
