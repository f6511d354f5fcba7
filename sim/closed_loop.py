"""The closed loop (docs/DESIGN.md, section 2): plant, observer, controller, many runs at once.

Runs advance together as arrays (one column per run, one row per state component); each run
keeps its own policy, switching state, reference and random stream. Which law runs (observer
or predictor) is decided by the true state. The plant is integrated exactly over each step with
the inputs held (zero-order hold), and the controller's feedforward is the reference's increment
over the step.

The engine (:class:`Batch`) does only array work per step: the reference of every run is
evaluated from a small table (the segment each run follows), the disturbance is drawn in blocks
of steps from each run's own generator, and Python runs only at events (scheduled switches,
segment ends, boundary crossings). What a run leaves behind is the business of a *sink*:
:func:`simulate` logs every sample (:class:`SimLog`), :func:`sim.montecarlo.montecarlo`
accumulates the figures online. Each run's result depends only on its seed, not on the runs
batched with it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from planner.geometry import Disk
from planner.kinematics import blend_position, curve_position, sigma_value
from planner.problem import as_problem
from planner.reference import CURVE_DEGREE
from planner.scenario import ScenarioError

from .progress import progress_bar

__all__ = ["SimLog", "simulate", "Disturbance", "SimulationError", "MAX_SAMPLES", "Batch",
           "sqrt_threshold", "disturbance_met"]

MAX_SAMPLES = 4e8
"""Refuse runs whose logs would hold more state samples than this (memory guard)."""

_GEOMETRY_CHUNK = 4096
"""Steps of shared geometry (path point, boundary point, inward normal) evaluated at once."""

_SCALAR_RUNS = 2
"""Up to this many runs, the reference is evaluated run by run in Python floats (the same
arithmetic as the array evaluation, so results do not depend on the batch size)."""

_SCALAR_INSIDE = 16
"""Up to this many runs, the inside test of a region with a one-point test
(``contains_point``: polygons, unions) asks it run by run: cheaper there than the array
call (mocap-rectangle's region, random points, best of 5: 5 runs 14 against 53 us per
step, 16 runs 39 against 56 us, 20 runs 50 against 58 us; the same answer)."""

_SWITCH_EPS = 1e-9
"""A scheduled switch is due at the first step not earlier than its time minus this (s)."""


class SimulationError(RuntimeError):
    """The closed loop cannot run or stopped (non-finite state, too large).

    Examples
    --------
    >>> from planner import SmootherstepPolicy
    >>> try:
    ...     simulate("paper-simulation", SmootherstepPolicy, seeds=range(10**6))
    ... except SimulationError as exc:
    ...     print(str(exc)[:26])
    simulation too large: 1000
    """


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
        Scheduled switches ``(t, "stable" | "excursion" | "check")``: the phase that starts,
        or a checkpoint within a stable phase (:class:`planner.policy.Policy`).
    policy : Policy
        The policy, with its reference and schedule.
    seed : int
    disturbance : str

    Examples
    --------
    >>> from planner import SmootherstepPolicy
    >>> log, = simulate("paper-simulation", SmootherstepPolicy, seeds=[0], duration=1.0)
    >>> log.t.shape, log.x.shape, log.switches[0]
    ((1001,), (1001, 3), (0.0, 'stable'))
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

    def __repr__(self) -> str:
        name = getattr(self.policy, "name", type(self.policy).__name__)
        return (f"SimLog({name}, seed {self.seed}, {self.disturbance}, 0-{self.t[-1]:.4g} s, "
                f"{self.t.size} samples, {len(self.switches)} switches, "
                f"{len(self.crossings)} crossings)")

    def plot(self, kind: str = "trajectory", ax=None, *, title=None):
        """Draw the run; returns the axes: ``"trajectory"`` (the reference and the true state
        over ``F``), ``"V"`` (``V(t)`` with ``V_M``, ``V_T``), ``"z"`` (``||z(t)||``) or
        ``"errors"`` (``||e1(t)||``, ``||e2(t)||``) (:func:`planner.plotting.plot_log`).

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> from planner import SmootherstepPolicy
        >>> log, = simulate("paper-simulation", SmootherstepPolicy, seeds=[0], duration=2.0)
        >>> log
        SimLog(smootherstep, seed 0, uniform, 0-2 s, 2001 samples, 2 switches, 1 crossings)
        >>> log.plot("V").get_ylabel()
        '$V$ (m$^2$)'
        """
        from planner.plotting import plot_log

        return plot_log(self, kind, ax, title=title)


class Disturbance:
    """The disturbance process, one draw per run and step.

    Parameters
    ----------
    kind : {"uniform", "bounded", "adversarial", "none", "gust", "step"}
    dim : int
    dbar : float
        Euclidean bound.
    low, high : float
        Component range of the uniform and step kinds.
    spec : planner.scenario.Disturbance, optional
        The scenario's disturbance (of this kind): the gust's mean, sigma and tau, the step's
        ``before`` and ``step_time``.

    Notes
    -----
    The random kinds are drawn from each run's own generator in blocks of steps
    (:meth:`block`); a block of ``K`` uniform steps is the same stream as ``K`` single draws.
    A gust keeps its Ornstein-Uhlenbeck state per run between blocks (exact discretisation
    ``y_{k+1} = a y_k + sigma sqrt(1 - a^2) w_k``, ``a = exp(-dt/tau)``, ``w_k`` standard
    normal), so its blocks too are the same stream as single steps; a step is the uniform
    stream shifted by ``before - (low + high)/2`` at the steps that start before
    ``step_time``.

    Examples
    --------
    >>> d = Disturbance("adversarial", 3, 0.1)
    >>> d.kind, d.dbar
    ('adversarial', 0.1)
    """

    RANDOM = ("uniform", "bounded", "gust", "step")

    def __init__(self, kind: str, dim: int, dbar: float, low: float = 0.0, high: float = 0.0,
                 spec=None):
        self.kind, self.dim, self.dbar, self.low, self.high = kind, dim, dbar, low, high
        self.mean = spec.means(dim) if spec is not None else np.zeros(dim)
        self.sigma = spec.sigma if spec is not None else 0.0
        self.tau = spec.tau if spec is not None else 1.0
        self.before = spec.before if spec is not None else 0.0
        self.step_time = spec.step_time if spec is not None else 0.0

    def draw(self, rng: np.random.Generator, e2: np.ndarray) -> np.ndarray:
        """Disturbance for states with estimation errors ``e2`` (runs x dim); not for the
        gust (its state lives in :class:`Batch`) nor the step (it depends on the time)."""
        R = e2.shape[0]
        if self.kind in ("uniform", "bounded"):
            return np.concatenate([self.block(rng, 1) for _ in range(R)], 0)
        if self.kind == "adversarial":
            n = np.linalg.norm(e2, axis=1, keepdims=True)
            return np.where(n > 0, self.dbar * e2 / np.where(n > 0, n, 1.0), 0.0)
        if self.kind in ("gust", "step"):
            raise ValueError(f"disturbance kind {self.kind!r} is drawn by the batch")
        return np.zeros((R, self.dim))

    def block(self, rng: np.random.Generator, steps: int) -> np.ndarray:
        """``steps`` consecutive draws of one run, shape ``(steps, dim)`` (uniform, bounded)."""
        if self.kind == "uniform":
            return rng.uniform(self.low, self.high, size=(steps, self.dim))
        if self.kind == "bounded":
            g = rng.standard_normal((steps, self.dim))
            g /= np.sqrt(_sum_rows(g * g, axis=1))[:, None]
            return g * (self.dbar * rng.uniform(size=(steps, 1)) ** (1.0 / self.dim))
        raise ValueError(f"disturbance kind {self.kind!r} is not drawn in blocks")

    def gust_start(self, rng: np.random.Generator) -> np.ndarray:
        """The gust's Ornstein-Uhlenbeck state at ``t = 0``: from its stationary law."""
        return self.sigma * rng.standard_normal(self.dim)

    def gust_block(self, rngs, state: np.ndarray, steps: int, dt: float) -> np.ndarray:
        """``steps`` gust draws of every run, shape ``(R, steps, dim)``; ``state`` (R x dim,
        the Ornstein-Uhlenbeck part) is advanced in place. Each draw is ``mean + y`` scaled
        into the ball of radius ``dbar`` when outside it."""
        R = len(rngs)
        a = math.exp(-dt / self.tau)
        b = self.sigma * math.sqrt(max(0.0, 1.0 - a * a))
        buf = np.empty((R, steps, self.dim))
        for r, rng in enumerate(rngs):
            rng.standard_normal(out=buf[r])
        y = state
        for j in range(steps):        # elementwise: the same arithmetic for any batch
            y *= a
            y += b * buf[:, j]
            buf[:, j] = y
        buf += self.mean
        norm = np.sqrt(_sum_rows(np.moveaxis(buf * buf, 2, 0), 0))
        over = norm > self.dbar
        if over.any():
            buf[over] *= (self.dbar / norm[over])[:, None]
        return buf

    def steps_before(self, dt: float) -> int:
        """Steps (from step 0) that start before the step's time."""
        return max(0, int(math.ceil(self.step_time / dt - 1e-9)))


