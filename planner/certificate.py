"""The certificate of DESIGN section 4: worst-case error bounds propagated along a reference.

It evaluates the reference itself on a fine grid and shares no code with the NLP's symbolic
constraints. The tight norm bounds are used whatever method planned the reference, since they
are the sharpest valid ones: a plan certified here is safe for every disturbance within
``dbar``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from .bounds import BoundModel
from .reference import PHASES, Reference
from .scenario import Scenario

__all__ = ["Certificate", "certify", "phase_intervals", "propagate_e2", "propagate_e2_loop"]

_STABLE = {PHASES.index("stable"), PHASES.index("hold")}


@dataclass(frozen=True)
class Certificate:
    """Outcome of :func:`certify`.

    Attributes
    ----------
    passed : bool
        All four conditions hold.
    margins : dict
        ``V_M`` (``V_M - max Vbar``), ``inside`` (smallest depth of the state's reach while a
        stable phase must stay inside, m), ``cushion`` (smallest depth of the reach at the end
        of an excursion, m), ``outside`` (smallest distance to ``F`` of the reach while on the
        path, m), ``speed`` and ``accel`` (limit minus peak, or ``None``), all ``>= 0`` when
        passed.
    failures : tuple of str
        One line per failed condition, with its numbers.
    t, E1, E2, Vbar, certain : numpy arrays
        The grid and the propagated bounds (``certain``: the state is certainly inside).
    peak_speed, peak_accel : float
        Of the reference's position components.
    """

    passed: bool
    margins: dict
    failures: tuple
    t: np.ndarray = field(repr=False)
    E1: np.ndarray = field(repr=False)
    E2: np.ndarray = field(repr=False)
    Vbar: np.ndarray = field(repr=False)
    certain: np.ndarray = field(repr=False)
    peak_speed: float = 0.0
    peak_accel: float = 0.0

    def summary(self) -> dict:
        """JSON-ready summary: passed, margins, failures, peaks."""
        return {"passed": bool(self.passed),
                "margins": {k: (None if v is None else float(v)) for k, v in self.margins.items()},
                "failures": list(self.failures), "peak_speed": float(self.peak_speed),
                "peak_accel": float(self.peak_accel)}


def _status(sd, E1, E2, k):
    """Certainly inside over step ``k`` (both ends), with ``E2`` at the step's start."""
    return (sd[k] + E1[k] + E2 <= 0.0) & (sd[k + 1] + E1[k + 1] + E2 <= 0.0)


def propagate_e2_loop(bm: BoundModel, grid, sd, E1, E2_0):
    """Step-by-step propagation of the ``||e2||`` bound (reference implementation)."""
    E2 = np.empty_like(grid)
    certain = np.zeros(grid.size, dtype=bool)
    E2[0] = E2_0
    h = np.diff(grid)
    for k in range(grid.size - 1):
        ok = bool(_status(sd, E1, E2[k], k))
        certain[k] = ok
        E2[k + 1] = bm.tight_e2_in(E2[k], h[k]) if ok else bm.tight_e2_out(E2[k], h[k])
    certain[-1] = sd[-1] + E1[-1] + E2[-1] <= 0.0
    return E2, certain


def propagate_e2(bm: BoundModel, grid, sd, E1, E2_0, max_runs: int = 200):
    """Propagate the ``||e2||`` bound along the grid: the inside law while certainly inside.

    The same result as :func:`propagate_e2_loop`, run by run: while the status holds, ``E2``
    follows one closed-form law from the run's start (the laws compose exactly), so each run
    is one vectorised pass. Falls back to the loop when the status flips too often.
    """
    n = grid.size
    E2 = np.empty(n)
    certain = np.zeros(n, dtype=bool)
    E2[0] = E2_0
    k, runs = 0, 0
    while k < n - 1:
        runs += 1
        if runs > max_runs:
            return propagate_e2_loop(bm, grid, sd, E1, E2_0)
        c = bool(_status(sd, E1, E2[k], k))
        law = bm.tight_e2_in if c else bm.tight_e2_out
        e2 = law(E2[k], grid[k:] - grid[k])          # E2 at j = k..n-1 under this law
        st = _status(sd[k:], E1[k:], e2[:-1], np.arange(n - 1 - k))
        flips = np.flatnonzero(st != c)
        end = k + (flips[0] if flips.size else n - 1 - k)   # first step with another status
        E2[k + 1:end + 1] = e2[1:end - k + 1]
        certain[k:end] = c
        k = end
    certain[-1] = sd[-1] + E1[-1] + E2[-1] <= 0.0
    return E2, certain


