"""Scenarios: typed, validated settings of one planning problem, read from and written to TOML."""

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
    "System",
    "Disturbance",
    "Gains",
    "Bounds",
    "Region",
    "PathSpec",
    "Limits",
    "DesignSettings",
    "Simulation",
    "Scenario",
    "BUILTIN_SCENARIOS",
    "load_scenario",
    "scenario_from_dict",
    "scenario_to_toml",
]


class ScenarioError(ValueError):
    """A scenario that cannot be used; the message is one line naming the field."""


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


@dataclass(frozen=True)
class System:
    """The agent ``x' = f(x, t) + v + d``.

    Attributes
    ----------
    dim : int
        State dimension ``n``.
    drift : {"linear", "zero"}
        ``f(x) = A x`` or ``f = 0`` (single integrator).
    A : float or tuple of tuples
        Drift matrix, a scalar meaning ``A I``; ignored for zero drift.
    position : tuple of int
        The state components (two) that the region and the path constrain (``P``).
    x0, xhat0 : tuple of float
        Initial true state and initial estimate.
    """

    dim: int = 3
    drift: str = "linear"
    A: Any = 0.5
    position: tuple[int, ...] = (0, 1)
    x0: tuple[float, ...] = (0.1, 0.2, 0.0)
    xhat0: tuple[float, ...] = (0.2, 0.3, math.pi / 6)

    def __post_init__(self):
        _integer("system.dim", self.dim, 2, 12)
        _choice("system.drift", self.drift, ("linear", "zero"))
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
        pos = self.position
        if (not isinstance(pos, (list, tuple)) or len(pos) != 2
                or any(isinstance(i, bool) or not isinstance(i, int) for i in pos)
                or any(not 0 <= i < self.dim for i in pos) or pos[0] == pos[1]):
            _fail("system.position", pos,
                  f"must be two distinct integer state indices in 0..{self.dim - 1}")
        object.__setattr__(self, "position", tuple(pos))
        object.__setattr__(self, "x0", _vector("system.x0", self.x0, self.dim))
        object.__setattr__(self, "xhat0", _vector("system.xhat0", self.xhat0, self.dim))

    @property
    def matrix(self) -> np.ndarray:
        """The drift matrix ``A`` (zeros for a single integrator)."""
        if self.drift == "zero":
            return np.zeros((self.dim, self.dim))
        if isinstance(self.A, tuple):
            return np.array(self.A, dtype=float)
        return self.A * np.eye(self.dim)

    @property
    def lipschitz(self) -> float:
        """Euclidean Lipschitz constant ``c`` of ``f``: the spectral norm of ``A``.

        Examples
        --------
        >>> System().lipschitz
        0.5
        """
        return float(np.linalg.norm(self.matrix, 2))

    def f(self, x: np.ndarray) -> np.ndarray:
        """Drift ``f(x)`` for states stacked along the last axis."""
        if self.drift == "zero":
            return np.zeros_like(x)
        if isinstance(self.A, tuple):
            return x @ self.matrix.T
        return self.A * x


