"""Scenarios: typed, validated settings of one planning problem, read from and written to TOML.

Every key, with its type, unit, default, allowed values and the designs that read it, is in
docs/scenario-reference.md (generated from these dataclasses and :mod:`planner.keys` by
:func:`scenario_reference`, ``optimize --scenario-reference``).
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import math
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path as FilePath
from typing import Any

import numpy as np

__all__ = [
    "ScenarioError",
    "DRIFTS",
    "DriftConstants",
    "System",
    "Disturbance",
    "DISTURBANCE_KINDS",
    "Gains",
    "Bounds",
    "Region",
    "Motion",
    "MOTION_KEYS",
    "PathSpec",
    "Limits",
    "DesignSettings",
    "Simulation",
    "Scenario",
    "BUILTIN_SCENARIOS",
    "load_scenario",
    "scenario_from_dict",
    "scenario_to_toml",
    "scenario_reference",
]


class ScenarioError(ValueError):
    """A scenario that cannot be used; the message is one line naming the field.

    Examples
    --------
    >>> try:
    ...     load_scenario("paper-simulaton")
    ... except ScenarioError as exc:
    ...     print(str(exc)[:61])
    scenario = 'paper-simulaton': not a file nor a built-in name;
    """


MAX_MAGNITUDE = 1e9
"""Largest magnitude any number of a scenario may have (larger ones overflow the bounds)."""

MAX_STEPS = 5e7
"""Most fixed steps one run may take (``simulation.duration / simulation.dt``)."""

MAX_GAIN_STEP = 0.2
"""Largest ``gain x simulation.dt``: the fixed-step closed loop loses accuracy beyond it and
diverges from 2 on."""

MAX_PATH_STEP = 0.05
"""Largest angle (rad) the path may turn in one simulation step."""

MAX_STABLE_S = 60.0
"""Longest stable phase the NLP may plan (s); ``design.alpha`` must not exceed it."""


def _show(value: Any) -> str:
    """A value as TOML writes it (``true``, ``"text"``, ``[1, 2]``, ``{k = 1}``), on one line,
    at most 80 characters.

    Examples
    --------
    >>> _show({"k": [True, "a", 1.5, None]})
    '{k = [true, "a", 1.5, (not set)]}'
    """
    def toml(v):
        if v is None:
            return "(not set)"
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, (int, float)):
            return repr(v)
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(toml(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{" + ", ".join(f"{k} = {toml(x)}" for k, x in v.items()) + "}"
        return str(v)
    text = " ".join(toml(value).split())
    return text if len(text) <= 80 else text[:77] + "..."


def _kind(value: Any) -> str:
    """What a TOML value is, in words."""
    for types, word in ((bool, "a boolean"), (str, "a string"), ((int, float), "a number"),
                        ((list, tuple), "a list"), (dict, "a table")):
        if isinstance(value, types):
            return word
    return "a " + type(value).__name__


def _fail(field_name: str, value: Any, allowed: str) -> None:
    raise ScenarioError(f"{field_name} = {_show(value)}: {allowed}".replace("\n", " "))


def _finite(field_name: str, value: Any, *, low=None, high=None, low_open=False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        _fail(field_name, value, f"must be a number (got {_kind(value)})")
    try:
        v = float(value)
    except OverflowError:  # an integer too large for a float
        v = math.inf
    if not math.isfinite(v):
        _fail(field_name, value, "must be a finite number")
    if abs(v) > MAX_MAGNITUDE:
        _fail(field_name, value, f"must be a finite number of magnitude at most {MAX_MAGNITUDE:g}")
    if low is not None and (v <= low if low_open else v < low):
        _fail(field_name, value, f"must be {'>' if low_open else '>='} {low:g}")
    if high is not None and v > high:
        _fail(field_name, value, f"must be <= {high:g}")
    return v


def _vector(field_name: str, value: Any, length: int | None = None) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)):
        _fail(field_name, value, "must be a list of numbers"
              + (f" with {length} entries" if length is not None else "")
              + f" (got {_kind(value)})")
    if length is not None and len(value) != length:
        _fail(field_name, value, f"must have {length} entries (it has {len(value)})")
    return tuple(_finite(f"{field_name}[{i}]", v) for i, v in enumerate(value))


def _integer(field_name: str, value: Any, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        _fail(field_name, value, f"must be an integer from {low} to {high}")
    return value


def _choice(field_name: str, value: Any, allowed: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in allowed:
        hint = ""
        if isinstance(value, str):
            close = difflib.get_close_matches(value, allowed, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
        _fail(field_name, value, "allowed: " + ", ".join(repr(a) for a in allowed) + hint)
    return value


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
        from .drift import function_name

        _integer("system.dim", self.dim, 2, 12)
        if callable(self.drift):
            name = function_name(self.drift)
            if name is not None:
                object.__setattr__(self, "drift", "python")
                object.__setattr__(self, "function", name)
        else:
            _choice("system.drift", self.drift, DRIFTS)
        n = self.dim
        shape = f"must be a number or a {n}x{n} matrix (a list of {n} rows of {n} numbers)"
        if isinstance(self.A, (list, tuple)):  # checked whatever the drift: it is written back
            if len(self.A) != n or not all(isinstance(r, (list, tuple)) for r in self.A):
                _fail("system.A", self.A, shape)
            rows = tuple(_vector(f"system.A[{i}]", r, n) for i, r in enumerate(self.A))
            object.__setattr__(self, "A", rows)
        elif isinstance(self.A, bool) or not isinstance(self.A, (int, float)):
            _fail("system.A", self.A, shape)
        else:
            object.__setattr__(self, "A", _finite("system.A", self.A))
        if isinstance(self.f, list):
            object.__setattr__(self, "f", tuple(self.f))
        if self.drift == "expression":
            if not isinstance(self.f, tuple) or not self.f:
                _fail("system.f", self.f, f"drift = 'expression' needs a list of {n} strings, "
                                          f"one expression per state component")
        elif self.f:
            _fail("system.f", self.f, "is for system.drift = 'expression' only")
        if not isinstance(self.parameters, dict):
            _fail("system.parameters", self.parameters, "must be a table of name = number")
        params = {}
        for key, v in self.parameters.items():
            if (not isinstance(key, str) or not key.isidentifier() or key in ("t", "pi")
                    or (key.startswith("x") and key[1:].isdigit())):
                _fail(f"system.parameters.{key}", v, "a parameter name must be an identifier "
                                                     "other than t, pi, x1 .. xn")
            params[key] = _finite(f"system.parameters.{key}", v)
        object.__setattr__(self, "parameters", _Params(params))
        if self.drift == "python":
            if not isinstance(self.function, str):
                _fail("system.function", self.function, "drift = 'python' needs "
                                                        "'module:function' (importable)")
        elif self.function is not None:
            _fail("system.function", self.function, "is for system.drift = 'python' only")
        for name in ("lipschitz", "mu"):
            v = getattr(self, name)
            if v is not None:
                low = 0.0 if name == "lipschitz" else None
                object.__setattr__(self, name, _finite(f"system.{name}", v, low=low))
        if self.lipschitz is not None and self.mu is not None and self.mu > self.lipschitz:
            _fail("system.mu", self.mu, f"must be <= system.lipschitz = {self.lipschitz:g} "
                                        f"(the logarithmic norm is at most the 2-norm)")
        pos = self.position
        if (not isinstance(pos, (list, tuple)) or len(pos) != 2
                or any(isinstance(i, bool) or not isinstance(i, int) for i in pos)
                or any(not 0 <= i < self.dim for i in pos) or pos[0] == pos[1]):
            _fail("system.position", pos,
                  f"must be two distinct integer state indices in 0..{self.dim - 1}")
        object.__setattr__(self, "position", tuple(pos))
        object.__setattr__(self, "x0", _vector("system.x0", self.x0, self.dim))
        object.__setattr__(self, "xhat0", _vector("system.xhat0", self.xhat0, self.dim))
        object.__setattr__(self, "_drift", self._build_drift())

    def _build_drift(self):
        """The :class:`planner.drift.Drift` of a drift that is not linear (else ``None``)."""
        from .drift import Drift, DriftError, import_function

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
        kind = _choice("disturbance.kind", self.kind, DISTURBANCE_KINDS)
        keys = DISTURBANCE_KEYS[kind]
        for f in fields(self):          # the other kinds' keys at their defaults
            if f.name not in ("kind", "bound") and f.name not in keys:
                object.__setattr__(self, f.name, f.default)
        object.__setattr__(self, "low", _finite("disturbance.low", self.low))
        object.__setattr__(self, "high", _finite("disturbance.high", self.high))
        if self.high < self.low:
            _fail("disturbance.high", self.high, f"must be >= disturbance.low = {self.low}")
        if isinstance(self.mean, (list, tuple)):
            object.__setattr__(self, "mean", _vector("disturbance.mean", self.mean))
        else:
            object.__setattr__(self, "mean", _finite("disturbance.mean", self.mean))
        object.__setattr__(self, "sigma", _finite("disturbance.sigma", self.sigma, low=0.0))
        object.__setattr__(self, "tau", _finite("disturbance.tau", self.tau, low=0.0,
                                                low_open=True))
        object.__setattr__(self, "before", _finite("disturbance.before", self.before))
        object.__setattr__(self, "step_time", _finite("disturbance.step_time", self.step_time,
                                                      low=0.0))
        if self.bound is not None:
            object.__setattr__(self, "bound", _finite("disturbance.bound", self.bound, low=0.0))
        elif self.kind in ("bounded", "adversarial"):
            _fail("disturbance.bound", None, f"is required for kind {self.kind!r}")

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
                _fail("disturbance.mean", list(self.mean),
                      f"must be one number or {dim} numbers (system.dim)")
            norm = float(np.linalg.norm(self.means(dim)))
            if norm > self.dbar(dim) * (1 + 1e-12):
                _fail("disturbance.mean", _plain(self.mean),
                      f"its norm {norm:.6g} exceeds the bound dbar = {self.dbar(dim):.6g}: the "
                      f"clipped process would not have this mean")
        if self.kind in ("uniform", "step") and self.bound is not None:
            largest = self._largest(dim)
            if self.bound < largest * (1 - 1e-12):
                _fail("disturbance.bound", self.bound,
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
        return {"kind": self.kind, **{k: _plain(getattr(self, k))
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
        object.__setattr__(self, "k1", _finite("gains.k1", self.k1, low=0.0, low_open=True))
        object.__setattr__(self, "k2", _finite("gains.k2", self.k2, low=0.0, low_open=True))
        _choice("gains.observer", self.observer, ("sliding-mode", "high-gain"))
        object.__setattr__(self, "eps", _finite("gains.eps", self.eps, low=0.0, low_open=True))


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
        object.__setattr__(self, "V_M", _finite("bounds.V_M", self.V_M, low=0.0, low_open=True))
        object.__setattr__(self, "V_T", _finite("bounds.V_T", self.V_T, low=0.0, low_open=True))
        if self.V_T >= self.V_M:
            _fail("bounds.V_T", self.V_T, f"must be < bounds.V_M = {self.V_M}")
        _choice("bounds.method", self.method, ("paper", "single-integrator", "tight"))
        _choice("bounds.growth", self.growth, ("lipschitz", "one-sided"))


REGION_KEYS = {"disk": ("center", "radius"),
               "ellipse": ("center", "semi_axes", "angle"),
               "rectangle": ("center", "size", "angle", "corner_radius"),
               "polygon": ("vertices", "corner_radius")}
"""The keys of each region kind (besides ``kind``)."""

PATH_KEYS = {"circle": ("center", "radius", "rate", "phase", "others"),
             "lemniscate": ("center", "half_width", "rate", "phase", "angle", "others"),
             "waypoints": ("points", "speed", "closed", "others")}
"""The keys of each path kind (besides ``kind`` and ``frame``, which every kind takes)."""


def _kind_keys(section: str, kinds: dict, kind: str, given) -> None:
    """Refuse a key given for a kind that does not take it, naming the kinds that do."""
    for key in given:
        if key == "kind" or key in kinds[kind]:
            continue
        owners = [k for k, keys in kinds.items() if key in keys]
        if owners:
            _fail(f"{section}.{key}", given[key],
                  f"is a key of kind {' or '.join(map(repr, owners))}, not of {kind!r} "
                  f"(its keys: {', '.join(kinds[kind])})")


def _pairs(field_name: str, value: Any, least: int) -> tuple:
    """A list of at least ``least`` ``[x, y]`` pairs of finite numbers."""
    if not isinstance(value, (list, tuple)) or len(value) < least:
        _fail(field_name, value, f"must be a list of at least {least} [x, y] pairs")
    return tuple(_vector(f"{field_name}[{i}]", v, 2) for i, v in enumerate(value))


def _shape(section: str, build):
    """Build a region or path object; its one-line ValueError names the field of ``section``."""
    try:
        return build()
    except ValueError as exc:
        msg = str(exc)
        raise ScenarioError(msg if msg.startswith(section) else f"{section}.{msg}") from None


MOTION_KEYS = {"circle": ("radius", "rate", "phase", "spin"),
               "lemniscate": ("half_width", "rate", "phase", "angle", "spin"),
               "waypoints": ("points", "speed", "closed", "spin"),
               "linear": ("velocity", "spin")}
"""The keys of each motion kind (besides ``kind``), ``[region.motion]``."""

MOTION_REQUIRED = {"circle": ("radius", "rate"), "lemniscate": ("half_width", "rate"),
                   "waypoints": ("points", "speed"), "linear": ("velocity",)}
"""The keys each motion kind needs (the others default: ``phase``, ``angle``, ``spin`` 0,
``closed`` true)."""


@dataclass(frozen=True)
class Motion:
    """A feedback region's known rigid motion (``[region.motion]``, or a ``[[regions]]``
    table's ``motion``): a translation ``c(t)`` of its centre and a turn ``theta(t) = spin t``
    about it, ``F(t) = o + c(t) + R(theta(t)) (F0 - o)`` (:mod:`planner.motion`).

    Attributes
    ----------
    kind : {"circle", "lemniscate", "waypoints", "linear"}
        ``c(t)`` a circle's or a lemniscate's position about the origin (the region orbits
        where it is written), a waypoint route's position minus its first point, or
        ``velocity t``.
    radius : float
        Circle (m, > 0; required).
    rate : float
        Circle: angular rate; lemniscate: rate of its parameter (rad/s, non-zero; required).
    phase : float
        Circle, lemniscate: as the path kind's (rad, default 0).
    half_width : float
        Lemniscate: half its width (m, > 0; required).
    angle : float
        Lemniscate: rotation (rad, default 0).
    points : list of (x, y)
        Waypoints: at least 3 (required).
    speed : float
        Waypoints: constant speed (m/s, > 0; required).
    closed : bool
        Waypoints: lap after lap (default) or once.
    velocity : (vx, vy)
        Linear: the constant velocity (m/s; required).
    spin : float
        Turn rate about the moving centre (rad/s, default 0), every kind.

    A required key left unset, or a key of another kind, is refused; the object keeps its
    kind's keys only (the others at their defaults, unset).

    Examples
    --------
    >>> Motion(kind="circle", radius=1.5, rate=0.2)
    Motion(kind='circle', radius=1.5, rate=0.2, phase=0.0, spin=0.0)
    >>> Motion(kind="linear", velocity=(0.2, 0.0)).build().peak_speed(extent=1.0)
    0.2
    """

    kind: str = "circle"
    radius: float | None = None
    rate: float | None = None
    phase: float = 0.0
    half_width: float | None = None
    angle: float = 0.0
    points: tuple | None = None
    speed: float | None = None
    closed: bool = True
    velocity: tuple | None = None
    spin: float = 0.0

    def __post_init__(self):
        w = "region.motion"
        kind = _choice(f"{w}.kind", self.kind, tuple(MOTION_KEYS))
        keys = MOTION_KEYS[kind]
        for f in fields(self):
            if f.name != "kind" and f.name not in keys:
                object.__setattr__(self, f.name, f.default)
        for name in MOTION_REQUIRED[kind]:
            if getattr(self, name) is None:
                _fail(f"{w}.{name}", None, f"required for a {kind!r} motion (its keys: "
                                           f"{', '.join(keys)})")
        for name in ("radius", "half_width", "speed"):
            if name in keys:
                object.__setattr__(self, name, _finite(f"{w}.{name}", getattr(self, name),
                                                       low=0.0, low_open=True))
        for name in ("phase", "angle", "spin"):
            if name in keys:
                object.__setattr__(self, name, _finite(f"{w}.{name}", getattr(self, name)))
        if "rate" in keys:
            object.__setattr__(self, "rate", _finite(f"{w}.rate", self.rate))
            if self.rate == 0.0:
                _fail(f"{w}.rate", self.rate, "must be non-zero (its sign sets the direction)")
        if kind == "waypoints":
            object.__setattr__(self, "points", _pairs(f"{w}.points", self.points, 3))
            if not isinstance(self.closed, bool):
                _fail(f"{w}.closed", self.closed, f"must be true or false (got "
                                                  f"{_kind(self.closed)})")
        if kind == "linear":
            object.__setattr__(self, "velocity", _vector(f"{w}.velocity", self.velocity, 2))
        self.build()    # a spline that cannot be built: one line naming the field

    def build(self):
        """The :class:`planner.motion.RegionMotion`."""
        from .motion import RegionMotion

        k, s = self.kind, self.spin
        if k == "circle":
            build = lambda: RegionMotion.circle(self.radius, self.rate, self.phase, s)  # noqa
        elif k == "lemniscate":
            build = lambda: RegionMotion.lemniscate(self.half_width, self.rate,  # noqa: E731
                                                    self.phase, self.angle, s)
        elif k == "waypoints":
            build = lambda: RegionMotion.waypoints(self.points, self.speed,  # noqa: E731
                                                   self.closed, s)
        else:
            build = lambda: RegionMotion.linear(self.velocity, s)  # noqa: E731
        return _shape("region.motion", build)

    def as_dict(self) -> dict:
        """The keys of its kind, as the TOML writes them."""
        return {"kind": self.kind, **{k: _plain(getattr(self, k)) for k in MOTION_KEYS[self.kind]}}

    def __repr__(self) -> str:
        keys = ", ".join(f"{k}={getattr(self, k)!r}" for k in MOTION_KEYS[self.kind])
        return f"Motion(kind={self.kind!r}, {keys})"


def _motion(value: Any):
    """``Region.motion`` from a TOML table (its keys checked), a :class:`Motion` or ``None``."""
    if value is None or isinstance(value, Motion):
        return value
    if not isinstance(value, dict):
        _fail("region.motion", value, "must be a table ([region.motion], or motion = {kind = "
                                      "..., ...}) of a motion kind and its keys")
    names = [f.name for f in fields(Motion)]
    for key in value:
        if key not in names:
            _fail(f"region.motion.{key}", value[key], "unknown key" + _hint(key, names)
                  + f" (allowed: {', '.join(names)})")
    kind = value.get("kind", Motion.kind)
    if isinstance(kind, str) and kind in MOTION_KEYS:
        _kind_keys("region.motion", MOTION_KEYS, kind, value)
    try:
        return Motion(**value)
    except TypeError as exc:  # pragma: no cover - every key is checked above
        raise ScenarioError(f"region.motion: {exc}") from None


@dataclass(frozen=True)
class Region:
    """One feedback region: a disk, an ellipse, a (rounded) rectangle or a convex polygon.

    ``F`` is this region, or the union of the scenario's ``[[regions]]`` (disjoint).

    Attributes
    ----------
    kind : {"disk", "ellipse", "rectangle", "polygon"}
    center : (x, y)
        Disk, ellipse, rectangle.
    radius : float
        Disk.
    semi_axes : (a, b)
        Ellipse.
    size : (width, height)
        Rectangle: of the whole (rounded) shape.
    angle : float
        Ellipse, rectangle: rotation, rad, counter-clockwise.
    vertices : list of (x, y)
        Polygon: convex, either orientation, at least 3.
    corner_radius : float
        Rectangle, polygon: each corner replaced by an arc of this radius tangent to both edges.
    motion : Motion or None
        Every kind: the region's known rigid motion (``[region.motion]``); ``None``: static.

    Keys of another kind are refused when given (:data:`REGION_KEYS`); the object keeps its
    kind's keys only (the others at their defaults).
    """

    kind: str = "disk"
    center: tuple[float, float] = (0.0, 0.0)
    radius: float = 1.0
    semi_axes: tuple[float, float] = (1.0, 1.0)
    size: tuple[float, float] = (2.0, 2.0)
    angle: float = 0.0
    vertices: tuple = ()
    corner_radius: float = 0.0
    motion: Motion | None = None

    def __post_init__(self):
        kind = _choice("region.kind", self.kind, tuple(REGION_KEYS))
        keys = REGION_KEYS[kind]
        object.__setattr__(self, "motion", _motion(self.motion))
        for f in fields(self):          # the other kinds' keys at their defaults
            if f.name not in ("kind", "motion") and f.name not in keys:
                object.__setattr__(self, f.name, f.default)
        if "center" in keys:
            object.__setattr__(self, "center", _vector("region.center", self.center, 2))
        if kind == "disk":
            object.__setattr__(self, "radius", _finite("region.radius", self.radius, low=0.0,
                                                       low_open=True))
        if kind == "ellipse":
            axes = _vector("region.semi_axes", self.semi_axes, 2)
            for i, v in enumerate(axes):
                if v <= 0:
                    _fail(f"region.semi_axes[{i}]", v, "must be > 0")
            object.__setattr__(self, "semi_axes", axes)
        if kind == "rectangle":
            size = _vector("region.size", self.size, 2)
            for i, v in enumerate(size):
                if v <= 0:
                    _fail(f"region.size[{i}]", v, "must be > 0")
            object.__setattr__(self, "size", size)
        if "angle" in keys:
            object.__setattr__(self, "angle", _finite("region.angle", self.angle))
        if kind == "polygon":
            object.__setattr__(self, "vertices", _pairs("region.vertices", self.vertices, 3))
        if "corner_radius" in keys:
            object.__setattr__(self, "corner_radius", _finite("region.corner_radius",
                                                              self.corner_radius, low=0.0))
        self.shape()    # convexity, corner radius, ...: one line naming the field

    def shape(self):
        """The region object (:mod:`planner.regions`)."""
        from . import regions

        k = self.kind
        if k == "disk":
            build = lambda: regions.Disk(self.center, self.radius)  # noqa: E731
        elif k == "ellipse":
            build = lambda: regions.Ellipse(self.center, self.semi_axes, self.angle)  # noqa
        elif k == "rectangle":
            build = lambda: regions.Rectangle(self.center, self.size, self.angle,  # noqa
                                              self.corner_radius)
        else:
            build = lambda: regions.Polygon(self.vertices, self.corner_radius)  # noqa: E731
        return _shape("region", build)

    def moving(self):
        """The :class:`planner.motion.MovingRegion` of a region with a motion, else ``None``."""
        from .motion import MovingRegion

        return None if self.motion is None else MovingRegion(self.shape(), self.motion.build())

    def as_dict(self) -> dict:
        """The keys of its kind, as the TOML writes them (the motion is its own table)."""
        return {"kind": self.kind, **{k: _plain(getattr(self, k)) for k in REGION_KEYS[self.kind]}}

    def __repr__(self) -> str:
        """The keys of its kind only (and the motion, when it has one).

        Examples
        --------
        >>> Region(kind="ellipse", semi_axes=(1.2, 0.8), angle=0.5)
        Region(kind='ellipse', center=(0.0, 0.0), semi_axes=(1.2, 0.8), angle=0.5)
        """
        keys = ", ".join(f"{k}={getattr(self, k)!r}" for k in REGION_KEYS[self.kind])
        motion = "" if self.motion is None else f", motion={self.motion!r}"
        return f"Region(kind={self.kind!r}, {keys}{motion})"


@dataclass(frozen=True)
class PathSpec:
    """The desired path ``x_d`` with its timing law ``g(t)``.

    Attributes
    ----------
    kind : {"circle", "lemniscate", "waypoints"}
        A circle at a constant angular rate; a lemniscate of Bernoulli,
        ``s = phase + rate t``, ``g = center + Rot(angle) [a cos s, a sin s cos s]/(1 + sin^2 s)``;
        a C2 cubic spline through waypoints (chord-length parametrised, periodic when closed,
        not-a-knot ends when open) followed at constant speed from the first point.
    center : (x, y)
        Circle, lemniscate.
    radius : float
        Circle (m).
    rate : float
        Circle: angular rate (rad/s); lemniscate: rate of its parameter (rad/s). The sign gives
        the direction.
    phase : float
        Circle: polar angle of ``g(0)``; lemniscate: its parameter at ``t = 0`` (rad).
    half_width : float
        Lemniscate: ``a``, half its width (m).
    angle : float
        Lemniscate: rotation (rad, counter-clockwise).
    points : list of (x, y)
        Waypoints, at least 3, no two consecutive ones equal.
    speed : float
        Waypoints: the constant speed (m/s).
    closed : bool
        Waypoints: a closed route (followed lap after lap) or an open one (followed once: the
        mission may not be longer).
    others : "polar-angle", "heading" or list of float
        The non-position components of ``g(t)``: the polar angle of ``g(t)`` about the circle's
        centre (circle only, one component; the heading of the paper's simulation), the path's
        tangent angle (``heading``, continuous; one component), or constants.
    frame : {"world", "region"}
        The frame the path is written in: the world, or the frame of the one moving region
        (``g_world(t) = o + c(t) + R(theta(t)) (g(t) - o)``, :class:`planner.motion.CarriedPath`).
    """

    kind: str = "circle"
    center: tuple[float, float] = (0.0, 0.0)
    radius: float = 2.0
    rate: float = math.pi / 5
    phase: float = 0.0
    half_width: float = 2.0
    angle: float = 0.0
    points: tuple = ()
    speed: float = 1.0
    closed: bool = True
    others: Any = "polar-angle"
    frame: str = "world"

    def __post_init__(self):
        kind = _choice("path.kind", self.kind, tuple(PATH_KEYS))
        keys = PATH_KEYS[kind]
        for f in fields(self):
            if f.name not in ("kind", "frame") and f.name not in keys:
                object.__setattr__(self, f.name, f.default)
        if "center" in keys:
            object.__setattr__(self, "center", _vector("path.center", self.center, 2))
        if kind == "circle":
            object.__setattr__(self, "radius", _finite("path.radius", self.radius, low=0.0,
                                                       low_open=True))
        if "rate" in keys:
            object.__setattr__(self, "rate", _finite("path.rate", self.rate))
            if self.rate == 0.0:
                _fail("path.rate", self.rate, "must be non-zero")
            object.__setattr__(self, "phase", _finite("path.phase", self.phase))
        if kind == "lemniscate":
            object.__setattr__(self, "half_width", _finite("path.half_width", self.half_width,
                                                           low=0.0, low_open=True))
            object.__setattr__(self, "angle", _finite("path.angle", self.angle))
        if kind == "waypoints":
            object.__setattr__(self, "points", _pairs("path.points", self.points, 3))
            object.__setattr__(self, "speed", _finite("path.speed", self.speed, low=0.0,
                                                      low_open=True))
            if not isinstance(self.closed, bool):
                _fail("path.closed", self.closed, f"must be true or false (got "
                                                  f"{_kind(self.closed)})")
        if isinstance(self.others, str):
            _choice("path.others", self.others, ("polar-angle", "heading"))
            if self.others == "polar-angle" and kind != "circle":
                _fail("path.others", self.others, f"'polar-angle' is the polar angle about a "
                                                  f"circle's centre: for a {kind} path use "
                                                  f"'heading' or constants")
        else:
            object.__setattr__(self, "others", _vector("path.others", self.others))
        _choice("path.frame", self.frame, ("world", "region"))
        if self.frame == "region" and self.others == "polar-angle":
            _fail("path.others", self.others, "'polar-angle' is about a circle's centre in the "
                                              "world: with path.frame = 'region' use 'heading' "
                                              "or constants")
        self.shape()

    def shape(self):
        """The path object (:mod:`planner.paths`)."""
        from . import paths

        k = self.kind
        if k == "circle":
            build = lambda: paths.CirclePath(self.center, self.radius, self.rate,  # noqa: E731
                                             self.phase)
        elif k == "lemniscate":
            build = lambda: paths.Lemniscate(self.center, self.half_width, self.rate,  # noqa
                                             self.phase, self.angle)
        else:
            build = lambda: paths.WaypointRoute(self.points, self.speed, self.closed)  # noqa
        return _shape("path", build)

    def as_dict(self) -> dict:
        """The keys of its kind and the frame, as the TOML writes them."""
        return {"kind": self.kind, **{k: _plain(getattr(self, k)) for k in PATH_KEYS[self.kind]},
                "frame": self.frame}

    def __repr__(self) -> str:
        """The keys of its kind only (and the frame when it is the region's)."""
        keys = ", ".join(f"{k}={getattr(self, k)!r}" for k in PATH_KEYS[self.kind]
                         + (("frame",) if self.frame != "world" else ()))
        return f"PathSpec(kind={self.kind!r}, {keys})"


def _plain(v):
    """Tuples as lists (TOML arrays)."""
    if isinstance(v, tuple):
        return [_plain(x) for x in v]
    return v


@dataclass(frozen=True)
class Limits:
    """Optional limits on the reference's speed and acceleration (position components)."""

    speed: float | None = None
    accel: float | None = None

    def __post_init__(self):
        for name in ("speed", "accel"):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, _finite(f"limits.{name}", v, low=0.0,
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
        p = _vector("design.partition", self.partition, 3)
        if any(w <= 0 for w in (p[0], p[2])) or p[1] < 0:
            _fail("design.partition", list(p), "p1, p3 must be > 0 and p2 >= 0")
        if abs(sum(p) - 1.0) > 1e-9:
            _fail("design.partition", list(p), f"weights must sum to 1 (they sum to {sum(p):g})")
        object.__setattr__(self, "partition", p)
        object.__setattr__(self, "cushion", _finite("design.cushion", self.cushion, low=0.0,
                                                    low_open=True))
        object.__setattr__(self, "alpha", _finite("design.alpha", self.alpha, low=0.0,
                                                  low_open=True))
        if self.alpha > MAX_STABLE_S:
            _fail("design.alpha", self.alpha, f"must be <= {MAX_STABLE_S:g} s (the longest "
                                              f"stable phase the NLP plans)")
        object.__setattr__(self, "exit_depth", _finite("design.exit_depth", self.exit_depth,
                                                       low=0.0))
        if self.v_cross is not None:
            object.__setattr__(self, "v_cross", _finite("design.v_cross", self.v_cross, low=0.0))
        for name, hi in (("cycles", 200), ("horizon", 5)):
            _integer(f"design.{name}", getattr(self, name), 1, hi)
        object.__setattr__(self, "tolerance", _finite("design.tolerance", self.tolerance,
                                                      low=0.0, low_open=True, high=100.0))
        _choice("design.objective", self.objective, ("on-path", "tracked"))
        _choice("design.error_model", self.error_model, ("learned", "worst-case"))
        object.__setattr__(self, "error_margin", _finite("design.error_margin",
                                                         self.error_margin, low=0.0, high=10.0))
        object.__setattr__(self, "error_forgetting", _finite(
            "design.error_forgetting", self.error_forgetting, low=0.0, low_open=True, high=1.0))
        object.__setattr__(self, "anchor_smoothing", _finite(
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
        object.__setattr__(self, "duration", _finite("simulation.duration", self.duration,
                                                     low=0.0, low_open=True))
        object.__setattr__(self, "dt", _finite("simulation.dt", self.dt, low=0.0, low_open=True,
                                               high=0.05))
        steps = self.duration / self.dt
        if steps > MAX_STEPS:
            _fail("simulation.dt", self.dt,
                  f"with simulation.duration = {self.duration:g} s gives {steps:.3g} steps per run;"
                  f" at most {MAX_STEPS:.0e} steps are allowed (enlarge dt or shorten the "
                  f"duration)")
        if steps < 10:
            _fail("simulation.duration", self.duration,
                  f"must be at least 10 steps of simulation.dt = {self.dt:g} s "
                  f"(at least {10 * self.dt:g} s)")
        _integer("simulation.seed", self.seed, 0, 2 ** 32 - 1)
        _integer("simulation.runs", self.runs, 1, 10000)


_SECTIONS = {
    "system": System,
    "disturbance": Disturbance,
    "gains": Gains,
    "bounds": Bounds,
    "region": Region,
    "path": PathSpec,
    "limits": Limits,
    "design": DesignSettings,
    "simulation": Simulation,
}


@dataclass(frozen=True)
class Scenario:
    """One planning problem: the system, its feedback region, the path and the settings.

    Every field is checked when built (type, range, finiteness, magnitude at most
    ``MAX_MAGNITUDE``), then the conditions across sections: ``k2 > c``; the path entirely
    outside ``F``; the initial state inside ``F``; the cushion and the exit depth inside ``F``;
    limits above what the path itself needs, ``v_cross`` below the speed limit; ``others``
    filling ``dim - 2`` components; a uniform disturbance within an explicit ``bound``; the
    Appendix bound only for zero drift; the high-gain floor below ``V_T`` (tight bounds);
    ``gain x dt <= MAX_GAIN_STEP``, ``|rate| x dt <= MAX_PATH_STEP``, ``alpha`` shorter than the
    mission. With a moving region (``[region.motion]``) these are checked against ``F(t)``
    over the whole mission, with a margin that no crossing between samples escapes, and so is
    the union's disjointness; limits that are set must exceed the region's own speed and
    acceleration. Failures raise :class:`ScenarioError` with one line: the field, its value,
    what is allowed.

    Its fields are the TOML's sections. ``region`` is a :class:`Region` for a ``[region]``
    table and a tuple of them for ``[[regions]]`` tables, as the file has it; :attr:`regions`
    is always a tuple, and ``shapes.region`` the region object of ``F`` either way.

    Examples
    --------
    >>> sc = BUILTIN_SCENARIOS["paper-simulation"]()
    >>> round(sc.dbar, 4), sc.lipschitz
    (0.1039, 0.5)
    """

    name: str = "custom"
    system: System = field(default_factory=System)
    disturbance: Disturbance = field(default_factory=Disturbance)
    gains: Gains = field(default_factory=Gains)
    bounds: Bounds = field(default_factory=Bounds)
    region: Region | tuple = field(default_factory=Region)
    path: PathSpec = field(default_factory=PathSpec)
    limits: Limits = field(default_factory=Limits)
    design: DesignSettings = field(default_factory=DesignSettings)
    simulation: Simulation = field(default_factory=Simulation)

    def __post_init__(self):
        if (not isinstance(self.name, str) or not self.name or len(self.name) > 100
                or not self.name.isprintable()):
            _fail("name", self.name, "must be a non-empty one-line string of at most 100 "
                                     "printable characters")
        for name, cls in _SECTIONS.items():
            value = getattr(self, name)
            if name == "region" and isinstance(value, tuple) and value and all(
                    isinstance(r, Region) for r in value):
                continue   # [[regions]]: F is their union
            if not isinstance(value, cls):
                _fail(name, value, f"must be a {cls.__name__} (build scenarios from dicts with "
                                   f"scenario_from_dict)")
        object.__setattr__(self, "_shapes", _geometry(self))
        object.__setattr__(self, "_constants", _drift_constants(self))
        self._check_cross_fields()

    def __repr__(self) -> str:
        """One line: the name, ``F``, the path and the bounds (``scenario_to_toml`` has all).

        Examples
        --------
        >>> BUILTIN_SCENARIOS["two-zones"]()
        Scenario('two-zones': F = disk + ellipse, lemniscate path, V_M = 0.045, 30 s)
        """
        regions = " + ".join(r.kind + ("" if r.motion is None else f" on a {r.motion.kind}")
                             for r in self.regions)
        return (f"Scenario({self.name!r}: F = {regions}, {self.path.kind} path, V_M = "
                f"{self.bounds.V_M:g}, {self.simulation.duration:g} s)")

    @property
    def regions(self) -> tuple:
        """The regions whose union is ``F``, always a tuple (one for a ``[region]`` section;
        :attr:`region` mirrors the TOML: a :class:`Region`, or a tuple for
        ``[[regions]]``)."""
        return self.region if isinstance(self.region, tuple) else (self.region,)

    @property
    def shapes(self) -> Shapes:
        """The region and path objects, built once when the scenario was checked."""
        return self._shapes

    @property
    def dbar(self) -> float:
        """Euclidean disturbance bound."""
        return self.disturbance.dbar(self.system.dim)

    @property
    def lipschitz(self) -> float:
        """Lipschitz constant ``c`` of the drift (declared, closed form or estimated)."""
        return self._constants.c

    @property
    def one_sided(self) -> float:
        """One-sided Lipschitz constant ``mu`` of the drift (declared, closed form or
        estimated)."""
        return self._constants.mu

    @property
    def constants(self) -> "DriftConstants":
        """``c`` and ``mu`` with where each comes from."""
        return self._constants

    def replace(self, changes: dict | None = None, /, **sections) -> Scenario:
        """A copy with whole sections, or single keys, replaced.

        A key is spelled ``"section.field"`` as in sweep files and in the errors (a mapping
        given first); as a keyword argument the dot is written ``__`` (``design__cushion``).
        Whole sections are keywords (``limits=Limits(3.0, None)``).

        Examples
        --------
        >>> sc = BUILTIN_SCENARIOS["paper-simulation"]()
        >>> sc.replace({"design.cushion": 0.5}).design.cushion
        0.5
        >>> sc.replace(limits__speed=3.0).limits.speed
        3.0
        >>> BUILTIN_SCENARIOS["carrier"]().replace({"region.motion.rate": 0.1}).region.motion.rate
        0.1
        >>> try:
        ...     sc.replace({"design.cushon": 0.5})
        ... except ScenarioError as exc:
        ...     print(exc)
        design.cushon = 0.5: unknown key of [design]; did you mean 'cushion'?
        """
        given = {}
        for key, value in {**(changes or {}), **sections}.items():
            dotted = str(key).replace("__", ".", 1) if "." not in str(key) else str(key)
            if dotted in given:
                _fail(dotted, value, "given twice (as section.field and section__field)")
            given[dotted] = value
        for key, value in given.items():
            sec, _, name = key.partition(".")
            if sec not in _SECTIONS:
                _fail(key, value, "unknown section" + _hint(sec, list(_SECTIONS)))
            names = [f.name for f in fields(_SECTIONS[sec])]
            if sec == "region" and name.startswith("motion."):
                sub, motion_names = name[len("motion."):], [f.name for f in fields(Motion)]
                if sub not in motion_names:
                    _fail(key, value, "unknown key of [region.motion]" + _hint(sub, motion_names))
                if isinstance(self.region, tuple):
                    _fail(key, value, "the scenario has several [[regions]]: replace the "
                                      "region section whole (region = (Region(...), ...))")
                continue
            if name and name not in names:
                _fail(key, value, f"unknown key of [{sec}]" + _hint(name, names))
        direct = {k: v for k, v in given.items() if "." not in k}
        changes_by: dict = {}  # every field of a section at once: the checks see them together
        for key, value in given.items():
            if "." in key:
                sec, name = key.split(".", 1)
                changes_by.setdefault(sec, {})[name] = value
        for sec, kw in changes_by.items():
            current = direct.get(sec, getattr(self, sec))
            sub = {k[len("motion."):]: kw.pop(k) for k in list(kw) if k.startswith("motion.")}
            if sub:   # region.motion.rate: the motion's other keys kept
                was = _motion(kw.get("motion", current.motion))
                kw["motion"] = Motion(**sub) if was is None else dataclasses.replace(was, **sub)
            direct[sec] = dataclasses.replace(current, **kw)
        return dataclasses.replace(self, **direct)

    def _check_region_speed(self):
        """The reference rides in a moving ``F`` in its stable phases: limits set must exceed
        the speed and acceleration bounds of the region's points (``max |c'| + |spin| r``,
        ``max |c''| + spin^2 r``, ``r`` the farthest corner of the member's bounding box)."""
        members = [m for m in self._shapes.region.members if m.motion.carrier is not None
                   or any(m.motion.velocity) or m.motion.spin]
        for name, limit, bound, unit in (("speed", self.limits.speed, _member_speed, "m/s"),
                                         ("accel", self.limits.accel, _member_accel,
                                          "m/s^2")):
            if limit is None or not members:
                continue
            top, m = max((bound(m), m) for m in members)
            if limit <= top:
                what, rule = (("move", "|c'| + |spin| r") if name == "speed"
                              else ("accelerate", "|c''| + spin^2 r"))
                _fail(f"limits.{name}", limit,
                      f"the moving region's points {what} at up to {top:.4g} {unit} ({rule}, "
                      f"r = {_extent(m):.4g} m its extent) and the reference rides in it in "
                      f"its stable phases: the limit must exceed that")

    def _check_cross_fields(self):
        sy, g, b, p, d = self.system, self.gains, self.bounds, self.path, self.design
        c = self.lipschitz
        if g.k2 <= c:
            _fail("gains.k2", g.k2, f"must exceed the Lipschitz constant c = {c:g}")
        self.disturbance._check_dim(sy.dim)
        h = self.simulation.dt
        rates = [("gains.k1", g.k1, "k1"), ("gains.k2", g.k2, "k2")]
        if g.observer == "high-gain":
            rates.append(("gains.eps", g.k2 + self.dbar ** 2 / g.eps, "(k2 + dbar^2/eps)"))
        for name, rate, what in rates:
            if rate * h > MAX_GAIN_STEP:
                _fail(name, getattr(g, name[6:]),
                      f"{what} x simulation.dt = {rate:g} x {h:g} s = {rate * h:.3g}; at most "
                      f"{MAX_GAIN_STEP:g} is allowed (the fixed-step loop diverges from 2): "
                      f"lower the gain or simulation.dt")
        turn = self._shapes.max_turn_rate * h
        if turn > MAX_PATH_STEP:
            if p.kind == "circle":
                _fail("path.rate", p.rate, f"turns {turn:.3g} rad per simulation step (dt = "
                                           f"{h:g} s); at most {MAX_PATH_STEP:g} rad is allowed")
            raise ScenarioError(f"path: turns up to {turn:.3g} rad per simulation step (dt = "
                                f"{h:g} s); at most {MAX_PATH_STEP:g} rad is allowed: a slower "
                                f"path or a smaller simulation.dt")
        own = getattr(self._shapes.path, "path", self._shapes.path)   # a carried path's own
        if not own.closed and self.simulation.duration > own.duration:
            _fail("simulation.duration", self.simulation.duration,
                  f"the open route is followed once and takes {own.duration:.6g} "
                  f"s: at most that (or close the route: path.closed = true)")
        if d.alpha >= self.simulation.duration:
            _fail("design.alpha", d.alpha, f"must be < simulation.duration = "
                                           f"{self.simulation.duration:g} s")
        if b.method == "single-integrator" and sy.drift != "zero":
            _fail("bounds.method", b.method, "the Appendix bound needs system.drift = 'zero'")
        n_other = sy.dim - 2
        if isinstance(p.others, str):
            if n_other != 1:
                _fail("path.others", p.others,
                      f"{p.others!r} fills one component, and system.dim = {sy.dim} leaves "
                      f"{n_other} besides the position: give a list of {n_other} constants")
        elif len(p.others) != n_other:
            _fail("path.others", list(p.others), f"must have {n_other} entries (dim - 2)")
        clear = self._shapes.clearance
        moving = self._shapes.moving
        if clear <= 0:
            k = int(np.argmax(self._shapes.distances <= 0))
            tk, gk = self._shapes.samples[0][k], self._shapes.samples[1][k]
            raise ScenarioError(f"path: enters F at t = {tk:.3f} s, at ({gk[0]:.3f}, "
                                f"{gk[1]:.3f}), and goes {-clear:.3g} m deep: the path must lie "
                                f"entirely outside F" + (" at every time" if moving else ""))
        if moving and self._shapes.clearance_bound <= 0:
            k = int(np.argmin(self._shapes.distances))
            tk, gk = self._shapes.samples[0][k], self._shapes.samples[1][k]
            raise ScenarioError(f"path: comes within {clear:.3g} m of the moving F at t = "
                                f"{tk:.3f} s, at ({gk[0]:.3f}, {gk[1]:.3f}): it may enter F "
                                f"between the samples; keep it farther from F")
        region, path = self._shapes.region, self._shapes.path
        reach = min(_still(m).max_depth for m in region.members)
        if d.cushion > reach:
            _fail("design.cushion", d.cushion,
                  f"the cushion point must lie inside F: at most {reach:g} m, the depth of "
                  f"{'the shallowest region' if len(region.members) > 1 else 'F'}'s deepest "
                  f"point")
        if d.exit_depth >= reach:
            _fail("design.exit_depth", d.exit_depth, f"must be < {reach:g} m, the depth of "
                                                     f"F's deepest point")
        ts, gp, gv, ga = self._shapes.samples
        foot, normal = _anchors(region, gp, gv, ga, ts if moving else None)
        for name, depth in (("design.cushion", d.cushion), ("design.exit_depth", d.exit_depth)):
            pts = foot + depth * normal
            out = (region.signed_distance(pts, ts) if moving
                   else region.signed_distance(pts)) > 1e-9
            if np.any(out):
                k = int(np.argmax(out))
                _fail(name, depth, f"the point {depth:g} m deep along the inward normal leaves "
                                   f"F at t = {ts[k]:.3f} s (at ({pts[k, 0]:.3f}, "
                                   f"{pts[k, 1]:.3f})): lower it")
        if self.limits.speed is not None and self.limits.speed <= path.peak_speed:
            _fail("limits.speed", self.limits.speed,
                  f"the path itself moves at {path.peak_speed:g} m/s: the limit must exceed it")
        if (d.v_cross is not None and self.limits.speed is not None
                and d.v_cross >= self.limits.speed):
            _fail("design.v_cross", d.v_cross,
                  f"must be < limits.speed = {self.limits.speed:g} (a normal speed within it)")
        if self.limits.accel is not None and self.limits.accel <= path.peak_accel:
            _fail("limits.accel", self.limits.accel,
                  f"the path itself accelerates at {path.peak_accel:g} m/s^2: the limit must "
                  f"exceed it")
        pos0 = np.array([sy.x0[i] for i in sy.position])
        if float(region.signed_distance(pos0, 0.0) if moving
                 else region.signed_distance(pos0)) >= 0:
            _fail("system.x0", list(sy.x0), "the initial state must lie inside F (Assumption 1)"
                  + (" at t = 0" if moving else ""))
        if moving:
            self._check_region_speed()
        if g.observer == "high-gain" and b.method == "tight":
            rate = self.one_sided if b.growth == "one-sided" else c   # BoundModel.inside_mu
            lam = g.k2 - rate + self.dbar ** 2 / g.eps
            floor = self.dbar / lam
            if floor ** 2 / 2 >= b.V_T:
                _fail("bounds.V_T", b.V_T,
                      f"the high-gain observer only guarantees ||e2|| -> {floor:.4g}: "
                      f"V_T must exceed {floor ** 2 / 2:.4g}")


@dataclass(frozen=True)
class Shapes:
    """A scenario's region and path objects, built once when it is checked.

    Attributes
    ----------
    region : a region of :mod:`planner.regions` (a ``Union`` for several)
    path : a path of :mod:`planner.paths`
    samples : (t, g, g', g'')
        The path sampled over one lap (or the whole open route); for a moving region over the
        whole mission, every ``h`` with ``L h / 2 <= MOVING_RESOLUTION``
        (:func:`_moving_geometry`).
    distances : array
        The signed distance of each sample to ``F`` (to ``F(t_k)`` for a moving region).
    clearance : float
        The least distance from the path to ``F`` (m): exact for a circle and a disk, else the
        least over the samples.
    max_turn_rate : float
        The largest rate at which the path's direction turns (rad/s).
    horizon : float or None
        A moving region's (:attr:`moving`): the samples then span ``[0, horizon]``, the
        simulation's duration, and ``distances`` are ``sd(g(t_k), t_k)`` at their times;
        ``None`` for a static region.
    clearance_bound : float or None
        A moving region's: a lower bound on ``sd(g(t), t)`` over the whole horizon, between
        the samples too (:func:`sampled_lower_bound`); ``None`` for a static region.

    Examples
    --------
    >>> sh = BUILTIN_SCENARIOS["carrier"]().shapes
    >>> sh.moving, sh.horizon, round(sh.clearance, 6), sh.clearance_bound > 0.99
    (True, 30.0, 1.0, True)
    """

    region: object
    path: object
    samples: tuple
    distances: np.ndarray
    clearance: float
    max_turn_rate: float
    horizon: float | None = None
    clearance_bound: float | None = None

    @property
    def moving(self) -> bool:
        """Some region has a motion: ``region`` is a ``MovingRegion`` or a ``MovingUnion``
        (:mod:`planner.motion`), whose every query takes the time."""
        return self.horizon is not None


def _still(member):
    """The static region of a moving member (its shape in its own frame), else the member."""
    return member.region if hasattr(member, "motion") else member


def _anchors(region, g, gd, gdd, t=None):
    """The closest boundary points of ``F`` (``F(t)`` at the times ``t``) to the moving point
    ``g`` and the inward normals there, ``(N, 2)`` each; a union's from its nearest member."""
    if t is None:
        frame = region.boundary_frame(g, gd, gdd)
        return frame.point, frame.normal
    frames = [m.boundary_frame(g, gd, gdd, t) for m in region.members]
    if len(frames) == 1:
        return frames[0].point, frames[0].normal
    k = np.asarray(region.nearest(g, t))
    pick = lambda name: np.stack([getattr(f, name) for f in frames])[k, np.arange(k.size)]  # noqa
    return pick("point"), pick("normal")


PATH_SAMPLES = 4000
"""Samples of the path (one lap or the whole route) behind the geometric checks."""


def _geometry(sc) -> Shapes:
    """Build and sample the scenario's region and path."""
    from . import regions

    specs = sc.regions
    members = [r.shape() for r in specs]
    if any(r.motion is not None for r in specs):
        return _moving_geometry(sc, members)
    if sc.path.frame == "region":
        _fail("path.frame", sc.path.frame, "a path in the frame of the one moving region, but "
                                           "no region has a motion ([region.motion]): use "
                                           "frame = 'world'")
    if len(members) == 1:
        region = members[0]
    else:
        region = _shape("regions", lambda: regions.Union(tuple(members)))
    path = sc.path.shape()
    lap = path.period if path.closed else path.duration
    t = np.linspace(0.0, lap, PATH_SAMPLES + 1)
    g, gd, gdd = path.state(t)
    dist = region.signed_distance(g)
    clear = float(dist.min())
    if isinstance(region, regions.Disk) and sc.path.kind == "circle" and clear > 0:
        gap = math.dist(sc.path.center, region.center)
        clear = abs(gap - sc.path.radius) - region.radius
    turn = (abs(sc.path.rate) if sc.path.kind == "circle"
            else float(np.max(np.abs(path.heading_rate(t)))))
    return Shapes(region, path, (t, g, gd, gdd), dist, clear, turn)


MOVING_RESOLUTION = 1e-3
"""Largest drop (m) of the path's distance to a moving ``F`` between two samples: it sets the
time step of the samples (:func:`sampled_lower_bound`)."""

UNION_RESOLUTION = 1e-2
"""Largest drop (m) of the gap between two moving members between two samples in time, and the
spacing of the boundary points that sample it."""

MAX_MOVING_SAMPLES = 400_000
"""At most this many times sample the path against a moving region (a coarser step then
widens the margin of :func:`sampled_lower_bound`, it never hides a crossing)."""


def sampled_lower_bound(values: np.ndarray, step: float, lipschitz: float) -> float:
    """A lower bound on ``f`` over ``[t_0, t_N]`` from its samples every ``step``, when ``f``
    changes at most at ``lipschitz`` per second: between ``t_k`` and ``t_k+1``, ``f(t) >=
    max(f_k - L (t - t_k), f_k+1 - L (t_k+1 - t)) >= (f_k + f_k+1 - L step) / 2``.

    Examples
    --------
    >>> sampled_lower_bound(np.array([1.0, 1.0, 3.0]), 0.5, 2.0)
    0.5
    >>> sampled_lower_bound(np.abs(np.linspace(-1, 1, 3)), 1.0, 1.0)   # |t| on [-1, 1]: 0
    0.0
    """
    v = np.asarray(values, float)
    if v.size == 1:
        return float(v[0])
    return float(np.min(0.5 * (v[:-1] + v[1:] - lipschitz * step)))


def _extent(member) -> float:
    """An upper bound on the distance of a point of a moving member's ``F0`` from its centre
    ``o`` (m): a disk's radius, an ellipse's larger semi-axis, and for a (rounded) polygon the
    farthest vertex of the sharp polygon (the rounded one lies inside it, and a distance is
    largest over a convex polygon at a vertex).

    Examples
    --------
    >>> from planner.motion import MovingRegion, RegionMotion
    >>> from planner.regions import Disk, Rectangle
    >>> still = RegionMotion.linear((0.0, 0.0))
    >>> _extent(MovingRegion(Disk((1.0, 0.0), 0.5), still))
    0.5
    >>> _extent(MovingRegion(Rectangle((1.0, 0.0), (2.0, 2.0), corner_radius=0.5), still))
    1.4142135623730951
    """
    from .regions import Disk, Ellipse, Rectangle

    r = member.region
    if isinstance(r, Disk):
        return float(r.radius)
    if isinstance(r, Ellipse):
        return float(max(r.semi_axes))
    V = np.asarray((r.as_polygon() if isinstance(r, Rectangle) else r).vertices, float)
    return float(np.max(np.hypot(*(V - np.asarray(member.centre)).T)))


def _member_speed(member) -> float:
    """An upper bound on the speed of a moving member's points: ``max |c'| + |spin| extent``."""
    return float(member.motion.peak_speed(_extent(member)))


def _member_accel(member) -> float:
    """An upper bound on the acceleration of its points: ``max |c''| + spin^2 extent``."""
    return float(member.motion.peak_accel(_extent(member)))


def _moving_geometry(sc, members) -> Shapes:
    """A moving ``F`` (``planner.motion.moving_region``) and the path sampled over the mission.

    The path's distance ``s(t) = sd(g(t), t)`` changes at most at ``L = max |g'| + max_i V_i``,
    ``V_i`` the speed bound of member ``i``'s points (:func:`_member_speed`): at a fixed point
    ``d sd/dt = -v_n(b)``, the outward normal velocity of the boundary at the closest point
    ``b`` (a rotation's part along ``p - b`` is tangent), and ``sd`` is 1-Lipschitz in the point.
    Sampled every ``h <= 2 MOVING_RESOLUTION / L``, ``s(t) >= (s_k + s_k+1 - L h)/2``
    (:func:`sampled_lower_bound`), so the path stays outside ``F`` at every time when that
    bound is positive: a crossing between samples cannot be missed.
    """
    from .motion import CarriedPath, moving_region

    specs = sc.regions
    region = moving_region(members, [None if r.motion is None else r.motion.build()
                                     for r in specs])
    movers = [m for m, r in zip(region.members, specs) if r.motion is not None]
    if len(region.members) > 1:
        _union_in_time(region, sc.simulation.duration)
    base = sc.path.shape()
    T = sc.simulation.duration
    path = base
    if sc.path.frame == "region":
        if len(movers) > 1:
            _fail("path.frame", sc.path.frame,
                  f"a path in the frame of the one moving region, but {len(movers)} regions "
                  f"have a motion: write the path in the world (frame = 'world')")
        path = CarriedPath(base, movers[0], horizon=T)
    span = T if base.closed else min(T, base.duration)
    lip = float(path.peak_speed) + max(_member_speed(m) for m in region.members)
    n = int(min(max(math.ceil(span * lip / (2 * MOVING_RESOLUTION)), PATH_SAMPLES),
                MAX_MOVING_SAMPLES))
    t = np.linspace(0.0, span, n + 1)
    g, gd, gdd = path.state(t)
    dist = np.asarray(region.signed_distance(g, t), float)
    bound = sampled_lower_bound(dist, span / n, lip)
    if sc.path.frame == "region":
        turn = float(np.max(np.abs(path.heading_rate(t))))
    elif sc.path.kind == "circle":
        turn = abs(sc.path.rate)
    else:
        lap = base.period if base.closed else base.duration
        turn = float(np.max(np.abs(base.heading_rate(np.linspace(0.0, lap,
                                                                 PATH_SAMPLES + 1)))))
    return Shapes(region, path, (t, g, gd, gdd), dist, float(dist.min()), turn, span, bound)


def _outline(member, res: float) -> np.ndarray:
    """Points of a member's ``F0`` outline at most ``res / 2`` apart: ``boundary_points`` with
    enough points that a curved part's chords are at most ``res / 2`` (``4 length / res``: an
    ellipse's perimeter is at least ``4 a``), each segment cut into equal pieces."""
    ring = np.asarray(member.region.boundary_points(400), float)
    length = float(np.sum(np.hypot(*np.diff(ring, axis=0).T)))
    ring = np.asarray(member.region.boundary_points(max(400, math.ceil(4 * length / res))),
                      float)
    seg = np.diff(ring, axis=0)
    pieces = np.maximum(1, np.ceil(np.hypot(*seg.T) / (0.5 * res))).astype(int)
    out = [ring[i] + np.outer(np.arange(k) / k, seg[i]) for i, k in enumerate(pieces)]
    return np.concatenate(out)


def _union_in_time(region, duration: float) -> None:
    """Refuse members of a moving union that overlap at some time of ``[0, duration]``.

    For convex members ``A``, ``B`` the gap ``min(min over dB of sd_A, min over dA of sd_B)``
    is their distance when disjoint and ``<= 0`` when they meet (one inside the other
    included). It changes at most at ``V_A + V_B`` (the members' speed bounds). Each boundary
    is sampled by its outline (``boundary_points``: on the boundary, curved parts by chords of
    at most ``s/2``, ``s = UNION_RESOLUTION``) cut into pieces of at most ``s/2``: the samples
    lie in the member (convexity), so a sample inside the other member is an overlap, and every
    boundary point is within ``s`` of a sample (on an edge ``s/4``; on an arc of chord
    ``c <= s/2`` and turn ``phi``, ``c / (2 cos(phi/2))``), so sampling raises the gap by at
    most ``s``. The pair is disjoint at every time when :func:`sampled_lower_bound` minus ``s``
    is positive.
    """
    from . import regions
    import itertools

    regs = region.members
    for i, j in itertools.combinations(range(len(regs)), 2):
        a, b = regs[i], regs[j]
        lip = _member_speed(a) + _member_speed(b)
        if lip == 0.0:
            try:
                regions.Union((a.region, b.region))
            except ValueError:
                raise ScenarioError(f"regions: regions {i} and {j} overlap") from None
            continue
        edges = [(_outline(m, UNION_RESOLUTION), None) for m in (a, b)]
        spacing = UNION_RESOLUTION
        n = int(min(max(math.ceil(duration * lip / (2 * UNION_RESOLUTION)), 200), 20000))
        t = np.linspace(0.0, duration, n + 1)
        gap = np.full(t.size, np.inf)
        where = np.zeros((t.size, 2))
        for (pts, _), own, other in ((edges[1], b, a), (edges[0], a, b)):
            for lo in range(0, t.size, 256):
                tt = t[lo:lo + 256, None] + np.zeros(len(pts))
                w = own.to_world(np.broadcast_to(pts, tt.shape + (2,)), tt)
                d = np.asarray(other.signed_distance(w, tt), float)
                k = np.argmin(d, axis=1)
                dk = d[np.arange(d.shape[0]), k]
                better = dk < gap[lo:lo + 256]
                gap[lo:lo + 256] = np.where(better, dk, gap[lo:lo + 256])
                where[lo:lo + 256][better] = w[np.arange(d.shape[0]), k][better]
        k = int(np.argmax(gap <= 0)) if np.any(gap <= 0) else int(np.argmin(gap))
        at = f"t = {t[k]:.3f} s, near ({where[k, 0] + 0.0:.3f}, {where[k, 1] + 0.0:.3f})"
        if gap[k] <= 0:     # the first sample where they meet
            raise ScenarioError(f"regions: regions {i} and {j} overlap at {at} (the members of "
                                f"F must stay disjoint at every time)")
        low = sampled_lower_bound(gap, duration / n, lip) - spacing
        if low <= 0:
            raise ScenarioError(f"regions: regions {i} and {j} come within {gap[k]:.3g} m of "
                                f"each other at {at}: they may meet between the samples "
                                f"(every {duration / n:.3g} s, the members moving at up to "
                                f"{lip:.3g} m/s together); keep them farther apart")


@dataclass(frozen=True)
class DriftConstants:
    """The drift's constants for the bounds.

    Attributes
    ----------
    c, mu : float
        Lipschitz and one-sided Lipschitz constants.
    c_source, mu_source : {"exact", "declared", "estimated"}
        Closed form (linear drift), declared and checked by sampling, or estimated by sampling
        with the safety factor :data:`planner.drift.SAFETY`.
    sampled_c, sampled_mu : float
        The largest values over the samples (the closed forms for a linear drift).
    """

    c: float
    mu: float
    c_source: str
    mu_source: str
    sampled_c: float
    sampled_mu: float

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


DRIFT_SAMPLES = 4096
"""States and times at which the Jacobian of a drift that is not linear is sampled."""


def reachable_samples(sc) -> tuple[np.ndarray, np.ndarray]:
    """States ``(n, N)`` and times ``(N,)`` the mission can reach, drawn uniformly (seed 0).

    The position components fill the bounding box of ``F``, the path, ``x0`` and ``xhat0``,
    widened by the error bounds' reach ``2 sqrt(V_M) + ||x0 - xhat0||``; the others fill
    their range along the reference over the mission (the polar angle, the heading or the
    constants, and ``x0``, ``xhat0``), widened the same; times fill ``[0, duration]``.
    """
    sy, shapes = sc.system, sc.shapes
    x0, xh0 = np.asarray(sy.x0, float), np.asarray(sy.xhat0, float)
    reach = 2.0 * math.sqrt(sc.bounds.V_M) + float(np.linalg.norm(x0 - xh0))
    boxes = [_box_in_time(m, shapes.samples[0]) if shapes.moving else m.bounding_box()
             for m in shapes.region.members]
    g = shapes.samples[1]
    P = list(sy.position)
    lo = np.minimum.reduce([np.array(b[:2]) for b in boxes] + [g.min(0), x0[P], xh0[P]])
    hi = np.maximum.reduce([np.array(b[2:]) for b in boxes] + [g.max(0), x0[P], xh0[P]])
    n = sy.dim
    low, high = np.zeros(n), np.zeros(n)
    low[P], high[P] = lo - reach, hi + reach
    others = [i for i in range(n) if i not in P]
    if others:
        T = sc.simulation.duration
        tt = np.linspace(0.0, T, 2001)
        path, spec = shapes.path, sc.path
        if spec.others == "polar-angle":
            vals = path.angle(tt)[:, None]
        elif spec.others == "heading":
            vals = path.heading(tt)[:, None]
        else:
            vals = np.broadcast_to(np.asarray(spec.others, float), (tt.size, len(others)))
        if vals.shape[1] == len(others):
            vals = np.vstack([vals, x0[others], xh0[others]])
            low[others], high[others] = vals.min(0) - reach, vals.max(0) + reach
    rng = np.random.default_rng(0)
    pts = low[:, None] + (high - low)[:, None] * rng.random((n, DRIFT_SAMPLES))
    times = sc.simulation.duration * rng.random(DRIFT_SAMPLES)
    return pts, times


def _box_in_time(member, t) -> tuple:
    """A box holding the moving member at every time of ``[t_0, t_N]``: its centre's track
    ``o + c(t_k)``, widened by the extent and the distance the centre moves between samples."""
    c = np.asarray(member.motion.translation(np.asarray(t, float))[0]) + np.asarray(member.centre)
    step = float(np.max(np.diff(t))) if len(t) > 1 else 0.0
    pad = _extent(member) + 0.5 * step * float(member.motion.peak_speed(0.0))
    return (*(c.min(0) - pad), *(c.max(0) + pad))


def _drift_constants(sc) -> DriftConstants:
    """``c`` and ``mu``: closed forms for a linear drift, else sampled (docs/DESIGN.md, 3)."""
    from .drift import SAFETY, DriftError

    sy = sc.system
    if sy.linear:
        c_s, mu_s = sy.matrix_constants
        where_c = where_mu = "for every x (a linear drift)"
    else:
        pts, times = reachable_samples(sc)
        try:
            c_s, mu_s, (ic, imu) = sy._drift.constants(pts, times)
        except DriftError as exc:
            raise ScenarioError(str(exc)) from None
        at = lambda k: (f"at x = ({', '.join(f'{v:.4g}' for v in pts[:, k])}), "  # noqa: E731
                        f"t = {times[k]:.4g}")
        where_c, where_mu = at(ic), at(imu)
    tol = lambda v: 1e-9 * abs(v) + 1e-12  # noqa: E731
    if sy.lipschitz is not None:
        if sy.lipschitz < c_s - tol(c_s):
            _fail("system.lipschitz", sy.lipschitz,
                  f"the drift's Jacobian has 2-norm {c_s:.6g} {where_c}: declare at least that "
                  f"(or leave it out to estimate it)")
        c, c_src = sy.lipschitz, "declared"
    elif sy.linear:
        c, c_src = c_s, "exact"
    else:
        c, c_src = SAFETY * c_s, "estimated"
    if sy.mu is not None:
        if sy.mu < mu_s - tol(mu_s):
            _fail("system.mu", sy.mu,
                  f"the drift's Jacobian has logarithmic norm {mu_s:.6g} {where_mu}: declare "
                  f"at least that (or leave it out to estimate it)")
        if sy.mu > c:
            _fail("system.mu", sy.mu, f"must be <= the Lipschitz constant c = {c:g}")
        mu, mu_src = sy.mu, "declared"
    elif sy.linear:
        mu, mu_src = mu_s, "exact"
    else:
        mu, mu_src = min(mu_s + (SAFETY - 1.0) * c_s, c), "estimated"
    return DriftConstants(float(c), float(mu), c_src, mu_src, float(c_s), float(mu_s))


# -- TOML ------------------------------------------------------------------------------------

_CONVERSIONS = {"z_max": ("V_M", lambda z: z * z / 2), "z_min": ("V_T", lambda z: z * z / 2),
                "e_max": ("V_M", lambda e: e * e / 4), "e_min": ("V_T", lambda e: e * e / 4)}


def _hint(key: str, names) -> str:
    """``"; did you mean 'x'?"`` for the closest valid name, else ``""``."""
    close = difflib.get_close_matches(str(key), list(names), n=1)
    if not close:
        low = {n.lower(): n for n in names}
        close = [low[str(key).lower()]] if str(key).lower() in low else []
    return f"; did you mean {close[0]!r}?" if close else ""


def _homes(key: str) -> str:
    """The sections that have a key of this name, as ``"[a] or [b]"`` (``""`` if none)."""
    secs = [sec for sec, cls in _SECTIONS.items()
            if key in [f.name for f in fields(cls)] or (sec == "bounds" and key in _CONVERSIONS)]
    return " or ".join(f"[{sec}]" for sec in secs)


def _unknown(where: str, key: str, value: Any, names) -> None:
    home = _homes(key)
    hint = f"; {key!r} belongs in {home}" if home else _hint(key, names)
    _fail(f"{where}.{key}" if where else key, value,
          f"unknown key{hint} (allowed: {', '.join(names)})")


def _section(name: str, cls, raw: Any, given: dict | None = None):
    if not isinstance(raw, dict):
        _fail(name, raw, "must be a table (a [section] of key = value lines)")
    raw = dict(raw)
    names = [f.name for f in fields(cls)]
    for key in (given if given is not None else raw):
        if key not in names and not (name == "bounds" and key in _CONVERSIONS):
            _unknown(name, key, raw[key], names + (list(_CONVERSIONS) if name == "bounds"
                                                   else []))
    if name == "bounds":
        for target in ("V_M", "V_T"):
            alts = [k for k, (tg, _) in _CONVERSIONS.items() if tg == target]
            used = [k for k in [target] + alts if k in (given if given is not None else raw)]
            if len(used) > 1:
                _fail(f"bounds.{used[1]}", raw[used[1]],
                      f"give only one of {', '.join([target] + alts)} (given: {', '.join(used)})")
        origin = {}
        for key, (target, conv) in _CONVERSIONS.items():
            if key in raw:
                origin[target] = f"bounds.{key} = {_show(raw[key])}"
                raw[target] = conv(_finite(f"bounds.{key}", raw.pop(key), low=0.0, low_open=True))
        try:
            return cls(**raw)
        except ScenarioError as exc:  # name the key the user gave, not the converted one
            msg = str(exc)
            for target, given_as in origin.items():
                if msg.startswith(f"bounds.{target} "):
                    msg += f" (bounds.{target} is given as {given_as})"
            raise ScenarioError(msg) from None
    kinds = {"region": REGION_KEYS, "path": PATH_KEYS, "disturbance": DISTURBANCE_KEYS}.get(
        name.split("[")[0].replace("regions", "region"))
    if kinds is not None and isinstance(raw.get("kind"), str) and raw["kind"] in kinds:
        _kind_keys(name, kinds, raw["kind"], {k: raw[k] for k in (given if given is not None
                                                                  else raw)})
    for key in ("position", "center", "x0", "xhat0", "partition", "semi_axes", "size", "f"):
        if key in raw and isinstance(raw[key], list):
            raw[key] = tuple(raw[key])
    if name == "system" and isinstance(raw.get("A"), list):
        raw["A"] = tuple(tuple(r) if isinstance(r, list) else r for r in raw["A"])
    try:
        return cls(**raw)
    except TypeError as exc:  # wrong nesting that dataclasses reject
        raise ScenarioError(f"{name}: {exc}") from None
    except ScenarioError as exc:  # a member of [[regions]]: name its index
        if name.startswith("regions["):
            raise ScenarioError(str(exc).replace("region.", f"{name}.", 1)) from None
        raise


def _regions(raw: Any) -> tuple:
    """The ``[[regions]]`` tables: at least two, each a region."""
    if not isinstance(raw, list) or not all(isinstance(r, dict) for r in raw):
        _fail("regions", raw, "must be an array of tables ([[regions]], one per region)")
    if len(raw) < 2:
        _fail("regions", raw, "give at least two [[regions]] (one region is a [region] table)")
    defaults = {f.name: f.default for f in fields(Region)}
    return tuple(_section(f"regions[{i}]", Region, {**defaults, **r}, r)
                 for i, r in enumerate(raw))


def scenario_from_dict(data: dict, *, base: Scenario | None = None) -> Scenario:
    """Build a scenario from a TOML-shaped dict; missing sections come from ``base``.

    Examples
    --------
    >>> scenario_from_dict({"gains": {"k2": 0.1}})
    Traceback (most recent call last):
    ...
    planner.scenario.ScenarioError: gains.k2 = 0.1: must exceed the Lipschitz constant c = 0.5
    """
    base = base or Scenario()
    if not isinstance(data, dict):
        _fail("scenario", data, "must be a table of sections")
    kwargs: dict[str, Any] = {}
    top = ["name"] + list(_SECTIONS) + ["regions"]
    if "region" in data and "regions" in data:
        raise ScenarioError("regions: give one [region] table or [[regions]] tables, not both")
    for key, raw in data.items():
        if key == "name":
            kwargs["name"] = raw
        elif key == "regions":
            kwargs["region"] = _regions(raw)
        elif key in _SECTIONS:
            own = getattr(base, key)
            if key == "region" and isinstance(own, tuple):
                own = Region()
            merged = {f.name: getattr(own, f.name) for f in fields(_SECTIONS[key])}
            if (key == "path" and isinstance(raw, dict) and "others" not in raw
                    and own.others == "polar-angle"
                    and (raw.get("kind", own.kind) != own.kind or raw.get("frame") == "region")):
                merged["others"] = "heading"   # the polar angle is the circle's alone
            if isinstance(raw, dict):
                if key == "bounds" and any(k in raw for k in _CONVERSIONS):
                    for k, (target, _) in _CONVERSIONS.items():
                        if k in raw:
                            merged.pop(target, None)
                merged.update(raw)
            kwargs[key] = _section(key, _SECTIONS[key], merged if isinstance(raw, dict) else raw,
                                   raw if isinstance(raw, dict) else None)
        elif isinstance(raw, dict):
            raise ScenarioError(f"[{key}]: unknown section{_hint(key, top)} "
                                f"(allowed: {', '.join(top)})")
        else:
            home = _homes(key)
            hint = (f"; {key!r} is a key of {home}: put it under that section header"
                    if home else _hint(key, top))
            _fail(key, raw, f"unknown top-level key{hint} (allowed: {', '.join(top)})")
    try:
        return dataclasses.replace(base, **kwargs)
    except TypeError as exc:  # pragma: no cover - every key is checked above
        raise ScenarioError(f"scenario: {exc}") from None


def _fit_defaults(data: dict, base: Scenario) -> Scenario:
    """The scenario of a file, its missing keys from ``base``; a missing key whose default
    does not fit the file's geometry is derived from it instead: ``design.cushion`` at 0.9
    (then 0.8, 0.7, ...) of the shallowest region's depth, ``system.x0`` at ``F``'s deepest
    point (``xhat0`` moved with it). Any other error on a key the file does not set says that
    its value is the default."""
    given = {sec: set(tab) for sec, tab in data.items() if isinstance(tab, dict)}
    for alias, (target, _) in _CONVERSIONS.items():    # bounds.e_min gives V_T, ...
        if alias in given.get("bounds", ()):
            given["bounds"].add(target)
    if isinstance(data.get("regions"), list):
        given["region"] = {k for r in data["regions"] if isinstance(r, dict) for k in r}
    derived: dict = {}
    for _ in range(12):
        trial = {k: (dict(v) if isinstance(v, dict) else v) for k, v in data.items()}
        for (sec, key), value in derived.items():
            trial.setdefault(sec, {})[key] = value
        try:
            return scenario_from_dict(trial, base=base)
        except ScenarioError as exc:
            field_name = str(exc).split(" = ")[0].split(": ")[0]
            sec, _, key = field_name.partition(".")
            key = key.split("[")[0].split(".")[0]       # region.motion.rate: the motion
            if sec not in _SECTIONS or not key or key in given.get(sec, ()):
                raise
            fit = _fitting(trial, base, sec, key, derived.get((sec, key)))
            if fit is None:
                raise ScenarioError(f"{exc} ({field_name} is not in the file: this is "
                                    f"paper-simulation's default; set {key} in [{sec}])"
                                    ) from None
            derived.update(fit)
    raise ScenarioError("scenario: the defaults could not be fitted to the geometry")


def _fitting(trial: dict, base: Scenario, sec: str, key: str, tried):
    """The next defaults derived from the file's geometry for ``sec.key`` (``{(section, key):
    value}``), or ``None``."""
    members = _trial_regions(trial, base)
    if not members:
        return None
    if (sec, key) == ("design", "cushion"):
        reach = min(r.shape().max_depth for r in members)
        fracs = [0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2]
        values = [round(f * reach, 4) for f in fracs]
        later = [v for v in values if tried is None or v < tried]
        return {("design", "cushion"): later[0]} if later else None
    if (sec, key) in (("system", "x0"), ("system", "xhat0")) and tried is None:
        deep = members[0].shape().deepest_point
        if members[0].motion is not None:      # where the region is at t = 0
            deep = members[0].moving().to_world(deep, 0.0)
        sy = base.system
        pos = list(sy.position)
        x0 = list(trial.get("system", {}).get("x0", sy.x0))
        xhat0 = list(trial.get("system", {}).get("xhat0", sy.xhat0))
        shift = [float(deep[0]) - x0[pos[0]], float(deep[1]) - x0[pos[1]]]
        for vec in (x0, xhat0):
            vec[pos[0]] += shift[0]
            vec[pos[1]] += shift[1]
        out = {("system", "x0"): x0}
        if "xhat0" not in trial.get("system", {}) or key == "xhat0":
            out[("system", "xhat0")] = xhat0
        return out
    return None


def _trial_regions(trial: dict, base: Scenario) -> tuple:
    """The file's regions as :class:`Region` objects (``()`` when they do not build)."""
    try:
        if isinstance(trial.get("regions"), list):
            return _regions(trial["regions"])
        raw = trial.get("region")
        if raw is None:
            return base.regions
        own = base.regions[0] if raw.get("kind", base.regions[0].kind) == base.regions[0].kind \
            else Region()
        return (_section("region", Region, {**{f.name: getattr(own, f.name)
                                                for f in fields(Region)}, **raw}, raw),)
    except (ScenarioError, AttributeError, TypeError):
        return ()


def load_scenario(source: str | FilePath) -> Scenario:
    """A built-in scenario by name, or a TOML file.

    Missing sections and keys take the values of ``paper-simulation``, unless that value
    does not fit the file's geometry: ``design.cushion`` is then 0.9 (else 0.8, 0.7, ...) of
    the shallowest region's depth, ``system.x0`` and ``xhat0`` are moved to ``F``'s deepest
    point. An error on any other key the file does not set says that its value is the
    default (docs/scenario-reference.md lists every key with its default).

    Examples
    --------
    >>> load_scenario("paper-experiment").system.drift
    'zero'
    """
    key = str(source)
    if key in BUILTIN_SCENARIOS:
        return BUILTIN_SCENARIOS[key]()
    path = FilePath(key)
    if not path.is_file():
        close = difflib.get_close_matches(key, list(BUILTIN_SCENARIOS), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ScenarioError(f"scenario = {key!r}: not a file nor a built-in name{hint} "
                            f"(built-ins: {', '.join(BUILTIN_SCENARIOS)})")
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot be read: {' '.join(str(exc).split())}") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        col = exc.start - (raw.rfind(b"\n", 0, exc.start) + 1) + 1
        raise ScenarioError(f"{path}: not UTF-8 text: byte 0x{raw[exc.start]:02x} at line "
                            f"{line}, column {col} (TOML files are UTF-8)") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:  # the message ends "(at line L, column C)"
        raise ScenarioError(f"{path}: TOML syntax error: {' '.join(str(exc).split())}") from None
    base = BUILTIN_SCENARIOS["paper-simulation"]()
    if "name" not in data:
        stem = "".join(ch if ch.isprintable() else "_" for ch in path.stem)[:100]
        data = {"name": stem or "custom", **data}
    return _fit_defaults(data, base)


def _toml_value(v: Any) -> str:
    """One TOML value on one line (arrays inline, nested too)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + "}"
    if callable(v):
        raise ScenarioError(f"system.drift = {getattr(v, '__qualname__', v)!r}: a Python "
                            f"function that is not importable by name (a lambda, a closure, "
                            f"a function of __main__) cannot be written as TOML nor sent to a "
                            f"worker: define it at module level in an importable module, or "
                            f"write the drift as expressions (drift = 'expression')")
    raise TypeError(f"cannot write {v!r} as TOML")


def _toml_table(header: str, table: dict) -> list:
    from .keys import unit_of

    section = header.strip("[]")
    lines = ["", header]
    for key, v in table.items():
        unit = unit_of(section, key)
        if v is None:
            lines.append(f"# {key} is not set" + (f" ({unit})" if unit else ""))
        else:
            lines.append(f"{key} = {_toml_value(v)}" + (f"  # {unit}" if unit else ""))
    return lines


def scenario_to_toml(sc: Scenario) -> str:
    """The scenario as TOML that :func:`load_scenario` reads back to an equal scenario.

    A region or a path writes the keys of its kind; several regions are ``[[regions]]``
    tables; a key that is not set is a comment. Each key with a unit has it as a comment
    (``angle = 0.3  # rad``; :mod:`planner.keys`).

    Examples
    --------
    >>> import tomllib
    >>> sc = BUILTIN_SCENARIOS["paper-experiment"]()
    >>> scenario_from_dict(tomllib.loads(scenario_to_toml(sc))) == sc
    True
    """
    lines = ["# a dwellplan scenario: units in comments; every key in docs/scenario-reference.md",
             f"name = {_toml_value(sc.name)}"]
    for name in _SECTIONS:
        if name == "region":
            for r in sc.regions:
                head = "regions" if isinstance(sc.region, tuple) else "region"
                lines += _toml_table(f"[[{head}]]" if head == "regions" else "[region]",
                                     r.as_dict())
                if r.motion is not None:
                    lines += _toml_table(f"[{head}.motion]", r.motion.as_dict())
        elif name in ("path", "disturbance"):
            lines += _toml_table(f"[{name}]", getattr(sc, name).as_dict())
        else:
            sec = getattr(sc, name)
            lines += _toml_table(f"[{name}]", {f.name: (dict(getattr(sec, f.name))
                                                         if f.name == "parameters"
                                                         else getattr(sec, f.name))
                                                for f in fields(sec)})
    return "\n".join(lines) + "\n"


# -- built-ins ---------------------------------------------------------------------------------

def paper_simulation() -> Scenario:
    """Section VII of the paper: dbar = 0.06 sqrt(3), V_M = 0.2025, V_T = 1e-4, 30 s."""
    return Scenario(name="paper-simulation")


def paper_experiment() -> Scenario:
    """Section VIII of the paper (Parrot Bebop 2.0, single integrator, high-gain observer).

    The paper gives no initial condition: we start at rest near the centre of ``F`` at 1 m
    altitude with a 5 cm estimate error in each planar axis. The disturbance is a drift like
    the simulation's: each component uniform on ``[0, 0.0175]``, so ``dbar = 0.035``. The
    minimum stable duration ``alpha`` (Remark 2, not given) is 1 s, so that the reference
    stays within a quadcopter's reach when ``V`` is already below ``V_T``.
    """
    return Scenario(
        name="paper-experiment",
        system=System(dim=4, drift="zero", A=0.0, position=(0, 1), x0=(0.0, 0.0, 1.0, 0.0),
                      xhat0=(0.05, -0.05, 1.0, 0.0)),
        disturbance=Disturbance(kind="uniform", low=0.0, high=0.0175),
        gains=Gains(k1=0.4, k2=0.6, observer="high-gain", eps=0.1),
        bounds=Bounds(V_M=0.2025, V_T=0.0049, method="single-integrator"),
        region=Region(center=(0.0, 0.0), radius=1.0),
        path=PathSpec(center=(0.0, 0.0), radius=1.5, rate=math.pi / 15, phase=0.0,
                      others=(1.0, 0.0)),
        design=DesignSettings(partition=(0.4, 0.2, 0.4), cushion=0.9, alpha=1.0, exit_depth=0.3,
                              cycles=8),
        simulation=Simulation(duration=185.0, dt=2e-3, seed=0, runs=3),
    )


def mocap_rectangle() -> Scenario:
    """A rounded-rectangle motion-capture volume (3 x 2 m, corners of 0.3 m) and a closed
    waypoint route around it at 1.2 m/s; the simulation's vehicle, gains and bounds.
    """
    return Scenario(
        name="mocap-rectangle",
        system=System(x0=(0.1, 0.2, 0.0), xhat0=(0.2, 0.3, 0.3)),
        region=Region(kind="rectangle", center=(0.0, 0.0), size=(3.0, 2.0),
                      corner_radius=0.3),
        path=PathSpec(kind="waypoints", points=((-2.6, -2.0), (2.6, -2.0), (2.6, 2.0),
                                                (-2.6, 2.0)), speed=1.2, closed=True,
                      others="heading"),
        design=DesignSettings(partition=(0.3, 0.4, 0.3), cushion=0.9, alpha=0.1,
                              exit_depth=0.0, cycles=6),
        simulation=Simulation(duration=30.0, dt=1e-3, seed=0, runs=5),
    )


def two_zones() -> Scenario:
    """Two disjoint feedback zones (a disk and a rotated ellipse) inside the lobes of a
    lemniscate of Bernoulli that passes around both; the simulation's vehicle and bounds.
    """
    return Scenario(
        name="two-zones",
        system=System(x0=(-2.0, 0.1, 0.0), xhat0=(-1.9, 0.2, 0.3)),
        region=(Region(kind="disk", center=(-2.1, 0.0), radius=0.55),
                Region(kind="ellipse", center=(2.1, 0.0), semi_axes=(0.6, 0.45),
                       angle=0.3)),
        path=PathSpec(kind="lemniscate", center=(0.0, 0.0), half_width=3.4, rate=0.25,
                      phase=0.0, angle=0.0, others="heading"),
        bounds=Bounds(V_M=0.045, V_T=1e-4, method="paper"),
        design=DesignSettings(partition=(0.3, 0.4, 0.3), cushion=0.42, alpha=0.1,
                              exit_depth=0.0, cycles=6),
        simulation=Simulation(duration=30.0, dt=1e-3, seed=0, runs=5),
    )


def carrier() -> Scenario:
    """A ground robot's camera footprint, a disk of 1 m, whose centre orbits the origin on a
    circle of 1.5 m at 0.2 rad/s (0.3 m/s); the path a circle of 3.5 m about the orbit's
    centre at pi/9 rad/s (1.22 m/s, the paper-simulation's speed), 1 m from the footprint at
    every time. The simulation's vehicle, gains and bounds, started in the footprint, where it
    is at ``t = 0`` (its centre at ``(1.5, 0)``).
    """
    return Scenario(
        name="carrier",
        system=System(x0=(1.6, 0.2, 0.0), xhat0=(1.7, 0.3, math.pi / 6)),
        region=Region(kind="disk", center=(0.0, 0.0), radius=1.0,
                      motion=Motion(kind="circle", radius=1.5, rate=0.2)),
        path=PathSpec(center=(0.0, 0.0), radius=3.5, rate=math.pi / 9, phase=0.0,
                      others="polar-angle"),
    )


def convoy() -> Scenario:
    """A rounded rectangle (3 x 2 m, corners of 0.3 m: a vehicle's deck) translating at
    0.25 m/s along x, with ``mocap-rectangle``'s closed waypoint route around it at 1.2 m/s
    written in its frame (``path.frame = "region"``): the route travels with it. The
    simulation's vehicle, gains and bounds.
    """
    return Scenario(
        name="convoy",
        system=System(x0=(0.1, 0.2, 0.0), xhat0=(0.2, 0.3, 0.3)),
        region=Region(kind="rectangle", center=(0.0, 0.0), size=(3.0, 2.0),
                      corner_radius=0.3, motion=Motion(kind="linear", velocity=(0.25, 0.0))),
        path=PathSpec(kind="waypoints", points=((-2.6, -2.0), (2.6, -2.0), (2.6, 2.0),
                                                (-2.6, 2.0)), speed=1.2, closed=True,
                      others="heading", frame="region"),
        design=DesignSettings(partition=(0.3, 0.4, 0.3), cushion=0.9, alpha=0.1,
                              exit_depth=0.0, cycles=6),
    )


def double_gyre_drift() -> tuple[str, str, str]:
    """The classic time-varying double gyre (Shadden, Lekien, Marsden 2005), scaled to gyres
    ``L`` metres wide, as expressions in the parameters ``amp`` (the classic ``A``), ``eps``,
    ``omega``, ``L``: ``psi = amp L sin(pi phi(x1/L, t)) sin(pi x2/L)/pi``,
    ``phi(X, t) = a X^2 + (1 - 2a) X``, ``a = eps sin(omega t)``; ``f = (-dpsi/dx2, dpsi/dx1,
    0)`` (the third component, the heading, does not drift), speeds up to ``pi amp``.
    Incompressible; at ``t = 0`` the Jacobian at a gyre's centre is a rotation at rate
    ``pi^2 amp / L`` and at the corner ``(L, 0)`` a saddle of that rate.
    """
    a = "(eps * sin(omega * t))"
    phi = f"({a} * (x1 / L) ** 2 + (1 - 2 * {a}) * (x1 / L))"
    dphi = f"(2 * {a} * (x1 / L) + 1 - 2 * {a})"
    return (f"-pi * amp * sin(pi * {phi}) * cos(pi * x2 / L)",
            f"pi * amp * cos(pi * {phi}) * sin(pi * x2 / L) * {dphi}",
            "0")


def rotating_current() -> Scenario:
    """The simulation's vehicle in a solid-body rotation about the buoy at the origin,
    ``f = omega e3 x (x - x0)`` in the plane (``omega = 0.4`` rad/s): ``c = omega`` and
    ``mu = 0`` (declared, checked by sampling); the tight bounds grow with ``mu``
    (``bounds.growth = "one-sided"``).
    """
    return Scenario(
        name="rotating-current",
        system=System(drift="expression", A=0.0, f=("-omega * x2", "omega * x1", "0"),
                      parameters={"omega": 0.4}, lipschitz=0.4, mu=0.0),
        bounds=Bounds(growth="one-sided"),
    )


def double_gyre() -> Scenario:
    """An underwater vehicle in the time-varying double gyre, feedback near a buoy between the
    gyres: ``amp = 0.2`` (m/s, speeds up to ``pi amp``), ``eps = 0.25``, ``omega = 2 pi/10``
    rad/s, gyres 4 m wide over ``[0, 8] x [0, 4]``; feedback in a disk of 1 m around the buoy at
    the domain's centre ``(4, 2)``; the path a circle of 2 m about it, through both gyres'
    centres. The vehicle starts at the buoy with a fix of 5 cm and
    0.1 rad. ``c`` and ``mu`` estimated by sampling.
    """
    return Scenario(
        name="double-gyre",
        system=System(drift="expression", A=0.0, f=double_gyre_drift(),
                      parameters={"amp": 0.2, "eps": 0.25, "omega": 2 * math.pi / 10,
                                  "L": 4.0},
                      x0=(4.0, 2.0, 0.0), xhat0=(4.05, 2.05, 0.1)),
        bounds=Bounds(growth="one-sided"),
        region=Region(center=(4.0, 2.0), radius=1.0),
        path=PathSpec(center=(4.0, 2.0), radius=2.0),
    )


BUILTIN_SCENARIOS = {"paper-simulation": paper_simulation, "paper-experiment": paper_experiment,
                     "mocap-rectangle": mocap_rectangle, "two-zones": two_zones,
                     "rotating-current": rotating_current, "double-gyre": double_gyre,
                     "carrier": carrier, "convoy": convoy}
"""The built-in scenarios by name: a function that builds each (``load_scenario(name)`` calls
it; ``optimize --list-scenarios`` lists them, ``optimize NAME --show-scenario`` prints one)."""


def _ref_value(v) -> str:
    """A default as TOML writes it (``(not set)`` for ``None``)."""
    if v is None:
        return "(not set)"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_ref_value(x) for x in v) + "]"
    return str(v)


def _ref_cell(text: str) -> str:
    return str(text).replace("|", "\\|")


def scenario_reference() -> str:
    """docs/scenario-reference.md: every section and key of a scenario file, with its type,
    unit, default, allowed values, the designs that read it and its meaning, from the
    settings' dataclasses and :data:`planner.keys.KEYS` (``optimize --scenario-reference``
    prints it).

    Examples
    --------
    >>> page = scenario_reference()
    >>> page.startswith("# Scenario reference"), "| `cushion` | float | m | 0.9 |" in page
    (True, True)
    """
    from dataclasses import MISSING

    from .keys import KEYS, SECTION_INFO, UNDOCUMENTED

    lines = [
        "# Scenario reference",
        "",
        "<!-- generated by `optimize --scenario-reference > docs/scenario-reference.md` from",
        "     planner/scenario.py and planner/keys.py; tests/test_defaults.py checks it -->",
        "",
        "A scenario is a TOML file of the sections below (`optimize NAME --show-scenario` "
        "prints a built-in one: " + ", ".join(f"`{n}`" for n in BUILTIN_SCENARIOS) + "). "
        "A key or a section the file leaves out takes `paper-simulation`'s value, the "
        "default column, except `design.cushion` and `system.x0`/`xhat0` when those do not "
        "fit the file's region (they are then derived from it, see their rows); an error "
        "on a key the file does not set says so. Unknown keys are refused with the closest "
        "name. Units: m, s, rad (never degrees), m/s, m/s^2, m^2 for `V`.",
        "",
        "Read by: *both designs* (the paper's `smootherstep` and the `nlp`), *nlp* or "
        "*smootherstep* only, *closed loop* (the simulator: the designs' certificates do "
        "not depend on it), *everything* (the model that bounds, designs and simulator "
        "share).",
        "",
        "Contents: " + ", ".join(f"[`{s}`](#{s})" for s in ["name", *_SECTIONS]),
        "",
    ]
    header = ["| key | type | unit | default | allowed | read by | meaning |",
              "|---|---|---|---|---|---|---|"]
    lines += ["## name", "", SECTION_INFO["name"], ""] + header
    info = KEYS["name"]["name"]
    lines += [f"| `name` | str |  | \"custom\" or the file's stem | {_ref_cell(info.allowed)} | "
              f"{info.read_by} | {_ref_cell(info.meaning)} |", ""]
    kinds = {"region": REGION_KEYS, "path": PATH_KEYS}
    for sec, cls in _SECTIONS.items():
        title = "region` / `[[regions]]" if sec == "region" else sec
        lines += [f"## {sec}", "", f"`[{title}]`: {SECTION_INFO.get(sec, '')}", ""]
        if sec in kinds:
            lines += ["Keys by kind: " + "; ".join(
                f"`{k}`: " + ", ".join(f"`{x}`" for x in keys)
                for k, keys in kinds[sec].items()) + ".", ""]
        lines += header
        for f in fields(cls):
            default = f.default if f.default is not MISSING else f.default_factory()
            info = KEYS.get(sec, {}).get(f.name, UNDOCUMENTED)
            kind = {("system", "A"): "float or list of lists",
                    ("path", "others"): "str or list of float"}.get((sec, f.name),
                                                                   str(f.type).replace("|", "or"))
            lines.append(f"| `{f.name}` | {_ref_cell(kind)} | {_ref_cell(info.unit)} | "
                         f"{_ref_cell(_ref_value(default))} | {_ref_cell(info.allowed)} | "
                         f"{info.read_by} | "
                         f"{_ref_cell(info.meaning)} |")
        if sec == "region":
            lines += ["", "### region.motion", "", f"`[region.motion]`: "
                      f"{SECTION_INFO['region.motion']}", "",
                      "Keys by kind: " + "; ".join(f"`{k}`: " + ", ".join(f"`{x}`" for x in keys)
                                                   for k, keys in MOTION_KEYS.items())
                      + ". Required: " + "; ".join(f"`{k}`: " + ", ".join(f"`{x}`" for x in keys)
                                                   for k, keys in MOTION_REQUIRED.items())
                      + ".", ""] + header
            for mf in fields(Motion):
                info = KEYS["region.motion"].get(mf.name, UNDOCUMENTED)
                default = "(required)" if mf.name in {k for ks in MOTION_REQUIRED.values()
                                                      for k in ks} else _ref_value(mf.default)
                lines.append(f"| `{mf.name}` | {_ref_cell(str(mf.type).replace('|', 'or'))} | "
                             f"{_ref_cell(info.unit)} | {_ref_cell(default)} | "
                             f"{_ref_cell(info.allowed)} | {info.read_by} | "
                             f"{_ref_cell(info.meaning)} |")
        if sec == "bounds":
            for alias, target, rule in (("z_max", "V_M", "V_M = z_max^2 / 2"),
                                        ("z_min", "V_T", "V_T = z_min^2 / 2"),
                                        ("e_max", "V_M", "V_M = e_max^2 / 4"),
                                        ("e_min", "V_T", "V_T = e_min^2 / 4")):
                lines.append(f"| `{alias}` | float | m | (not set) | > 0; instead of "
                             f"`{target}` | everything | `{rule}` (a bound on "
                             f"`{'||z||' if alias[0] == 'z' else '||e||'}`). |")
        lines.append("")
    return "\n".join(lines)
