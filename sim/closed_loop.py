"""The closed loop of DESIGN section 2: plant, observer/predictor, controller, many runs at once.

Runs advance together as arrays (one row per run); each run keeps its own policy, switching
state and reference. Which law runs (observer or predictor) is decided by the true state.
The plant is integrated exactly over each step with the inputs held (zero-order hold), and the
controller's feedforward is the reference's increment over the step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from planner.geometry import region_from_spec
from planner.scenario import Scenario

__all__ = ["SimLog", "simulate", "Disturbance", "SimulationError", "MAX_SAMPLES"]

MAX_SAMPLES = 4e8
"""Refuse runs whose logs would hold more state samples than this (memory guard)."""


class SimulationError(RuntimeError):
    """The closed loop cannot run or stopped (non-finite state, too large)."""


@dataclass
class SimLog:
    """One closed-loop run.

    Attributes
    ----------
    t : (N,) array
        Time grid (s).
    x, xhat, xbar : (N, n) arrays
        True state, estimate, reference.
    inside : (N,) bool array
        True state inside ``F`` (the observer runs).
    e1, e2, V : (N,) arrays
        ``||e1||``, ``||e2||`` and ``V = (||e1||^2 + ||e2||^2)/2``.
    crossings : list of (float, str)
        True-state boundary crossings ``(t, "out" | "in")``.
    switches : list of (float, str)
        Scheduled switches ``(t, "stable" | "excursion")``: the phase that starts.
    policy : Policy
        The policy, with its reference and schedule.
    seed : int
    disturbance : str
    """

    t: np.ndarray
    x: np.ndarray
    xhat: np.ndarray
    xbar: np.ndarray
    inside: np.ndarray
    e1: np.ndarray
    e2: np.ndarray
    V: np.ndarray
    crossings: list = field(default_factory=list)
    switches: list = field(default_factory=list)
    policy: object = None
    seed: int = 0
    disturbance: str = "uniform"

    @property
    def z(self) -> np.ndarray:
        """``||z|| = sqrt(||e1||^2 + ||e2||^2)``."""
        return np.sqrt(2.0 * self.V)


class Disturbance:
    """The disturbance process, one draw per run and step.

    Parameters
    ----------
    kind : {"uniform", "bounded", "adversarial", "none"}
    dim : int
    dbar : float
        Euclidean bound.
    low, high : float
        Component range of the uniform kind.
    """

    def __init__(self, kind: str, dim: int, dbar: float, low: float = 0.0, high: float = 0.0):
        self.kind, self.dim, self.dbar, self.low, self.high = kind, dim, dbar, low, high

    def draw(self, rng: np.random.Generator, e2: np.ndarray) -> np.ndarray:
        """Disturbance for states with estimation errors ``e2`` (runs x dim)."""
        R = e2.shape[0]
        if self.kind == "uniform":
            return rng.uniform(self.low, self.high, size=(R, self.dim))
        if self.kind == "bounded":
            g = rng.standard_normal((R, self.dim))
            g /= np.linalg.norm(g, axis=1, keepdims=True)
            r = self.dbar * rng.uniform(size=(R, 1)) ** (1.0 / self.dim)
            return g * r
        if self.kind == "adversarial":
            n = np.linalg.norm(e2, axis=1, keepdims=True)
            return np.where(n > 0, self.dbar * e2 / np.where(n > 0, n, 1.0), 0.0)
        return np.zeros((R, self.dim))


def _zoh(A: np.ndarray, h: float):
    """``Phi = expm(A h)`` and ``Gamma = int_0^h expm(A s) ds`` (scaled Taylor series)."""
    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n], M[:n, n:] = A * h, np.eye(n) * h
    norm = np.linalg.norm(M, 1)
    k = max(0, int(math.ceil(math.log2(norm))) + 1) if norm > 0.5 else 0
    Ms = M / 2 ** k
    E, term = np.eye(2 * n), np.eye(2 * n)
    for i in range(1, 20):
        term = term @ Ms / i
        E = E + term
    for _ in range(k):
        E = E @ E
    return E[:n, :n], E[:n, n:]


def simulate(scenario: Scenario, make_policy, *, seeds=(0,), disturbance: str | None = None,
             duration: float | None = None, dt: float | None = None,
             disturbance_scale: float = 1.0, actuator_lag: float = 0.0,
             measurement_noise: float = 0.0):
    """Run the closed loop for several seeds at once.

    Parameters
    ----------
    scenario : Scenario
    make_policy : callable
        ``make_policy(scenario) -> Policy``, called once per run.
    seeds : sequence of int
        One run per seed (the disturbance draws).
    disturbance : str, optional
        Override the scenario's disturbance kind (``"adversarial"``, ...).
    duration, dt : float, optional
        Override the scenario's simulation settings.
    disturbance_scale : float
        Multiplies the disturbance (beyond the model when > 1: the bounds assume ``dbar``).
    actuator_lag : float
        Time constant (s) of a first-order lag between the commanded and applied ``v``
        (unmodelled; 0: none).
    measurement_noise : float
        Standard deviation (per component) of noise on the state measurement the observer
        uses inside ``F`` (unmodelled; 0: none).

    Returns
    -------
    list of SimLog

    Examples
    --------
    >>> from planner import load_scenario, SmootherstepPolicy
    >>> log, = simulate(load_scenario("paper-simulation"), SmootherstepPolicy, duration=3.0)
    >>> bool(log.V[-1] < log.V[0])
    True
    """
    sc = scenario
    duration = sc.simulation.duration if duration is None else float(duration)
    dt = sc.simulation.dt if dt is None else float(dt)
    seeds = list(seeds)
    R, n = len(seeds), sc.system.dim
    N = int(round(duration / dt)) + 1
    if R * N * n * 3 > MAX_SAMPLES:
        raise SimulationError(f"simulation too large: {R} runs x {N} steps x {n} states would "
                              f"need about {R * N * n * 24 / 2**30:.1f} GiB; shorten the duration, "
                              f"enlarge dt or use fewer runs")
    t = np.arange(N) * dt
    kind = disturbance or sc.disturbance.kind
    dist = Disturbance(kind, n, sc.dbar, sc.disturbance.low, sc.disturbance.high)
    rngs = [np.random.default_rng(s) for s in seeds]
    region = region_from_spec(sc.region)
    P = list(sc.system.position)
    A = sc.system.matrix
    Phi, Gam = _zoh(A, dt)
    k1, k2, dbar = sc.gains.k1, sc.gains.k2, sc.dbar
    sliding = sc.gains.observer == "sliding-mode"
    hg = dbar ** 2 / sc.gains.eps

    for name, val in (("disturbance_scale", disturbance_scale), ("actuator_lag", actuator_lag),
                      ("measurement_noise", measurement_noise)):
        if not (math.isfinite(val) and val >= 0):
            raise ValueError(f"{name} = {val!r}: must be a finite number >= 0")
    lag = math.exp(-dt / actuator_lag) if actuator_lag > 0 else 0.0
    noise_rng = np.random.default_rng(None if not seeds else [s + 7919 for s in seeds])
    policies = [make_policy(sc) for _ in seeds]
    x = np.tile(np.asarray(sc.system.x0, float), (R, 1))
    xhat = np.tile(np.asarray(sc.system.xhat0, float), (R, 1))
    xbar = np.zeros((R, N, n))
    next_switch = np.zeros(R)
    switches = [[] for _ in seeds]
    for r, pol in enumerate(policies):
        start = pol.start_point(0.0)
        e1n = float(np.linalg.norm(xhat[r] - start))
        e2n = float(np.linalg.norm(x[r] - xhat[r]))
        switches[r].append((0.0, pol.next_kind))
        next_switch[r] = pol.begin(0.0, e1n, e2n)
        _fill(xbar[r], pol.reference, t, 0, next_switch[r])

    X = np.zeros((R, N, n))
    XH = np.zeros((R, N, n))
    INS = np.zeros((R, N), dtype=bool)
    crossings = [[] for _ in seeds]
    prev_inside = None
    for k in range(N):
        # scheduled switches of the runs whose phase ended
        due = np.flatnonzero(t[k] >= next_switch - 1e-9)
        for r in due:
            pol = policies[r]
            e1n = float(np.linalg.norm(xhat[r] - xbar[r, k]))
            e2n = float(np.linalg.norm(x[r] - xhat[r]))
            ts = float(next_switch[r])
            switches[r].append((ts, pol.next_kind))
            next_switch[r] = pol.switch(ts, e1n, e2n)
            _fill(xbar[r], pol.reference, t, k, next_switch[r])
        inside = region.signed_distance(x[:, P])[:, 0] <= 0.0
        if prev_inside is not None:
            for r in np.flatnonzero(inside != prev_inside):
                crossings[r].append((float(t[k]), "in" if inside[r] else "out"))
        prev_inside = inside
        X[:, k], XH[:, k], INS[:, k] = x, xhat, inside
        if not np.all(np.isfinite(x)) or not np.all(np.isfinite(xhat)):
            bad = int(np.flatnonzero(~np.all(np.isfinite(x) & np.isfinite(xhat), axis=1))[0])
            raise SimulationError(f"non-finite state at t = {t[k]:.4f} s in run seed "
                                  f"{seeds[bad]}: the closed loop diverged")
        if k == N - 1:
            break
        e1 = xhat - xbar[:, k]
        e2 = x - xhat
        e2m = e2 if measurement_noise == 0 else (
            e2 + measurement_noise * noise_rng.standard_normal(e2.shape))
        if sliding:
            vr = k2 * e2m + dbar * np.sign(e2m)
        else:
            vr = (k2 + hg) * e2m
        vr = np.where(inside[:, None], vr, 0.0)
        ff = (xbar[:, k + 1] - xbar[:, k]) / dt           # reference increment per step
        v = ff - (xhat @ A.T) - k1 * e1 - vr
        if actuator_lag > 0:
            v_plant = v if k == 0 else lag * v_plant + (1.0 - lag) * v
        else:
            v_plant = v
        if dist.kind in ("adversarial", "none"):
            d = dist.draw(None, e2)
        else:
            d = np.concatenate([dist.draw(rng, e2[i:i + 1]) for i, rng in enumerate(rngs)], 0)
        if disturbance_scale != 1.0:
            d = disturbance_scale * d
        x = x @ Phi.T + (v_plant + d) @ Gam.T
        xhat = xhat @ Phi.T + (v + vr) @ Gam.T
    logs = []
    for r in range(R):
        e1 = np.linalg.norm(XH[r] - xbar[r], axis=1)
        e2 = np.linalg.norm(X[r] - XH[r], axis=1)
        logs.append(SimLog(t, X[r], XH[r], xbar[r], INS[r], e1, e2,
                           0.5 * (e1 ** 2 + e2 ** 2), crossings[r], switches[r], policies[r],
                           seeds[r], kind))
    return logs


def _fill(buf: np.ndarray, reference, t: np.ndarray, k: int, t_next: float) -> None:
    """Sample the reference on the grid from index ``k`` through the step after ``t_next``."""
    k_end = min(len(t), int(np.searchsorted(t, t_next, side="right")) + 1)
    buf[k:k_end] = reference.sample(t[k:k_end])[0]