def _sum_rows(a: np.ndarray, axis: int) -> np.ndarray:
    """Sum over one axis in index order, element by element (the same rounding for any batch).

    NumPy's own reductions add in an order that depends on the memory layout; the closed loop
    must not, so that a run's result is the same alone and in a batch.
    """
    if axis != 0:
        a = np.moveaxis(a, axis, 0)
    out = a[0].copy()
    for row in a[1:]:
        out += row
    return out


def _transpose(buf: np.ndarray, scale: float) -> np.ndarray:
    """``scale * buf`` from run-major ``(R, steps, n)`` to step-major ``(steps, n, R)``,
    copied in cache-sized blocks."""
    R, steps, n = buf.shape
    flat = buf.reshape(R, steps * n)
    out = np.empty((steps, n, R))
    dst = out.reshape(steps * n, R)
    for c in range(0, steps * n, 64):
        np.multiply(flat[:, c:c + 64].T, scale, out=dst[c:c + 64])
    return out


def _matvec(M: np.ndarray, X: np.ndarray, out: np.ndarray) -> np.ndarray:
    """``out = M @ X`` for ``X`` of shape (n, R), summed in index order (no BLAS: the same
    rounding for any number of runs)."""
    for i in range(M.shape[0]):
        row = out[i]
        np.multiply(X[0], M[i, 0], out=row)
        for j in range(1, M.shape[1]):
            row += M[i, j] * X[j]
    return out


def sqrt_threshold(limit: float) -> float:
    """Largest ``q`` with ``sqrt(q) <= limit`` in floating point.

    ``q <= sqrt_threshold(L)`` decides ``sqrt(q) <= L`` exactly, without the square root.

    Examples
    --------
    >>> q = sqrt_threshold(0.1)
    >>> bool(np.sqrt(q) <= 0.1), bool(np.sqrt(np.nextafter(q, 1.0)) <= 0.1)
    (True, False)
    """
    q = limit * limit
    while math.sqrt(q) > limit:
        q = math.nextafter(q, -math.inf)
    while math.sqrt(math.nextafter(q, math.inf)) <= limit:
        q = math.nextafter(q, math.inf)
    return q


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