def _failure_time(message: str) -> float:
    """The first time a failure line names (``t = ...`` or a phase ``[a, b]``), else inf."""
    m = re.search(r"t = (-?[\d.]+)|\[(-?[\d.]+),", message)
    return float(m.group(1) or m.group(2)) if m else math.inf


def phase_intervals(reference: Reference):
    """Consecutive ``("stable"|"excursion", t0, t1)`` intervals of a reference."""
    out = []
    for seg in reference.segments:
        kind = "stable" if seg.phase in ("stable", "hold") else "excursion"
        if out and out[-1][0] == kind:
            out[-1] = (kind, out[-1][1], seg.t1)
        else:
            out.append((kind, seg.t0, seg.t1))
    return out


def certify(reference: Reference, scenario: Scenario, E1_0: float, E2_0: float, *,
            t0: float | None = None, t1: float | None = None, limits=None, dt: float = 1e-3,
            first_stable_relaxed: bool | None = None) -> Certificate:
    """Check conditions 1-4 of DESIGN section 4 on ``reference`` from the bounds at ``t0``,
    and a fifth: while on the path the state is certainly outside ``F`` (it cannot touch ``F``
    and leave again before ``V`` has fallen to ``V_T``).

    Parameters
    ----------
    reference : Reference
    scenario : Scenario
    E1_0, E2_0 : float
        Bounds on ``||e1(t0)||`` and ``||e2(t0)||``.
    t0, t1 : float, optional
        The interval checked (default: the whole reference).
    limits : Limits, optional
        Speed and acceleration limits (default: the scenario's).
    dt : float
        Grid step (s); the grid also contains every segment end.
    first_stable_relaxed : bool, optional
        Condition 1 starts after the first stable phase (the initial ``V`` may exceed ``V_M``).
        Default: when the check starts at the reference's start.

    Examples
    --------
    >>> from planner.scenario import BUILTIN_SCENARIOS
    >>> from planner.reference import Geometry, Segment
    >>> sc = BUILTIN_SCENARIOS["paper-simulation"]()
    >>> ref = Reference(Geometry.from_scenario(sc), [Segment(0.0, 1.0, 0.9, 0.5, "stable")])
    >>> certify(ref, sc, 0.01, 0.01).passed
    True
    """
    bm = BoundModel.from_scenario(scenario, method="tight")
    limits = scenario.limits if limits is None else limits
    t0 = reference.t_start if t0 is None else t0
    t1 = reference.t_end if t1 is None else t1
    if first_stable_relaxed is None:
        first_stable_relaxed = abs(t0 - reference.t_start) < 1e-12
    knots = [s.t0 for s in reference.segments] + [reference.t_end]
    n = max(2, int(math.ceil((t1 - t0) / dt)) + 1)
    grid = np.unique(np.concatenate([np.linspace(t0, t1, n),
                                     [k for k in knots if t0 <= k <= t1]]))
    x, xd, xdd, ph = reference.sample(grid)
    i, j = reference.geometry.position
    pos = x[:, [i, j]]
    sd = reference.geometry.region.signed_distance(pos)[:, 0]
    E1 = bm.tight_e1(E1_0, grid - t0)
    E2, certain = propagate_e2(bm, grid, sd, E1, E2_0)
    Vbar = bm.V(E1, E2)
    depth_margin = -(sd + E1 + E2)

    failures = []
    margins: dict = {"V_M": math.inf, "inside": math.inf, "cushion": math.inf,
                     "outside": None,
                     "speed": None, "accel": None}
    tol = 1e-9
    intervals = [(k, max(a, t0), min(b, t1)) for k, a, b in phase_intervals(reference)
                 if b > t0 and a < t1]
    # condition 1: Vbar <= V_M after the first stable phase
    start1 = t0
    if first_stable_relaxed and intervals and intervals[0][0] == "stable":
        start1 = intervals[0][2]
    m1 = grid >= start1 - 1e-12
    if np.any(m1):
        k = int(np.argmax(np.where(m1, Vbar, -np.inf)))
        margins["V_M"] = scenario.bounds.V_M - Vbar[k]
        if margins["V_M"] < -tol:
            failures.append(f"condition 1: Vbar reaches {Vbar[k]:.4g} > V_M = "
                            f"{scenario.bounds.V_M:g} at t = {grid[k]:.3f} s")
    for n_ph, (kind, a, b) in enumerate(intervals):
        mask = (grid >= a - 1e-12) & (grid <= b + 1e-12)
        idx = np.flatnonzero(mask)
        if kind == "stable":
            # condition 2: certainly inside until Vbar <= V_T, reached within the phase
            cert_idx = idx[certain[idx]]
            if cert_idx.size == 0:
                failures.append(f"condition 2: the state is never certainly inside during the "
                                f"stable phase [{a:.3f}, {b:.3f}] s")
                margins["inside"] = min(margins["inside"], float(np.max(depth_margin[idx])))
                continue
            kc = cert_idx[0]
            after = idx[idx >= kc]
            low = after[Vbar[after] <= scenario.bounds.V_T * (1 + 1e-9)]
            if low.size == 0:
                failures.append(f"condition 2: Vbar only falls to {Vbar[after].min():.4g} "
                                f"> V_T = {scenario.bounds.V_T:g} in the stable phase "
                                f"[{a:.3f}, {b:.3f}] s")
                margins["inside"] = min(margins["inside"], -math.inf)
                continue
            ks = low[0]
            window = np.arange(kc, ks + 1)
            mwin = float(np.min(depth_margin[window]))
            margins["inside"] = min(margins["inside"], mwin)
            if not np.all(certain[window[:-1]]):
                kbad = window[:-1][~certain[window[:-1]]][0]
                failures.append(f"condition 2: the state may leave F at t = {grid[kbad]:.3f} s "
                                f"before Vbar <= V_T (reach {E1[kbad] + E2[kbad]:.4f} m, depth "
                                f"{-sd[kbad]:.4f} m)")
        else:
            # condition 3: the excursion ends certainly inside (the cushion constraint)
            if n_ph + 1 < len(intervals):
                kend = idx[-1]
                margins["cushion"] = min(margins["cushion"], float(depth_margin[kend]))
                if depth_margin[kend] < -tol:
                    failures.append(f"condition 3: the excursion ending at t = {grid[kend]:.3f} s "
                                    f"leaves a reach of {E1[kend] + E2[kend]:.4f} m at depth "
                                    f"{-sd[kend]:.4f} m")
    # condition 5 (ours): on the path the state is certainly outside F, so it cannot touch F
    # and leave it again before V has fallen to V_T (an unplanned, too short stay)
    on_path = ph == PHASES.index("path")
    if np.any(on_path):
        out_margin = sd - (E1 + E2)
        k = int(np.argmin(np.where(on_path, out_margin, np.inf)))
        margins["outside"] = float(out_margin[k])
        if out_margin[k] < -tol:
            failures.append(f"condition 5: on the path at t = {grid[k]:.3f} s the reach "
                            f"{E1[k] + E2[k]:.4f} m exceeds the distance to F {sd[k]:.4f} m: "
                            f"the state may touch F")
    speed = np.linalg.norm(xd[:, [i, j]], axis=1)
    accel = np.linalg.norm(xdd[:, [i, j]], axis=1)
    peak_v, peak_a = float(speed.max()), float(accel.max())
    for name, peak, lim in (("speed", peak_v, limits.speed), ("accel", peak_a, limits.accel)):
        if lim is not None:
            margins[name] = lim - peak
            if peak > lim * (1 + 1e-6):
                failures.append(f"condition 4: peak {name} {peak:.4g} exceeds the limit {lim:g}")
    for key in ("V_M", "inside", "cushion"):
        if margins[key] == math.inf:
            margins[key] = None
    failures.sort(key=_failure_time)   # earliest first: the cause before its consequences
    if len(failures) > 6:   # a failure early in a plan cascades through the later phases
        failures = failures[:5] + [f"... and {len(failures) - 5} more failures after these"]
    return Certificate(not failures, margins, tuple(failures), grid, E1, E2, Vbar, certain,
                       peak_v, peak_a)
