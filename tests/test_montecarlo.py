"""Batched Monte Carlo: the same figures as logged runs, per-seed reproducibility, the engine
against a plain per-step loop, references with end slopes, divergence."""

import math

import numpy as np
import pytest

from planner import SmootherstepPolicy
from planner.policy import PhaseRecord, Policy
from planner.reference import PATH, Segment
from sim import SimulationError, simulate
from sim.closed_loop import _zoh
from sim.metrics import FIGURES, TIMED, figures
from sim.montecarlo import montecarlo


def same(a, b) -> bool:
    """Figures equal exactly (nan equal to nan), timing figures aside."""
    a, b = a.as_dict(), b.as_dict()
    return all(a[k] == b[k] or (math.isnan(a[k]) and math.isnan(b[k]))
               for k in FIGURES if k not in TIMED)


@pytest.mark.parametrize("kind, extra", [
    ("uniform", {}),
    pytest.param("bounded", {"measurement_noise": 0.003}, marks=pytest.mark.slow),   # 1.2 s
    pytest.param("adversarial", {"actuator_lag": 0.01}, marks=pytest.mark.slow),
])
def test_montecarlo_figures_equal_figures_of_logged_runs(paper_sim, kind, extra):
    sc = paper_sim.replace(disturbance__bound=paper_sim.dbar) if kind == "bounded" else paper_sim
    seeds = [3, 4, 5]
    mc = montecarlo(sc, SmootherstepPolicy, seeds, kind, duration=5.0, progress=False, **extra)
    assert mc.seeds == seeds and mc.system_steps == 3 * 5000
    for seed, got in zip(seeds, mc.figures):
        log, = simulate(sc, SmootherstepPolicy, seeds=[seed], disturbance=kind, duration=5.0,
                        **extra)
        assert len(log.crossings) >= 3           # out, in and out again: a whole cycle
        want = figures(log, sc)
        assert list(got.as_dict()) == list(FIGURES)
        assert same(got, want), (got, want)


def test_figures_equal_when_no_run_leaves_f(paper_sim):
    mc = montecarlo(paper_sim, SmootherstepPolicy, [0, 1, 2], duration=0.5, progress=False)
    for seed, got in zip([0, 1, 2], mc.figures):
        log, = simulate(paper_sim, SmootherstepPolicy, seeds=[seed], duration=0.5)
        assert not log.crossings and same(got, figures(log, paper_sim))
        assert got.max_V == pytest.approx(float(log.V.max()))


def test_each_run_depends_only_on_its_seed(paper_sim):
    seeds = [11, 2, 7, 5]
    kw = dict(duration=3.0, progress=False, measurement_noise=0.002)
    together = montecarlo(paper_sim, SmootherstepPolicy, seeds, **kw).figures
    alone = montecarlo(paper_sim, SmootherstepPolicy, seeds, batch=1, **kw).figures
    forked = montecarlo(paper_sim, SmootherstepPolicy, seeds, batch=2, workers=2, **kw).figures
    for a, b, c in zip(together, alone, forked):
        assert same(a, b) and same(a, c)
    logs = simulate(paper_sim, SmootherstepPolicy, seeds=seeds, duration=3.0,
                    measurement_noise=0.002)
    single, = simulate(paper_sim, SmootherstepPolicy, seeds=[7], duration=3.0,
                       measurement_noise=0.002)
    assert np.array_equal(single.x, logs[2].x) and np.array_equal(single.V, logs[2].V)