def _check_options(disturbance_scale, actuator_lag, measurement_noise):
    for name, val in (("disturbance_scale", disturbance_scale), ("actuator_lag", actuator_lag),
                      ("measurement_noise", measurement_noise)):
        if not (math.isfinite(val) and val >= 0):
            raise ValueError(f"{name} = {val!r}: must be a finite number >= 0")


class Batch:
    """Runs of one scenario advanced together, one column of the state arrays per run.

    Parameters
    ----------
    problem : Problem
        The compiled scenario (a Scenario is compiled).
    make_policy : callable
        ``make_policy(problem) -> Policy``, called once per run.
    seeds : sequence of int
        One run per seed (its disturbance and measurement-noise streams).
    disturbance : str, optional
        Override the scenario's disturbance kind (:meth:`planner.scenario.Disturbance.as_kind`).
    duration, dt : float, optional
        Override the scenario's simulation settings.
    disturbance_scale, actuator_lag, measurement_noise : float
        Effects beyond the model, as in :func:`simulate`.

    Notes
    -----
    The reference of each run is a blend between two anchors, each the path ``g(t)`` or the
    point at a depth along the inward normal at ``x_b(t)``, the boundary point closest to
    ``g(t)``: ``xbar = x_b + d n + w (g - x_b)`` (:mod:`planner.kinematics`). Per step the
    engine evaluates ``g``, ``x_b`` and ``n`` once for all runs and combines them with per-run
    weights and depths.
    """

    def __init__(self, problem, make_policy, seeds, *, disturbance=None,
                 duration=None, dt=None, disturbance_scale: float = 1.0,
                 actuator_lag: float = 0.0, measurement_noise: float = 0.0):
        pb = as_problem(problem)
        sc = pb.scenario
        _check_options(disturbance_scale, actuator_lag, measurement_noise)
        self.problem = pb
        self.scenario = sc
        self.duration = sc.simulation.duration if duration is None else float(duration)
        self.dt = sc.simulation.dt if dt is None else float(dt)
        self.seeds = [int(s) for s in seeds]
        self.R, self.n = len(self.seeds), sc.system.dim
        self.N = int(round(self.duration / self.dt)) + 1
        self.kind = disturbance or sc.disturbance.kind
        refusal = pb.disturbance_error(self.kind)
        if refusal is not None:
            raise ScenarioError(f"disturbance = {self.kind!r}: {refusal}")
        spec = sc.disturbance.as_kind(self.kind, self.n)
        self.dist = Disturbance(self.kind, self.n, sc.dbar, spec.low, spec.high, spec)
        self.scale, self.noise = float(disturbance_scale), float(measurement_noise)
        self.lag = math.exp(-self.dt / actuator_lag) if actuator_lag > 0 else 0.0
        self.geo = pb.geometry
        self.P = list(sc.system.position)
        self.others = [i for i in range(self.n) if i not in self.P]
        A = sc.system.matrix if sc.system.linear else np.zeros((self.n, self.n))
        self.A = A
        # a drift that is not linear: its batched RK4 step (planner.drift), held inputs
        self.nonlinear = None if pb.drift is None else pb.drift.batch(self.R)
        self.diagonal = bool(np.all(A == np.diag(np.diag(A)))) and self.nonlinear is None
        Phi, Gam = _zoh(A, self.dt)
        self.Phi, self.Gam = Phi, Gam
        if self.diagonal:
            self.phi = np.diag(Phi).copy()[:, None]
            self.gam = np.diag(Gam).copy()[:, None]
            self.a = np.diag(A).copy()[:, None]
        g = sc.gains
        self.k1, self.k2, self.dbar = g.k1, g.k2, sc.dbar
        self.sliding = g.observer == "sliding-mode"
        self.hg = self.dbar ** 2 / g.eps
        region = self.geo.region
        self.disk = isinstance(region, Disk)
        # one point at a time in Python floats (rounded polygons, unions of them and disks)
        self._point_in = getattr(region, "contains_point", None) if not self.geo.moving else None
        if self.geo.moving:     # a disk member needs no rotation: |q - o| = |p - o - c|
            self._disk_in = [sqrt_threshold(float(m.region.radius))
                             if isinstance(m.region, Disk) else None for m in self.geo.members]
        if self.disk:
            self.center = tuple(float(c) for c in region.center)
            self._center2 = np.array(self.center, float)[:, None]
            self.q_in = sqrt_threshold(float(region.radius))
        self._pols = [make_policy(pb) for _ in self.seeds]

    # -- shared geometry ---------------------------------------------------------------------
    def _geometry(self, k0: int):
        """Shared geometry at steps ``k0 .. k0 + chunk`` as Python lists."""
        k1 = min(self.N, k0 + _GEOMETRY_CHUNK + 1)
        t = np.arange(k0, k1) * self.dt
        g = self.geo.path_state(t)
        frames = [self.geo.frame(t, g, m) for m in range(len(self.geo.members))]
        p = g[0]
        oth = self.geo.others_at(t)[0] if self.others else np.zeros((t.size, 0))
        self._g0 = k0
        self._g1 = k1
        # per region member: path point, boundary point and inward normal, as Python lists
        self._G = [[p[:, 0].tolist(), p[:, 1].tolist(), f.point[:, 0].tolist(),
                    f.point[:, 1].tolist(), f.normal[:, 0].tolist(), f.normal[:, 1].tolist()]
                   for f in frames]
        self._O = [oth[:, j].tolist() for j in range(oth.shape[1])]
        # the same numbers as columns, for operations on the two position rows at once
        self._G2 = p[:, :, None].copy()
        self._B2 = np.stack([f.point for f in frames])[..., None]     # (members, steps, 2, 1)
        self._N2 = np.stack([f.normal for f in frames])[..., None]
        if self.geo.moving:     # per member the pose of its frame: translation, cos, sin
            self._pose = []
            for m in self.geo.members:
                c = m.motion.translation(t)[0]
                th = m.motion.angle(t)
                self._pose.append((c[:, 0].tolist(), c[:, 1].tolist(), np.cos(th).tolist(),
                                   np.sin(th).tolist()))

    def shared(self, k: int, member: int = 0):
        """``(gx, gy, bx, by, nx, ny), others`` at step ``k``: path point, boundary point of
        region ``member``, inward normal, non-position components of the reference."""
        if not (self._g0 <= k < self._g1):
            self._geometry(k)
        j = k - self._g0
        G = self._G[member]
        return (G[0][j], G[1][j], G[2][j], G[3][j], G[4][j], G[5][j]), [o[j] for o in self._O]

    def path_point(self, k: int) -> np.ndarray:
        """``g(t_k)`` as a (2, 1) column."""
        if not (self._g0 <= k < self._g1):
            self._geometry(k)
        return self._G2[k - self._g0]

    # -- the per-run reference table -------------------------------------------------------------
    def _load(self, r: int, i: int) -> None:
        """Run ``r`` follows segment ``i`` of its current phase."""
        segs = self._segs[r]
        seg = segs[i]
        wA = 1.0 if seg.start is None else 0.0
        dA = 0.0 if seg.start is None else float(seg.start)
        wB = 1.0 if seg.end is None else 0.0
        dB = 0.0 if seg.end is None else float(seg.end)
        s0 = float(getattr(seg, "slope0", 0.0))
        s1 = float(getattr(seg, "slope1", 0.0))
        row = (float(seg.t0), float(seg.duration), wA, dA, wB - wA, dB - dA, s0, s1,
               int(getattr(seg, "member", 0)))
        old = self._rows[r]
        self._nslope += (s0 != 0.0 or s1 != 0.0) - (old is not None and (old[6] != 0.0
                                                                          or old[7] != 0.0))
        self._rows[r] = row
        self._ptr[r] = i
        (self.T0[r], self.TT[r], self.WA[r], self.DA[r], self.DW[r], self.DD[r], self.S0[r],
         self.S1[r], self.MEM[r]) = row
        self.NXT[r] = float(segs[i + 1].t0) if i + 1 < len(segs) else math.inf
        # a trajectory in the plane (planner.reference.Segment.curve): its own coefficients
        curve = getattr(seg, "curve", None)
        self._ncurve += (curve is not None) - bool(self.CUR[r])
        self.CUR[r] = curve is not None
        self.CC[:, :, r] = 0.0
        if curve is not None:
            c = np.asarray(curve, float)
            self.CC[:c.shape[0], :, r] = c
            self._coef[r] = [tuple(map(float, row)) for row in c]

    def _new_phase(self, r: int) -> None:
        """Take the segments the policy of run ``r`` just appended."""
        segs = self._pols[r].reference.segments
        self._segs[r] = segs[self._seen[r]:]
        self._seen[r] = len(segs)
        self._load(r, 0)

    def _seek(self, r: int, tau: float) -> None:
        """Advance run ``r`` to the segment that holds ``tau`` (the last one starting by it)."""
        segs, i = self._segs[r], self._ptr[r]
        j = i
        while j + 1 < len(segs) and tau >= segs[j + 1].t0:
            j += 1
        if j != i:
            self._load(r, j)

    def _ref_all(self, k: int, out: np.ndarray) -> None:
        """Reference of every run at step ``k`` into ``out`` (n x R)."""
        if self.R <= _SCALAR_RUNS:        # a few runs: Python floats beat array calls
            for r in range(self.R):
                self._ref_one(r, k, out)
            return
        tau = k * self.dt
        if tau >= self._nxt_min:
            for r in np.flatnonzero(self.NXT <= tau):
                self._seek(int(r), tau)
            self._nxt_min = float(self.NXT.min())
        if not (self._g0 <= k < self._g1):
            self._geometry(k)
        jg = k - self._g0
        rb = self._rbuf[0]
        np.subtract(tau, self.T0, out=rb)
        np.divide(rb, self.TT, out=rb)
        np.maximum(rb, 0.0, out=rb)
        np.minimum(rb, 1.0, out=rb)
        s = sigma_value(rb, self.S0, self.S1) if self._nslope else sigma_value(rb)
        if self._B2.shape[0] == 1:
            xb, nin = self._B2[0, jg], self._N2[0, jg]
        else:       # each run's own region: (2, R) columns
            xb, nin = self._B2[self.MEM, jg, :, 0].T, self._N2[self.MEM, jg, :, 0].T
        pos = blend_position(s, xb, nin, self._G2[jg], self.WA, self.DA,
                             self.DW, self.DD)
        i, j = self.P
        out[i], out[j] = pos
        if self._ncurve:        # the runs on a trajectory in the plane
            cur = self.CUR
            tc = np.minimum(np.maximum(tau - self.T0[cur], 0.0), self.TT[cur])
            pc = curve_position([self.CC[k][:, cur] for k in range(CURVE_DEGREE + 1)], tc)
            out[i, cur], out[j, cur] = pc
        for o, val in zip(self.others, self._O):
            out[o] = val[jg]

    def _ref_one(self, r: int, k: int, out: np.ndarray) -> None:
        """Reference of run ``r`` at step ``k`` into column ``r`` of ``out`` (same arithmetic
        as :meth:`_ref_all`, in Python floats)."""
        tau = k * self.dt
        self._seek(r, tau)
        t0, T, wA, dA, dw, dd, s0, s1, member = self._rows[r]
        (gx, gy, bx, by, nx, ny), oth = self.shared(k, member)
        i, j = self.P
        if self.CUR[r]:         # a trajectory in the plane
            tc = min(max(tau - t0, 0.0), T)
            c = self._coef[r]
            out[i, r] = curve_position([q[0] for q in c], tc)
            out[j, r] = curve_position([q[1] for q in c], tc)
        else:
            rr = (tau - t0) / T
            rr = min(max(rr, 0.0), 1.0)
            s = sigma_value(rr, s0, s1)
            out[i, r] = blend_position(s, bx, nx, gx, wA, dA, dw, dd)
            out[j, r] = blend_position(s, by, ny, gy, wA, dA, dw, dd)
        for o, val in zip(self.others, oth):
            out[o, r] = val

    # -- events --------------------------------------------------------------------------------
    def _switch(self, k: int, xh, e2, xr) -> None:
        """Scheduled switches due at step ``k``: measure, plan, take the new reference."""
        tk = k * self.dt
        due = np.flatnonzero(tk >= self.next_switch - _SWITCH_EPS)
        xhs, d2 = xh[:, due], e2[:, due]
        bad = ~(np.isfinite(xhs).all(axis=0) & np.isfinite(d2).all(axis=0))
        if np.any(bad):
            self._sink.diverged(self, k, due[bad])
        d1 = xhs - xr[:, due]
        e1n = np.sqrt(_sum_rows(d1 * d1, 0)).tolist()
        e2n = np.sqrt(_sum_rows(d2 * d2, 0)).tolist()
        with np.errstate(**self._err):      # the caller's floating-point policy for planners
            for m, r in enumerate(due.tolist()):
                pol = self._pols[r]
                ts = float(self.next_switch[r])
                self.switches[r].append((ts, pol.next_kind))
                self.next_switch[r] = pol.switch(ts, e1n[m], e2n[m])
                self._new_phase(r)
                self._ref_one(r, k, xr)
        self._sw_min = float(self.next_switch.min()) - _SWITCH_EPS
        self._nxt_min = float(self.NXT.min())

    def _observe(self, k: int, runs, inside, e2) -> None:
        """Tell the policies that learn (``policy.learner``) of their run's crossing at step
        ``k``, with the position error ``||P e2||`` measured there."""
        i, j = self.P
        for r in runs.tolist():
            pol = self._pols[r]
            if getattr(pol, "learner", None) is not None:
                a, b = float(e2[i, r]), float(e2[j, r])
                pol.observe_crossing(k * self.dt, bool(inside[r]), math.sqrt(a * a + b * b))

    def _diverged(self, t: float, runs) -> None:
        raise SimulationError(f"non-finite state at t = {t:.4f} s in run seed "
                              f"{self.seeds[runs[0]]}: the closed loop diverged")

    def _draw(self, k: int) -> None:
        """Disturbance (and measurement noise) of every run for the block from step ``k``."""
        K = self._block
        steps = min(K, self.N - 1 - k)
        n, R = self.n, self.R
        self._blk0 = k
        if self.dist.kind in ("uniform", "step"):
            # rng.uniform(low, high) is low + (high - low) * rng.random(): the same stream,
            # transformed for all runs at once
            buf = np.empty((R, steps, n))
            for r, rng in enumerate(self._rngs):
                rng.random(out=buf[r])
            D = _transpose(buf, self.dist.high - self.dist.low)
            D += self.dist.low
            if self.dist.kind == "step":     # the mean before the step
                m = min(steps, max(0, self.dist.steps_before(self.dt) - k))
                if m:
                    D[:m] += self.dist.before - 0.5 * (self.dist.low + self.dist.high)
            if self.scale != 1.0:
                D *= self.scale
            self._D = D
        elif self.dist.kind == "gust":
            buf = self.dist.gust_block(self._rngs, self._gust, steps, self.dt)
            self._D = _transpose(buf, self.scale)
        elif self.dist.kind in Disturbance.RANDOM:
            buf = np.empty((R, steps, n))
            for r, rng in enumerate(self._rngs):
                buf[r] = self.dist.block(rng, steps)
            self._D = _transpose(buf, self.scale)
        if self.noise > 0:
            buf = np.empty((R, steps, n))
            for r, rng in enumerate(self._noise_rngs):
                buf[r] = rng.standard_normal((steps, n))
            self._W = _transpose(buf, self.noise)

    def _inside_moving(self, p, out, k):
        """True state inside the moving ``F`` at step ``k``: ``P x`` inside a member at its
        body-frame point ``o + R(-theta)(p - o - c)`` (the pose of the step, shared)."""
        if not (self._g0 <= k < self._g1):
            self._geometry(k)
        j = k - self._g0
        out[:] = False
        for m, pose, q_in in zip(self.geo.members, self._pose, self._disk_in):
            ox, oy = m.centre
            dx = p[0] - (ox + pose[0][j])
            dy = p[1] - (oy + pose[1][j])
            if q_in is not None:
                out |= dx * dx + dy * dy <= q_in
                continue
            co, si = pose[2][j], pose[3][j]
            bx, by = ox + co * dx + si * dy, oy - si * dx + co * dy
            test = getattr(m.region, "contains_point", None)
            if test is not None and self.R <= _SCALAR_INSIDE:
                for r in range(self.R):
                    out[r] |= test(float(bx[r]), float(by[r]))
                continue
            out |= m.region.contains(np.stack([bx, by], axis=-1))
        return out

    def _inside(self, p, out, k=None):
        """True state inside ``F``: ``sd_F(P x) <= 0`` for positions ``p`` (2 x R), at step
        ``k`` when ``F`` moves."""
        if self.geo.moving:
            return self._inside_moving(p, out, k)
        if self.disk and self.R <= _SCALAR_RUNS:
            cx, cy = self.center
            for r in range(self.R):
                dx, dy = float(p[0, r]) - cx, float(p[1, r]) - cy
                out[r] = dx * dx + dy * dy <= self.q_in
            return out
        if self.disk:       # sqrt(dx^2 + dy^2) - radius <= 0, decided without the root
            d, q = self._ibuf
            np.subtract(p, self._center2, out=d)
            d *= d
            np.add(d[0], d[1], out=q)
            return np.less_equal(q, self.q_in, out=out)
        if self._point_in is not None and self.R <= _SCALAR_INSIDE:
            for r in range(self.R):
                out[r] = self._point_in(float(p[0, r]), float(p[1, r]))
            return out
        out[:] = self.geo.region.contains(p.T)      # sd_F <= 0, without the closest points
        return out

    # -- the loop ------------------------------------------------------------------------------
    def run(self, sink, progress=None):
        """Advance all runs over the mission; ``sink`` sees every step (see :func:`simulate`).

        The state of each run is its estimate ``xhat`` and its estimation error
        ``e2 = x - xhat`` (the true state is ``x = xhat + e2``): with the control law of
        docs/DESIGN.md, section 2, the observer correction cancels in ``xhat``, and
        ``e2' = f(x) - f(xhat) + d - v_r`` is integrated directly.
        ``progress(steps)`` is called now and then with the number of steps done.
        """
        sc, n, R, N, dt = self.scenario, self.n, self.R, self.N, self.dt
        x0 = np.asarray(sc.system.x0, float)
        xh0 = np.asarray(sc.system.xhat0, float)
        xh = np.tile(xh0[:, None], (1, R))
        e2 = np.tile((x0 - xh0)[:, None], (1, R))
        self._rngs = [np.random.default_rng(s) for s in self.seeds]
        self._noise_rngs = [np.random.default_rng([7919, s]) for s in self.seeds]
        if self.dist.kind == "gust":
            self._gust = np.stack([self.dist.gust_start(rng) for rng in self._rngs])
        self.switches = [[] for _ in range(R)]
        self._segs, self._rows = [None] * R, [None] * R
        self._ptr, self._seen = [0] * R, [0] * R
        self.T0, self.TT, self.WA, self.DA, self.DW, self.DD, self.S0, self.S1, self.NXT = (
            np.zeros(R) for _ in range(9))
        self.MEM = np.zeros(R, dtype=np.int64)
        self._nslope = 0
        self.CUR = np.zeros(R, bool)
        self.CC = np.zeros((CURVE_DEGREE + 1, 2, R))
        self._coef = [None] * R
        self._ncurve = 0
        self._rbuf = [np.empty(R)]
        self._ibuf = [np.empty((2, R)), np.empty(R)]
        self._g0 = self._g1 = -1
        self.next_switch = np.zeros(R)
        xr0, xr1 = np.zeros((n, R)), np.zeros((n, R))
        for r, pol in enumerate(self._pols):
            start = np.asarray(pol.start_point(0.0), float)
            e1n = math.sqrt(float(_sum_rows((xh[:, r] - start) ** 2, 0)))
            e2n = math.sqrt(float(_sum_rows(e2[:, r] ** 2, 0)))
            self.switches[r].append((0.0, pol.next_kind))
            self.next_switch[r] = pol.begin(0.0, e1n, e2n)
            self._new_phase(r)
        self._sw_min = float(self.next_switch.min()) - _SWITCH_EPS
        self._nxt_min = float(self.NXT.min())
        self._ref_all(0, xr0)
        self._block = max(64, min(4096, (1 << 20) // max(1, R * n)))
        self._blk0, self._D, self._W = -(1 << 62), None, None
        random = self.dist.kind in Disturbance.RANDOM
        adversarial = self.dist.kind == "adversarial"
        e1, vr, v, w, tmp, adv = (np.empty((n, R)) for _ in range(6))
        xpos = np.empty((2, R))
        vp = np.zeros((n, R)) if self.lag > 0 else None
        fast = self.diagonal and vp is None
        nl = self.nonlinear
        if fast:
            # xhat_{k+1} = c1 xhat + c2 (xbar_{k+1} - xbar_k) + c3 xbar_k: the ZOH of
            # xhat' = A xhat + xbar' - A xhat - k1 (xhat - xbar) with xbar' the increment
            c1 = self.phi - self.gam * (self.a + self.k1)
            c2 = self.gam / dt
            c3 = self.gam * self.k1
        ins = [np.empty(R, dtype=bool), np.empty(R, dtype=bool)]
        chg = np.empty(R, dtype=bool)
        k1, k2, dbar, kv = self.k1, self.k2, self.dbar, self.k2 + self.hg
        i, j = self.P
        adjacent = j == i + 1
        self._sink = sink
        self._err = np.geterr()
        sink.start(self)
        done = 0
        with np.errstate(over="ignore", invalid="ignore"):
            for k in range(N):
                if k * dt >= self._sw_min:
                    self._switch(k, xh, e2, xr0)
                if adjacent:
                    np.add(xh[i:i + 2], e2[i:i + 2], out=xpos)
                else:
                    np.add(xh[[i, j]], e2[[i, j]], out=xpos)
                inside = self._inside(xpos, ins[k & 1], k)
                if k > 0:
                    np.not_equal(inside, ins[(k - 1) & 1], out=chg)
                    if chg.any():
                        runs = np.flatnonzero(chg)
                        sink.cross(k, runs, inside)
                        self._observe(k, runs, inside, e2)
                sink.step(k, xh, e2, xr0, inside, xpos)
                if k == N - 1:
                    break
                if k - self._blk0 >= self._block:
                    self._check_finite(k, xh, e2)
                    self._draw(k)
                    if progress is not None:
                        progress(k - done)
                        done = k
                jd = k - self._blk0
                self._ref_all(k + 1, xr1)
                # observer correction v_r (inside F only), on the measured e2
                e2m = e2 if self.noise == 0 else np.add(e2, self._W[jd], out=tmp)
                if self.sliding:
                    np.sign(e2m, out=vr)
                    vr *= dbar
                    np.multiply(e2m, k2, out=v)
                    vr += v
                else:
                    np.multiply(e2m, kv, out=vr)
                np.multiply(vr, inside, out=vr)
                # the disturbance d, then tmp = d - v_r
                if random:
                    np.subtract(self._D[jd], vr, out=tmp)
                elif adversarial:       # d = dbar e2 / |e2| (0 where e2 = 0), in place
                    np.multiply(e2, e2, out=adv)
                    nrm = adv[0] + adv[1]
                    for row in adv[2:]:     # the order of _sum_rows
                        nrm += row
                    np.sqrt(nrm, out=nrm)
                    np.multiply(e2, dbar, out=adv)
                    if (nrm > 0).all():
                        adv /= nrm
                    else:
                        adv[:] = np.where(nrm > 0, adv / np.where(nrm > 0, nrm, 1.0), 0.0)
                    if self.scale != 1.0:
                        adv *= self.scale
                    np.subtract(adv, vr, out=tmp)
                else:
                    np.negative(vr, out=tmp)
                if fast:
                    np.subtract(xr1, xr0, out=w)
                    w *= c2
                    np.multiply(xr0, c3, out=v)
                    w += v
                    xh *= c1
                    xh += w
                    # e2' = A e2 + d - v_r
                    tmp *= self.gam
                    e2 *= self.phi
                    e2 += tmp
                    xr0, xr1 = xr1, xr0
                    continue
                # general drift or actuator lag: v = xbar' - f(xhat) - k1 e1 - v_r
                np.subtract(xr1, xr0, out=w)
                w /= dt
                if nl is not None:              # w = xbar' - k1 e1; the step subtracts f
                    np.subtract(xh, xr0, out=e1)
                    e1 *= k1
                    w -= e1
                    if vp is not None:
                        nl.f(xh, k * dt, v)
                        np.subtract(w, v, out=v)
                        v -= vr
                        self._lagged(vp, v, tmp, k)
                    nl.step(xh, e2, w, tmp, k * dt, dt)
                    xr0, xr1 = xr1, xr0
                    continue
                if self.diagonal:
                    np.multiply(xh, self.a, out=v)
                else:
                    _matvec(self.A, xh, v)
                w -= v
                np.subtract(xh, xr0, out=e1)
                e1 *= k1
                w -= e1                         # w = v + v_r
                if vp is not None:              # applied v lags the commanded one
                    np.subtract(w, vr, out=v)
                    self._lagged(vp, v, tmp, k)
                if self.diagonal:
                    xh *= self.phi
                    w *= self.gam
                    xh += w
                    e2 *= self.phi
                    tmp *= self.gam
                    e2 += tmp
                else:
                    _matvec(self.Phi, xh, v)
                    _matvec(self.Gam, w, xh)
                    xh += v
                    _matvec(self.Phi, e2, v)
                    _matvec(self.Gam, tmp, e2)
                    e2 += v
                xr0, xr1 = xr1, xr0
        self._check_finite(N - 1, xh, e2)
        if progress is not None:
            progress(N - 1 - done)
        return sink.finish(self)

    def _lagged(self, vp, v, tmp, k: int) -> None:
        """The actuator lag: the applied ``vp`` follows the commanded ``v`` (first order, started
        at it), and the step's input ``tmp`` takes the difference ``vp - v``, in place."""
        if k == 0:
            vp[...] = v
        else:
            vp *= self.lag
            vp += (1.0 - self.lag) * v
        tmp += vp
        tmp -= v

    def _check_finite(self, k: int, xh, e2) -> None:
        ok = np.isfinite(xh).all(0) & np.isfinite(e2).all(0)
        if not ok.all():
            self._sink.diverged(self, k, np.flatnonzero(~ok))

    @property
    def policies(self) -> list:
        """The runs' policies."""
        return self._pols


class _LogSink:
    """Keeps every sample of every run and returns :class:`SimLog` objects."""

    def start(self, b: Batch) -> None:
        n, R, N = b.n, b.R, b.N
        # run-major, so that each run's log is a contiguous view (no copy at the end); the
        # true state x = xhat + e2 and |e2|^2 are formed once at the end, by the same
        # arithmetic as at each step
        self.XH = np.empty((R, N, n))
        self.E2 = np.empty((R, N, n))
        self.XB = np.empty((R, N, n))
        self.INS = np.empty((R, N), dtype=bool)
        self.crossings = [[] for _ in range(R)]
        self.dt = b.dt

    def cross(self, k: int, runs, inside) -> None:
        t = float(k * self.dt)
        for r in runs.tolist():
            self.crossings[r].append((t, "in" if inside[r] else "out"))

    def step(self, k, xh, e2, xr, inside, xpos) -> None:
        self.XH[:, k] = xh.T
        self.E2[:, k] = e2.T
        self.XB[:, k] = xr.T
        self.INS[:, k] = inside

    def diverged(self, b: Batch, k: int, bad) -> None:
        """Report the first logged step with a non-finite state (at most step ``k``)."""
        first = {}
        for r in np.asarray(bad).tolist():
            x = self.XH[r, :k] + self.E2[r, :k]
            ok = np.isfinite(x).all(1) & np.isfinite(self.XH[r, :k]).all(1)
            first[r] = k if ok.all() else int(np.argmin(ok))
        r = min(first, key=first.get)
        b._diverged(float(first[r] * b.dt), [r])

    def finish(self, b: Batch) -> list:
        t = np.arange(b.N) * b.dt
        logs = []
        for r in range(b.R):
            xh, e2, xb = self.XH[r], self.E2[r], self.XB[r]
            x = xh + e2
            d1 = xh - xb
            s1, s2 = _sum_rows(d1 * d1, 1), _sum_rows(e2 * e2, 1)
            V = 0.5 * (s1 + s2)
            logs.append(SimLog(t, x, xh, xb, self.INS[r], np.sqrt(s1), np.sqrt(s2), V,
                               self.crossings[r], b.switches[r], b.policies[r], b.seeds[r],
                               b.kind))
        return logs


def disturbance_met(log, problem):
    """The disturbance a run met at its steps outside ``F``: ``(t, d)``, recovered from the
    log. Outside ``F`` the observer is off and the loop is exact over a step,
    ``e2_{k+1} = Phi e2_k + Gamma d_k`` (zero-order hold), so ``d_k = Gamma^-1 (e2_{k+1} -
    Phi e2_k)`` (runs without actuator lag nor measurement noise; ``e2 = x - xhat``).

    Examples
    --------
    >>> from planner import SmootherstepPolicy
    >>> log, = simulate("paper-simulation", SmootherstepPolicy, duration=5.0)
    >>> t, d = disturbance_met(log, "paper-simulation")
    >>> bool(d.min() > -1e-9 and d.max() < 0.06 + 1e-9), len(t) > 1000
    (True, True)
    """
    pb = as_problem(problem)
    dt = float(log.t[1] - log.t[0])
    Phi, Gam = _zoh(pb.scenario.system.matrix, dt)
    e2 = log.x - log.xhat
    out = ~log.inside[:-1]
    step = e2[1:][out] - e2[:-1][out] @ Phi.T
    return log.t[:-1][out], np.linalg.solve(Gam, step.T).T


def simulate(problem, make_policy, *, seeds=(0,), disturbance: str | None = None,
             duration: float | None = None, dt: float | None = None,
             disturbance_scale: float = 1.0, actuator_lag: float = 0.0,
             measurement_noise: float = 0.0, progress: bool | None = False):
    """Run the closed loop for several seeds at once.

    Parameters
    ----------
    problem : Problem
        The compiled scenario (a Scenario, a built-in name or a TOML path is compiled).
    make_policy : callable
        ``make_policy(problem) -> Policy``, called once per run.
    seeds : sequence of int
        One run per seed (its disturbance and measurement-noise streams).
    disturbance : str, optional
        Override the scenario's disturbance kind (``"adversarial"``, ...; a gust or a step
        takes the scenario's range, :meth:`planner.scenario.Disturbance.as_kind`).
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
    progress : bool, optional
        Progress on stderr over the system-steps (:func:`sim.progress.progress_bar`): ``None``
        a bar on a terminal, else a line at most every few seconds; ``False`` (default) none.

    Returns
    -------
    list of SimLog

    Notes
    -----
    Every sample is kept; for many runs or long missions use
    :func:`sim.montecarlo.montecarlo`, which keeps only the figures and gives the same ones.

    Examples
    --------
    >>> from planner import SmootherstepPolicy
    >>> log, = simulate("paper-simulation", SmootherstepPolicy, duration=3.0)
    >>> bool(log.V[-1] < log.V[0])
    True
    """
    pb = as_problem(problem)
    sc = pb.scenario
    _check_options(disturbance_scale, actuator_lag, measurement_noise)
    duration = sc.simulation.duration if duration is None else float(duration)
    dt = sc.simulation.dt if dt is None else float(dt)
    seeds = list(seeds)
    R, n = len(seeds), sc.system.dim
    N = int(round(duration / dt)) + 1
    if R * N * n * 3 > MAX_SAMPLES:
        raise SimulationError(f"simulation too large: {R} runs x {N} steps x {n} states would "
                              f"need about {R * N * n * 24 / 2**30:.1f} GiB; shorten the duration, "
                              f"enlarge dt, use fewer runs or sim.montecarlo (no logs)")
    if R == 0:
        return []
    b = Batch(pb, make_policy, seeds, disturbance=disturbance, duration=duration, dt=dt,
              disturbance_scale=disturbance_scale, actuator_lag=actuator_lag,
              measurement_noise=measurement_noise)
    bar = progress_bar(R * (N - 1), "step", "closed loop", progress)
    try:
        return b.run(_LogSink(), progress=(lambda m: bar.update(m * R)) if bar else None)
    finally:
        if bar is not None:
            bar.close()