@dataclass(frozen=True)
class Disturbance:
    """The disturbance ``d`` and its Euclidean bound ``dbar``.

    Attributes
    ----------
    kind : {"uniform", "bounded", "adversarial", "none"}
        ``uniform``: each component uniform on ``[low, high]``, drawn every step (the paper);
        ``bounded``: uniform in the ball of radius ``bound``; ``adversarial``:
        ``d = dbar e2 / ||e2||``, the worst case for the estimation error; ``none``: ``d = 0``.
    low, high : float
        Component range of the uniform kind.
    bound : float or None
        The Euclidean bound ``dbar``; for the uniform kind it defaults to
        ``sqrt(n) max(|low|, |high|)``.
    """

    kind: str = "uniform"
    low: float = 0.0
    high: float = 0.06
    bound: float | None = None

    def __post_init__(self):
        _choice("disturbance.kind", self.kind, ("uniform", "bounded", "adversarial", "none"))
        object.__setattr__(self, "low", _finite("disturbance.low", self.low))
        object.__setattr__(self, "high", _finite("disturbance.high", self.high))
        if self.high < self.low:
            _fail("disturbance.high", self.high, f"must be >= disturbance.low = {self.low}")
        if self.bound is not None:
            object.__setattr__(self, "bound", _finite("disturbance.bound", self.bound, low=0.0))
        elif self.kind in ("bounded", "adversarial"):
            _fail("disturbance.bound", None, f"is required for kind {self.kind!r}")

    def _check_dim(self, dim: int) -> None:
        """A uniform process must stay within an explicitly given bound (its largest draw
        has norm ``sqrt(n) max(|low|, |high|)``)."""
        if self.kind == "uniform" and self.bound is not None:
            largest = math.sqrt(dim) * max(abs(self.low), abs(self.high))
            if self.bound < largest * (1 - 1e-12):
                _fail("disturbance.bound", self.bound,
                      f"the uniform process on [{self.low:g}, {self.high:g}] in {dim} components "
                      f"reaches norm {largest:.6g}: the bound must be at least that")

    def dbar(self, dim: int) -> float:
        """Euclidean bound ``dbar`` used by the bounds and the observer."""
        derived = math.sqrt(dim) * max(abs(self.low), abs(self.high))
        if self.bound is not None:
            return self.bound
        return derived if self.kind == "uniform" else 0.0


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
    """

    V_M: float = 0.2025
    V_T: float = 1e-4
    method: str = "paper"

    def __post_init__(self):
        object.__setattr__(self, "V_M", _finite("bounds.V_M", self.V_M, low=0.0, low_open=True))
        object.__setattr__(self, "V_T", _finite("bounds.V_T", self.V_T, low=0.0, low_open=True))
        if self.V_T >= self.V_M:
            _fail("bounds.V_T", self.V_T, f"must be < bounds.V_M = {self.V_M}")
        _choice("bounds.method", self.method, ("paper", "single-integrator", "tight"))


@dataclass(frozen=True)
class Region:
    """The feedback region ``F``: a disk in the position plane."""

    kind: str = "disk"
    center: tuple[float, float] = (0.0, 0.0)
    radius: float = 1.0

    def __post_init__(self):
        _choice("region.kind", self.kind, ("disk",))
        object.__setattr__(self, "center", _vector("region.center", self.center, 2))
        object.__setattr__(self, "radius", _finite("region.radius", self.radius, low=0.0,
                                                   low_open=True))


@dataclass(frozen=True)
class PathSpec:
    """The desired path ``x_d`` with its timing law ``g(t)``.

    Attributes
    ----------
    kind : {"circle"}
        A circle followed at constant angular rate.
    center, radius : position of the centre, radius (m).
    rate : float
        Angular rate (rad/s), sign gives the direction.
    phase : float
        Polar angle of ``g(0)`` about the centre (rad).
    others : "polar-angle" or list of float
        The non-position components of ``g(t)``: the polar angle of ``g(t)`` (one component,
        the heading of the paper's simulation), or constants.
    """

    kind: str = "circle"
    center: tuple[float, float] = (0.0, 0.0)
    radius: float = 2.0
    rate: float = math.pi / 5
    phase: float = 0.0
    others: Any = "polar-angle"

    def __post_init__(self):
        _choice("path.kind", self.kind, ("circle",))
        object.__setattr__(self, "center", _vector("path.center", self.center, 2))
        object.__setattr__(self, "radius", _finite("path.radius", self.radius, low=0.0,
                                                   low_open=True))
        object.__setattr__(self, "rate", _finite("path.rate", self.rate))
        if self.rate == 0.0:
            _fail("path.rate", self.rate, "must be non-zero")
        object.__setattr__(self, "phase", _finite("path.phase", self.phase))
        if isinstance(self.others, str):
            _choice("path.others", self.others, ("polar-angle",))
        else:
            object.__setattr__(self, "others", _vector("path.others", self.others))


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
    """Settings of the switching-trajectory designs.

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
    """

    partition: tuple[float, float, float] = (0.3, 0.4, 0.3)
    cushion: float = 0.9
    alpha: float = 0.1
    exit_depth: float = 0.0
    v_cross: float | None = None
    cycles: int = 10
    horizon: int = 1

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
    mission. Failures raise :class:`ScenarioError` with one line: the field, its value, what
    is allowed.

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
    region: Region = field(default_factory=Region)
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
            if not isinstance(getattr(self, name), cls):
                _fail(name, getattr(self, name), f"must be a {cls.__name__} (build scenarios "
                                                 f"from dicts with scenario_from_dict)")
        self._check_cross_fields()

    @property
    def dbar(self) -> float:
        """Euclidean disturbance bound."""
        return self.disturbance.dbar(self.system.dim)

    @property
    def lipschitz(self) -> float:
        """Lipschitz constant ``c`` of the drift."""
        return self.system.lipschitz

    def replace(self, **sections) -> Scenario:
        """A copy with whole sections, or ``section__field`` values, replaced.

        Examples
        --------
        >>> sc = BUILTIN_SCENARIOS["paper-simulation"]()
        >>> sc.replace(limits__speed=3.0).limits.speed
        3.0
        """
        for key in sections:
            sec, _, name = key.partition("__")
            if sec not in _SECTIONS:
                _fail(key, sections[key], "unknown section" + _hint(sec, list(_SECTIONS)))
            names = [f.name for f in fields(_SECTIONS[sec])]
            if name and name not in names:
                _fail(key, sections[key], f"unknown key of [{sec}]" + _hint(name, names))
        direct = {k: v for k, v in sections.items() if "__" not in k}
        changes: dict = {}  # every field of a section at once: the checks see them together
        for key, value in sections.items():
            if "__" in key:
                sec, name = key.split("__", 1)
                changes.setdefault(sec, {})[name] = value
        for sec, kw in changes.items():
            direct[sec] = dataclasses.replace(direct.get(sec, getattr(self, sec)), **kw)
        return dataclasses.replace(self, **direct)

    def _check_cross_fields(self):
        sy, g, b, r, p, d = (self.system, self.gains, self.bounds, self.region, self.path,
                             self.design)
        c = sy.lipschitz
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
        if abs(p.rate) * h > MAX_PATH_STEP:
            _fail("path.rate", p.rate, f"turns {abs(p.rate) * h:.3g} rad per simulation step "
                                       f"(dt = {h:g} s); at most {MAX_PATH_STEP:g} rad is allowed")
        if d.alpha >= self.simulation.duration:
            _fail("design.alpha", d.alpha, f"must be < simulation.duration = "
                                           f"{self.simulation.duration:g} s")
        if b.method == "single-integrator" and sy.drift != "zero":
            _fail("bounds.method", b.method, "the Appendix bound needs system.drift = 'zero'")
        n_other = sy.dim - 2
        if isinstance(p.others, str):
            if n_other != 1:
                _fail("path.others", p.others,
                      f"'polar-angle' fills one component, and system.dim = {sy.dim} leaves "
                      f"{n_other} besides the position: give a list of {n_other} constants")
        elif len(p.others) != n_other:
            _fail("path.others", list(p.others), f"must have {n_other} entries (dim - 2)")
        gap = math.dist(p.center, r.center)
        closest = abs(gap - p.radius)  # nearest path point to the region centre
        if closest <= r.radius:
            _fail("path.radius", p.radius,
                  f"the path must lie entirely outside region F: it comes within {closest:g} of "
                  f"the region centre, and region.radius = {r.radius:g}")
        if d.cushion > r.radius:
            _fail("design.cushion", d.cushion,
                  f"the cushion point must lie inside F: at most region.radius = {r.radius:g}")
        if d.exit_depth >= r.radius:
            _fail("design.exit_depth", d.exit_depth, f"must be < region.radius = {r.radius:g}")
        path_speed = abs(p.rate) * p.radius
        if self.limits.speed is not None and self.limits.speed <= path_speed:
            _fail("limits.speed", self.limits.speed,
                  f"the path itself moves at {path_speed:g} m/s: the limit must exceed it")
        if (d.v_cross is not None and self.limits.speed is not None
                and d.v_cross >= self.limits.speed):
            _fail("design.v_cross", d.v_cross,
                  f"must be < limits.speed = {self.limits.speed:g} (a normal speed within it)")
        path_accel = p.rate ** 2 * p.radius
        if self.limits.accel is not None and self.limits.accel <= path_accel:
            _fail("limits.accel", self.limits.accel,
                  f"the path itself accelerates at {path_accel:g} m/s^2: the limit must exceed it")
        pos0 = [sy.x0[i] for i in sy.position]
        if math.dist(pos0, r.center) >= r.radius:
            _fail("system.x0", list(sy.x0), "the initial state must lie inside F (Assumption 1)")
        if g.observer == "high-gain" and b.method == "tight":
            lam = g.k2 - c + self.dbar ** 2 / g.eps
            floor = self.dbar / lam
            if floor ** 2 / 2 >= b.V_T:
                _fail("bounds.V_T", b.V_T,
                      f"the high-gain observer only guarantees ||e2|| -> {floor:.4g}: "
                      f"V_T must exceed {floor ** 2 / 2:.4g}")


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
    for key in ("position", "center", "x0", "xhat0", "partition"):
        if key in raw and isinstance(raw[key], list):
            raw[key] = tuple(raw[key])
    if name == "system" and isinstance(raw.get("A"), list):
        raw["A"] = tuple(tuple(r) if isinstance(r, list) else r for r in raw["A"])
    try:
        return cls(**raw)
    except TypeError as exc:  # wrong nesting that dataclasses reject
        raise ScenarioError(f"{name}: {exc}") from None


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
    top = ["name"] + list(_SECTIONS)
    for key, raw in data.items():
        if key == "name":
            kwargs["name"] = raw
        elif key in _SECTIONS:
            merged = {f.name: getattr(getattr(base, key), f.name)
                      for f in fields(_SECTIONS[key])}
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


def load_scenario(source: str | FilePath) -> Scenario:
    """A built-in scenario by name, or a TOML file.

    Missing sections and keys take the values of ``paper-simulation``.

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
    return scenario_from_dict(data, base=base)


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (int,)):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} as TOML")


def scenario_to_toml(sc: Scenario) -> str:
    """The scenario as TOML that :func:`load_scenario` reads back to an equal scenario.

    Examples
    --------
    >>> import tomllib
    >>> sc = BUILTIN_SCENARIOS["paper-experiment"]()
    >>> scenario_from_dict(tomllib.loads(scenario_to_toml(sc))) == sc
    True
    """
    lines = [f"name = {_toml_value(sc.name)}"]
    for name in _SECTIONS:
        lines.append("")
        lines.append(f"[{name}]")
        for f in fields(_SECTIONS[name]):
            v = getattr(getattr(sc, name), f.name)
            if v is None:
                lines.append(f"# {f.name} is not set")
                continue
            lines.append(f"{f.name} = {_toml_value(v)}")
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


BUILTIN_SCENARIOS = {"paper-simulation": paper_simulation, "paper-experiment": paper_experiment}