def test_engine_equals_a_plain_per_step_loop(paper_sim):
    """The batched engine against the closed loop of docs/DESIGN.md, section 2, written step by
    step, with the planner's own reference and one uniform draw per step from the run's
    generator."""
    sc, seed, T = paper_sim, 4, 3.0
    log, = simulate(sc, SmootherstepPolicy, seeds=[seed], duration=T)
    pol = SmootherstepPolicy(sc)
    dt, n = sc.simulation.dt, sc.system.dim
    N = int(round(T / dt)) + 1
    t = np.arange(N) * dt
    A = sc.system.matrix
    Phi, Gam = _zoh(A, dt)
    k1, k2, dbar = sc.gains.k1, sc.gains.k2, sc.dbar
    rng = np.random.default_rng(seed)
    x, xh = np.array(sc.system.x0, float), np.array(sc.system.xhat0, float)
    start = pol.start_point(0.0)
    t_next = pol.begin(0.0, np.linalg.norm(xh - start), np.linalg.norm(x - xh))
    F = pol.geometry.region
    X = np.zeros((N, n))
    for k in range(N):
        if t[k] >= t_next - 1e-9:
            xb = pol.reference.sample([t[k]])[0][0]
            t_next = pol.switch(t_next, np.linalg.norm(xh - xb), np.linalg.norm(x - xh))
        X[k] = x
        if k == N - 1:
            break
        xb0, xb1 = pol.reference.sample([t[k], t[k + 1]])[0]
        e1, e2 = xh - xb0, x - xh
        inside = F.signed_distance(x[:2]) <= 0
        vr = (k2 * e2 + dbar * np.sign(e2)) if inside else 0.0 * e2
        v = (xb1 - xb0) / dt - A @ xh - k1 * e1 - vr
        d = rng.uniform(sc.disturbance.low, sc.disturbance.high, size=n)
        x, xh = Phi @ x + Gam @ (v + d), Phi @ xh + Gam @ (v + vr)
    assert log.x == pytest.approx(X, abs=1e-9)
    assert [s for s, _ in log.switches] == pytest.approx([r.t0 for r in pol.schedule])


class _SlopedPolicy(Policy):
    """Fixed phases whose blends have free end slopes (the NLP's quintic family)."""

    name = "sloped"

    def plan_stable(self, t, e1, e2):
        segs = [Segment(t, t + 0.4, self.depth, 0.7, "stable", 0.5, -0.3),
                Segment(t + 0.4, t + 0.45, 0.7, 0.7, "hold")]
        self.depth = 0.7
        return segs, PhaseRecord("stable", t, 0.45, e1, e2, 0.0, exit_depth=0.7)

    def plan_excursion(self, t, e1, e2):
        segs = [Segment(t, t + 0.3, self.depth, PATH, "exit", 1.2, 0.4),
                Segment(t + 0.3, t + 0.5, PATH, PATH, "path"),
                Segment(t + 0.5, t + 0.8, PATH, 0.8, "return", 0.2, 0.9)]
        self.depth = 0.8
        return segs, PhaseRecord("excursion", t, 0.8, e1, e2, 1.0, weights=(0.375, 0.25, 0.375),
                                 cushion=0.8)


def test_batched_reference_equals_the_planners_reference(paper_sim):
    logs = simulate(paper_sim, _SlopedPolicy, seeds=[0, 1], duration=4.0, disturbance="none")
    for log in logs:
        want = log.policy.reference.sample(log.t)[0]
        assert np.max(np.abs(log.xbar - want)) < 1e-12
    mc = montecarlo(paper_sim, _SlopedPolicy, [0, 1], "none", duration=4.0, progress=False)
    assert same(mc.figures[1], figures(logs[1], paper_sim))


class _HoldPolicy(Policy):
    """Holds the cushion point for ever: no replanning."""

    def plan_stable(self, t, e1, e2):
        return [Segment(t, t + 1e4, self.depth, self.depth, "hold")], PhaseRecord(
            "stable", t, 1e4, e1, e2, 0.0)


def test_divergence_is_a_simulation_error(paper_sim):
    # k1 dt = 2.4: the discrete tracking loop is unstable (e1 grows 1.95 times a step)
    for run in (lambda: simulate(paper_sim, _HoldPolicy, duration=2000.0, dt=0.8),
                lambda: montecarlo(paper_sim, _HoldPolicy, [0, 1], duration=4000.0, dt=0.8,
                                   progress=False)):
        with pytest.raises(SimulationError, match="diverged"):
            run()
