"""The benchmarks: NLP replanning and offline planning, closed-loop throughput, Monte Carlo,
and the baselines (SciPy SLSQP, SciPy solve_ivp, the closed-form smootherstep design).

Each function is plain and parametrised, returns a dict of measured numbers and leaves the
verdict to :mod:`benchmarks.__main__`. Timings are wall times on the machine as it is
(shared: report medians).
"""

from __future__ import annotations

import math
import os
import time

import numpy as np

from planner import SmootherstepPolicy, as_problem
from planner import nlp
from planner.nlp import cache as program_cache
from planner.plan import online_policy
from sim import simulate
from sim.metrics import TIMED
from sim.montecarlo import montecarlo

from .harness import Timing, repeat, timed
from .ivp import simulate_ivp
from .slsqp import VARIABLES, SlsqpExcursion, phases_vector

__all__ = ["VMAX", "AMAX", "exit_states", "replan_nlp", "replan_smootherstep",
           "replan_slsqp", "offline_planning", "offline_variants", "throughput_single",
           "throughput_batched", "ivp_baseline", "whole_switch", "codegen_agreement",
           "montecarlo_nlp_1000", "montecarlo_both", "extrapolate_nlp", "montecarlo_distributed",
           "project_workers", "growth_exponent", "local_slopes", "SCALING_FROM",
           "NEW_SCENARIOS", "closed_loop_limits", "optimal_exits", "excursion_switches",
           "replan_optimal", "replan_optimal_all", "offline_optimal", "peer_states",
           "rockit_peer"]

VMAX, AMAX = 5.54, 37.6
"""The smootherstep design's own peak reference speed (m/s) and acceleration (m/s^2) on
``paper-simulation``: the NLP's limits in the fair comparison."""

SCENARIO = "paper-simulation"


def _scenario():
    return as_problem(SCENARIO)


def exit_states(count: int, *, seed: int = 0, cycle: float = 2.9):
    """Typical measured states at successive exits: ``(t0, E1, E2, depth)``.

    As the closed loop meets them after a certified stable phase (``Vbar <= V_T``, the state
    certainly inside): ``E1 ~ 1e-3``, ``E2`` uniform on ``[0.003, 0.014]``, the reference
    ``0.03`` to ``0.06`` m deep, one cycle apart.
    """
    rng = np.random.default_rng(seed)
    return [(cycle * (k + 1), 1e-3 * rng.uniform(0.5, 1.5), rng.uniform(0.003, 0.014),
             rng.uniform(0.03, 0.06)) for k in range(count)]


def replan_nlp(*, solves: int = 200, cold: int = 10, pattern: str | None = None,
               vmax: float = VMAX, amax: float = AMAX, transitions: str = "paper-blends") -> dict:
    """Online replanning latency of the NLP design at an exit.

    A program over ``"XS" * horizon`` (built once), solved at ``solves`` successive exits
    warm-started from the last solve, and ``cold`` times from the initial guess.
    ``transitions`` selects the NLP family (:class:`planner.nlp.NlpOptions`).

    Returns
    -------
    dict
        ``build_ms``, ``first_ms`` (the first solve after the build), ``cold`` and ``warm``
        (timing summaries, ms, of the solve as the program reports it, and ``*_wall`` of the
        whole ``solve`` call), ``failures``, ``iterations_median``, ``warm_statuses``
        (how the warm solves ended: IPOPT's status or the program's fast path), ``pattern``.
    """
    sc = _scenario()
    pattern = pattern or "XS" * sc.design.horizon
    prog, build = timed(nlp.ExcursionProgram, sc, pattern,
                        nlp.NlpOptions(transitions=transitions))
    states = exit_states(solves + cold)
    t0, E1, E2, depth = states[0]
    first, _ = timed(prog.solve, t0, E1, E2, depth, vmax=vmax, amax=amax)
    cold_ms, cold_wall = [], []
    for t0, E1, E2, depth in states[solves:]:
        sol, w = timed(prog.solve, t0, E1, E2, depth, vmax=vmax, amax=amax)
        cold_ms.append(sol.solve_ms / 1e3)
        cold_wall.append(w)
    warm_ms, warm_wall, iters, fails, statuses = [], [], [], 0, {}
    last = prog.solve(*states[0], vmax=vmax, amax=amax).warm_start
    for t0, E1, E2, depth in states[:solves]:
        sol, w = timed(prog.solve, t0, E1, E2, depth, vmax=vmax, amax=amax, warm=last)
        last = sol.warm_start or last
        warm_ms.append(sol.solve_ms / 1e3)
        warm_wall.append(w)
        iters.append(sol.iterations)
        fails += not sol.success
        statuses[sol.status] = statuses.get(sol.status, 0) + 1
    return {"pattern": pattern, "build_ms": build * 1e3, "first_ms": first.solve_ms,
            "cold": Timing(tuple(cold_ms)).summary(1e3),
            "cold_wall": Timing(tuple(cold_wall)).summary(1e3),
            "warm": Timing(tuple(warm_ms)).summary(1e3),
            "warm_wall": Timing(tuple(warm_wall)).summary(1e3),
            "iterations_median": float(np.median(iters)), "failures": fails,
            "warm_statuses": statuses,
            "n_var": getattr(prog, "n_var", None), "n_con": len(getattr(prog, "lbg", []))}


def replan_smootherstep(*, calls: int = 2000) -> dict:
    """Latency of the paper's closed-form design: ``plan_excursion`` and ``plan_stable``
    (its dwell times from the measured errors), per call, in microseconds."""
    sc = _scenario()
    pol = SmootherstepPolicy(sc)
    states = exit_states(calls)
    ex, st = [], []
    for t0, E1, E2, _ in states:
        _, a = timed(pol.plan_excursion, t0, E1, E2)
        _, b = timed(pol.plan_stable, t0 + 2.0, 1e-3, 0.05)
        ex.append(a)
        st.append(b)
    return {"excursion": Timing(tuple(ex)).summary(1e6),
            "stable": Timing(tuple(st)).summary(1e6)}


def replan_slsqp(*, solves: int = 30, cold: int = 5, vmax: float = VMAX,
                 amax: float = AMAX) -> dict:
    """The excursion program ``XS`` by the NLP design (CasADi: IPOPT, and its warm-start path)
    and by SciPy's SLSQP (numpy), side by side on the same exits, cold (the same initial
    guess) and warm (each from its own last solution); with the agreement of the optima.

    Returns
    -------
    dict
        ``nlp_cold``, ``slsqp_cold``, ``nlp_warm``, ``slsqp_warm`` (ms summaries),
        ``speedup_cold``, ``speedup_warm`` (SLSQP median over the NLP's median),
        ``share_diff_max`` (largest difference of the on-path share), ``var_rel_diff_max``
        (largest relative difference of ``T1, T2, T3, delta, Ta``; ``eta`` does not enter
        the objective and is not unique), ``slsqp_failures``, ``nlp_failures``.
    """
    sc = _scenario()
    prog = nlp.ExcursionProgram(sc, "XS", nlp.NlpOptions())
    base = SlsqpExcursion(sc)
    states = exit_states(solves + cold, seed=1)
    out = {"nlp_cold": [], "slsqp_cold": [], "nlp_warm": [], "slsqp_warm": []}
    share_diff, var_diff, fail_s, fail_i = [], [], 0, 0

    def compare(a, b):
        nonlocal fail_s, fail_i
        fail_i += not a.success
        fail_s += not b["success"]
        if a.success and b["success"]:
            share_diff.append(abs(a.share - b["share"]))
            za, zb = phases_vector(a.phases)[:5], b["z"][:5]
            var_diff.append(float(np.max(np.abs(za - zb) / np.maximum(1e-3, np.abs(za)))))

    for t0, E1, E2, depth in states[solves:]:
        a = prog.solve(t0, E1, E2, depth, vmax=vmax, amax=amax)
        guess = base.guess(E1, E2)
        b = base.solve(t0, E1, E2, depth, vmax=vmax, amax=amax, guess=guess)
        out["nlp_cold"].append(a.solve_ms / 1e3)
        out["slsqp_cold"].append(b["solve_ms"] / 1e3)
        compare(a, b)
    last = prog.solve(*states[0], vmax=vmax, amax=amax).warm_start
    base.solve(*states[0], vmax=vmax, amax=amax, warm=False)
    for t0, E1, E2, depth in states[:solves]:
        a = prog.solve(t0, E1, E2, depth, vmax=vmax, amax=amax, warm=last)
        last = a.warm_start or last
        b = base.solve(t0, E1, E2, depth, vmax=vmax, amax=amax, warm=True)
        out["nlp_warm"].append(a.solve_ms / 1e3)
        out["slsqp_warm"].append(b["solve_ms"] / 1e3)
        compare(a, b)
    res = {k: Timing(tuple(v)).summary(1e3) for k, v in out.items()}
    res["speedup_cold"] = res["slsqp_cold"]["median"] / res["nlp_cold"]["median"]
    res["speedup_warm"] = res["slsqp_warm"]["median"] / res["nlp_warm"]["median"]
    res["share_diff_max"] = max(share_diff) if share_diff else math.nan
    res["var_rel_diff_max"] = max(var_diff) if var_diff else math.nan
    res["variables"] = list(VARIABLES[:5])
    res["slsqp_failures"], res["nlp_failures"] = fail_s, fail_i
    return res


def growth_exponent(cycles, times) -> float:
    """Least-squares slope of ``log(time)`` against ``log(cycles)``."""
    x, y = np.log(np.asarray(cycles, float)), np.log(np.asarray(times, float))
    return float(np.polyfit(x, y, 1)[0]) if len(x) > 1 else math.nan


def local_slopes(cycles, times) -> dict:
    """The growth exponent between consecutive cycle counts: ``"a-b" -> slope``."""
    return {f"{a}-{b}": growth_exponent([a, b], [ta, tb])
            for a, b, ta, tb in zip(cycles, cycles[1:], times, times[1:])}


SCALING_FROM = 5
"""The offline growth is judged from this many cycles on (a shorter plan is solved cold, not
from a repeated short plan)."""


def offline_planning(*, cycles=(1, 5, 20, 50), repeats: int = 3, vmax: float = VMAX,
                     amax: float = AMAX, scenario=None, rebuild: bool = True) -> dict:
    """Offline planning time (:func:`planner.nlp.plan_offline`) for several cycle counts.

    The first call after emptying the program cache builds the program (and solves the short
    plan a longer one starts from); the next ``repeats`` calls reuse them. Per cycle count:
    ``build_ms`` (first call minus the median of the others), ``solve_ms`` (IPOPT's solve,
    median), ``total_ms`` (the whole call with the program built: solve, certificate,
    reference; median), ``iterations``, ``per_cycle_ms`` (the solve over the cycles).
    ``growth_exponent`` fits ``solve_ms`` against the cycle count from
    :data:`SCALING_FROM` cycles on, ``growth_exponent_local`` gives the slope between
    consecutive counts and ``worst_local_slope`` the largest of them; ``per_cycle_ratio`` is
    the largest over the smallest time per cycle there. ``rebuild=False`` keeps the built
    programs (the first call then builds only what is missing).
    """
    sc = scenario if scenario is not None else _scenario()
    out = {}
    for N in cycles:
        if rebuild:
            program_cache.clear()
        _, w_first = timed(nlp.plan_offline, sc, cycles=N, vmax=vmax, amax=amax)
        sols, walls = [], []
        for _ in range(repeats):
            res, w = timed(nlp.plan_offline, sc, cycles=N, vmax=vmax, amax=amax)
            sols.append(res.solution)
            walls.append(w)
        total = float(np.median(walls))
        solve = Timing(tuple(s.solve_ms / 1e3 for s in sols)).summary(1e3)
        out[N] = {"build_ms": max(0.0, w_first - total) * 1e3,
                  "first_call_ms": w_first * 1e3, "solve": solve,
                  "total": Timing(tuple(walls)).summary(1e3),
                  "per_cycle_ms": solve["median"] / N,
                  "iterations": int(np.median([s.iterations for s in sols])),
                  "certified": bool(res.certificate.passed), "status": sols[-1].status}
    Ns = [N for N in cycles if N >= SCALING_FROM and out[N]["solve"]["median"] > 0]
    sol = [out[N]["solve"]["median"] for N in Ns]
    slopes = local_slopes(Ns, sol)
    per_cycle = [out[N]["per_cycle_ms"] for N in Ns]
    return {"per_cycles": out,
            "growth_exponent": growth_exponent(Ns, sol),
            "growth_exponent_local": slopes,
            "worst_local_slope": max(slopes.values()) if slopes else math.nan,
            "per_cycle_ratio": max(per_cycle) / min(per_cycle) if per_cycle else math.nan,
            "growth_exponent_total": growth_exponent(Ns, [out[N]["total"]["median"]
                                                          for N in Ns]),
            "all_certified": all(v["certified"] for v in out.values())}


def offline_variants(*, variants: int = 10, cycles=(5, 20, 50), seed: int = 0) -> dict:
    """:func:`offline_planning` on perturbed ``paper-simulation``: the speed limit scaled
    by a factor drawn uniformly from ``[0.9, 1.1]``, and in every second variant ``V_M`` too
    (its own factor; those variants build their programs, the others share them).

    Returns per variant its factors, solve times, worst local slope and time-per-cycle
    ratio, and over all of them ``worst_local_slope``, ``per_cycle_ratio``, ``offline50_ms``
    (the largest 50-cycle solve) and ``all_certified``.
    """
    base = _scenario().scenario
    rng = np.random.default_rng(seed)
    rows = []
    for k in range(variants):
        fv, fm = rng.uniform(0.9, 1.1, 2)
        fm = fm if k % 2 else 1.0
        sc = base.replace(bounds__V_M=base.bounds.V_M * fm) if fm != 1.0 else base
        r = offline_planning(cycles=cycles, repeats=1, vmax=VMAX * fv, amax=AMAX,
                             scenario=as_problem(sc), rebuild=False)
        rows.append({"speed_factor": float(fv), "V_M_factor": float(fm),
                     "solve_ms": {N: v["solve"]["median"] for N, v in r["per_cycles"].items()},
                     "worst_local_slope": r["worst_local_slope"],
                     "per_cycle_ratio": r["per_cycle_ratio"],
                     "certified": r["all_certified"]})
    big = [row["solve_ms"][max(cycles)] for row in rows]
    return {"variants": rows, "cycles": list(cycles),
            "worst_local_slope": max(row["worst_local_slope"] for row in rows),
            "per_cycle_ratio": max(row["per_cycle_ratio"] for row in rows),
            f"offline{max(cycles)}_ms_max": max(big),
            "all_certified": all(row["certified"] for row in rows)}


def throughput_single(*, duration: float = 30.0, repeats: int = 3) -> dict:
    """One smootherstep run of ``paper-simulation``: system-steps per second, logged
    (:func:`sim.simulate`) and streaming (:func:`sim.montecarlo.montecarlo`)."""
    sc = _scenario()
    steps = int(round(duration / sc.scenario.simulation.dt))
    _, t_log = repeat(lambda: simulate(sc, SmootherstepPolicy, seeds=[0], duration=duration),
                      repeats)
    _, t_mc = repeat(lambda: montecarlo(sc, SmootherstepPolicy, [0], duration=duration,
                                        progress=False), repeats)
    return {"steps": steps, "simulate": t_log.summary(), "montecarlo": t_mc.summary(),
            "simulate_steps_per_s": steps / t_log.median,
            "montecarlo_steps_per_s": steps / t_mc.median}


def throughput_batched(*, runs: int = 1000, duration: float = 30.0, repeats: int = 3,
                       workers: int = 1, design: str = "smootherstep") -> dict:
    """A Monte Carlo of ``paper-simulation``: wall time and system-steps per second."""
    sc = _scenario()
    factory = online_policy(design) if design == "smootherstep" else online_policy(
        design, vmax=VMAX, amax=AMAX)
    cpu = []

    def once():
        c0 = _cpu_s()
        out = montecarlo(sc, factory, range(runs), duration=duration, workers=workers,
                         progress=False)
        cpu.append(_cpu_s() - c0)
        return out

    res, t = repeat(once, repeats)
    avg = res.average()
    return {"runs": runs, "duration_s": duration, "workers": workers, "wall": t.summary(),
            "cpu": Timing(tuple(cpu)).summary(), "steps_per_s": res.system_steps / t.median,
            "steps_per_cpu_s": res.system_steps / float(np.median(cpu)),
            "violations": avg.violations, "avg_max_dwell_s": avg.avg_max_dwell_s,
            "on_path_share": avg.on_path_share}


EXPRESSION_DRIFT = ("0.5 * x1", "0.5 * x2", "0.5 * x3")
"""paper-simulation's drift ``0.5 x`` written as expressions (the same closed loop, through
the batched RK4 step of :mod:`planner.drift` instead of the exact linear one)."""


def throughput_expression(*, runs: int = 1000, duration: float = 10.0, repeats: int = 3) -> dict:
    """The batched closed loop with the linear drift and with the same drift as expressions,
    interleaved in this process: system-steps per second of each and their ratio (medians)."""
    base = _scenario().scenario
    expr = base.replace(system__drift="expression", system__f=EXPRESSION_DRIFT,
                        system__lipschitz=0.5, system__mu=0.5)
    montecarlo(expr, SmootherstepPolicy, range(runs), duration=0.05, progress=False)  # build
    times = {"linear": [], "expression": []}
    res = {}
    for _ in range(repeats):
        for name, sc in (("linear", base), ("expression", expr)):
            tic = time.perf_counter()
            res[name] = montecarlo(sc, SmootherstepPolicy, range(runs), duration=duration,
                                   progress=False)
            times[name].append(time.perf_counter() - tic)
    steps = res["linear"].system_steps
    med = {k: float(np.median(v)) for k, v in times.items()}
    return {"runs": runs, "duration_s": duration, "repeats": repeats,
            "linear_steps_per_s": steps / med["linear"],
            "expression_steps_per_s": steps / med["expression"],
            "ratio": med["linear"] / med["expression"],
            "wall": {k: Timing(tuple(v)).summary() for k, v in times.items()},
            "same_violations": res["linear"].average().violations
            == res["expression"].average().violations}


def _cpu_s() -> float:
    """CPU time of this process and its finished children (s)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def ivp_baseline(*, duration: float = 3.0, seed: int = 0) -> dict:
    """One run by ``solve_ivp`` next to the same run by :func:`sim.simulate`: throughput and
    agreement (largest state difference, crossings)."""
    sc = _scenario()
    ivp = simulate_ivp(sc, SmootherstepPolicy, seed=seed, duration=duration)
    log, wall = timed(simulate, sc, SmootherstepPolicy, seeds=[seed], duration=duration)
    log = log[0]
    return {"duration_s": duration, "ivp_wall_s": ivp["wall_s"],
            "ivp_steps_per_s": ivp["steps"] / ivp["wall_s"],
            "ivp_rhs_per_step": ivp["rhs_evaluations"] / ivp["steps"],
            "sim_wall_s": wall, "sim_steps_per_s": ivp["steps"] / wall,
            "max_state_diff": float(np.max(np.abs(ivp["x"] - log.x))),
            "same_crossings": len(ivp["crossings"]) == len(log.crossings)}


def whole_switch(*, transitions: str = "paper-blends", runs: int = 10, duration: float = 30.0,
                 vmax: float = VMAX, amax: float = AMAX, codegen: bool = False) -> dict:
    """The whole switch of the NLP design as the closed loop meets it: Monte Carlo runs of
    ``paper-simulation`` (batched, one process) with every call of the policies' ``switch``
    timed (the solve, the certificate of what is flown, the unpacking, the records).

    The programs are built and their nominal warm starts solved before the timing (one
    unmeasured run): nothing is built in a measured switch. ``codegen``: the fast path's KKT
    system by the generated C (:class:`planner.nlp.NlpOptions`).

    Returns
    -------
    dict
        ``switch_ms`` (timing summary of every switch, ms), ``stable_ms`` and
        ``excursion_ms`` (by the phase a switch plans), ``solve_ms`` (the solves the records
        report), ``solve_share_of_switch``, ``fast_path_share`` (switches planned by the
        active-set Newton path: no IPOPT iteration), ``wall_s``, ``per_run_s``,
        ``switch_s_per_run`` (for the extrapolation to 1000 runs, :func:`extrapolate_nlp`),
        ``violations``, ``on_path_share``, ``transitions``.
    """
    sc = _scenario()
    switch_s, kinds = [], []
    factory = online_policy("nlp", vmax=vmax, amax=amax,
                            options=nlp.NlpOptions(transitions=transitions, codegen=codegen))

    def make(s):
        pol = factory(s)
        inner = pol.switch

        def switch(t, e1, e2):
            kind = pol.next_kind
            tic = time.perf_counter()
            try:
                return inner(t, e1, e2)
            finally:
                switch_s.append(time.perf_counter() - tic)
                kinds.append(kind)
        pol.switch = switch
        return pol

    # build the programs and solve their nominal starts (cached per scenario), unmeasured
    montecarlo(sc, factory, [runs], duration=min(duration, 6.0), progress=False)
    switch_s.clear()
    kinds.clear()
    res, wall = timed(montecarlo, sc, make, range(runs), duration=duration, progress=False,
                      keep_policies=True)
    records = [r for p in res.policies for r in p.schedule]
    solve = [r.solve_ms for r in records]
    avg = res.average()
    by_kind = {k: Timing(tuple(s for s, kk in zip(switch_s, kinds) if kk == k)).summary(1e3)
               for k in ("stable", "excursion") if k in kinds}
    return {"transitions": transitions, "codegen": codegen, "runs": runs,
            "duration_s": duration, "wall_s": wall,
            "per_run_s": wall / runs, "switches": len(switch_s),
            "switch_ms": Timing(tuple(switch_s)).summary(1e3),
            **{f"{k}_ms": v for k, v in by_kind.items()},
            "switch_share_of_wall": sum(switch_s) / wall,
            "solve_ms": Timing(tuple(np.asarray(solve) / 1e3)).summary(1e3),
            "solve_share_of_switch": (sum(solve) / 1e3) / max(1e-12, sum(switch_s)),
            "fast_path_share": float(np.mean([r.iterations == 0 for r in records])),
            "switch_s_per_run": sum(switch_s) / runs, "violations": avg.violations,
            "on_path_share": avg.on_path_share}


def codegen_agreement(*, solves: int = 200, vmax: float = VMAX, amax: float = AMAX) -> dict:
    """The warm solves of the default family's excursion program by the generated C and by
    the Python path, side by side on the same ``solves`` exit states (each from its own last
    solution): the largest relative difference of the optima (``max(|x_c - x_py| / max(1,
    |x_py|))``), the solve times of both (ms) and how the solves ended.

    The C is built (or found in the cache) before the timing: ``build_s``.
    """
    sc = _scenario()
    pattern = "XS" * sc.design.horizon
    fast, build = timed(nlp.ExcursionProgram, sc, pattern, nlp.NlpOptions(codegen=True))
    fast.prepare_fast_path()
    slow = nlp.ExcursionProgram(sc, pattern, nlp.NlpOptions())
    states = exit_states(solves, seed=2)
    warm = {p: p.solve(*states[0], vmax=vmax, amax=amax).warm_start for p in (fast, slow)}
    diff, share_diff, ms, statuses = [], [], {"c": [], "python": []}, {}
    for state in states:
        sols = {}
        for key, p in (("c", fast), ("python", slow)):
            sol, w = timed(p.solve, *state, vmax=vmax, amax=amax, warm=warm[p])
            warm[p] = sol.warm_start or warm[p]
            sols[key] = sol
            ms[key].append(w)
        a, b = sols["c"], sols["python"]
        statuses[f"{a.status} / {b.status}"] = statuses.get(f"{a.status} / {b.status}", 0) + 1
        if a.success and b.success:
            xa, xb = a.warm_start.x, b.warm_start.x
            diff.append(float(np.max(np.abs(xa - xb) / np.maximum(1.0, np.abs(xb)))))
            share_diff.append(abs(a.share - b.share))
    return {"solves": solves, "pattern": pattern, "build_s": build,
            "max_rel_diff": max(diff) if diff else math.nan,
            "share_diff_max": max(share_diff) if share_diff else math.nan,
            "compared": len(diff), "statuses": statuses,
            "c_ms": Timing(tuple(ms["c"])).summary(1e3),
            "python_ms": Timing(tuple(ms["python"])).summary(1e3),
            "speedup": float(np.median(ms["python"]) / np.median(ms["c"]))}


def montecarlo_nlp_1000(*, runs: int = 1000, duration: float = 30.0, vmax: float = VMAX,
                        amax: float = AMAX) -> dict:
    """The NLP design's Monte Carlo of ``runs`` runs on one process, measured (the programs
    built and their nominal starts solved before the timing)."""
    sc = _scenario()
    factory = online_policy("nlp", vmax=vmax, amax=amax)
    montecarlo(sc, factory, [runs], duration=min(duration, 6.0), progress=False)
    res, wall = timed(montecarlo, sc, factory, range(runs), duration=duration, progress=False)
    avg = res.average()
    return {"runs": runs, "duration_s": duration, "workers": 1, "wall_s": wall,
            "violations": avg.violations, "on_path_share": avg.on_path_share}


def montecarlo_both(*, runs: int = 1000, duration: float = 30.0, workers: int = 2) -> dict:
    """The whole Monte Carlo of both designs, measured: wall time of each (``workers``
    processes), their sum, and the NLP's violations."""
    sc = _scenario()
    nlp = online_policy("nlp", vmax=VMAX, amax=AMAX)
    nlp(sc)           # build the programs once, before the workers fork
    res_n, wall_n = timed(montecarlo, sc, nlp, range(runs), duration=duration,
                          workers=workers, progress=False)
    res_s, wall_s = timed(montecarlo, sc, online_policy("smootherstep"), range(runs),
                          duration=duration, workers=workers, progress=False)
    return {"runs": runs, "workers": workers, "nlp_s": wall_n, "smootherstep_s": wall_s,
            "total_s": wall_n + wall_s, "nlp_violations": res_n.average().violations,
            "nlp_on_path_share": res_n.average().on_path_share}


def extrapolate_nlp(nlp: dict, smootherstep_1000_s: float, runs: int = 1000) -> float:
    """Wall time of a ``runs``-run NLP Monte Carlo from a smaller one: the NLP's switches
    (measured per run, times ``runs``) plus the array work of the same Monte Carlo, taken as
    the measured wall time of the smootherstep one (which also holds the smootherstep's own
    cheap switches: a slight overestimate)."""
    return nlp["switch_s_per_run"] * runs + smootherstep_1000_s


# -- beyond one process: dask.distributed --------------------------------------------------------

def montecarlo_distributed(*, runs: int = 1000, duration: float = 30.0, workers: int = 2,
                           small: int = 20) -> dict:
    """``runs`` NLP runs (the NLP at ``VMAX``, ``AMAX``) in this process, on a local cluster of
    ``workers`` processes and on a scheduler with ``workers`` workers started as their own
    processes (:func:`sim.distributed.spawn_cluster`).

    In this process the runs go in one batch, after a short run that builds the programs;
    on the clusters in jobs of ``ceil(runs / (2 workers))`` runs, after the same short run on
    every worker (it imports the packages and builds the programs: the start-up, timed
    apart with the cluster's start). Returns, for each: the wall time and the CPU time (this
    process; on the clusters the workers', this process's, which holds a local cluster's
    scheduler, and a spawned scheduler's), whether every run's figures are identical to this
    process's (timing figures aside), the speed-up in wall time, and the overhead per run in
    CPU time, ``(cluster CPU - CPU in this process) / runs``: serialisation, scheduling, the
    per-step work of smaller batches. CPU time is what the machine's other load does not take
    (wall times on a shared machine are not); the 1-minute load average is kept before and
    after each. ``small`` runs in one batch give the cost of a batch that does not shrink
    with its size (the per-step loop).
    """
    from sim.distributed import connect, montecarlo_figures, spawn_cluster
    from sim.jobs import Design, Job, run_job

    sc = _scenario()
    design = Design("nlp", vmax=VMAX, amax=AMAX)
    seeds = list(range(runs))
    warm = Job.of(sc, design, [0], duration=3.0)
    run_job(warm)                                                    # build the programs
    (_, t_small), c_small = _with_cpu(timed, montecarlo, sc, design, seeds[:small],
                                      duration=duration, progress=False)
    load0 = _load()
    (here, t_here), c_here = _with_cpu(timed, montecarlo, sc, design, seeds,
                                       duration=duration, progress=False)
    per_run = (c_here - c_small) / max(1, runs - small)
    out = {"runs": runs, "duration_s": duration, "workers": workers,
           "in_process_s": t_here, "in_process_cpu_s": c_here, "per_run_s": t_here / runs,
           "per_run_cpu_s": c_here / runs,
           "batch_fixed_cpu_s": max(0.0, c_small - small * per_run), "small": small,
           "small_s": t_small, "violations": here.average().violations,
           "load": (load0, _load())}

    def same(a, b):
        a, b = a.as_dict(), b.as_dict()
        return all(a[k] == b[k] or (math.isnan(a[k]) and math.isnan(b[k])) for k in a
                   if k not in TIMED)

    def cluster_cpu(client, spawned):
        total = sum(t.user + t.system for t in client.run(os.times).values())
        if spawned:
            t = client.run_on_scheduler(os.times)
            total += t.user + t.system
        return total + _cpu_s()

    def measure(name, client, tic, spawned):
        for w in client.nthreads():      # every worker builds its programs
            client.submit(run_job, warm, workers=[w], allow_other_workers=False,
                          pure=False).result()
        start_s = time.perf_counter() - tic
        load0, c0 = _load(), cluster_cpu(client, spawned)
        figs, wall = timed(montecarlo_figures, sc, design, seeds, client=client,
                           duration=duration, progress=False)
        cpu = cluster_cpu(client, spawned) - c0
        out[name] = {"wall_s": wall, "cpu_s": cpu, "start_s": start_s,
                     "speedup": t_here / wall, "speedup_per_worker": t_here / wall / workers,
                     "overhead_per_run_cpu_s": (cpu - c_here) / runs,
                     "cpu_efficiency": c_here / cpu, "load": (load0, _load()),
                     "identical": sum(same(a, b) for a, b in zip(here.figures, figs))}

    tic = time.perf_counter()
    with connect(workers=workers) as client:
        measure("local", client, tic, False)
    tic = time.perf_counter()
    with spawn_cluster(workers) as (address, _), connect(address) as client:
        measure("scheduler", client, tic, True)
    return out


def _with_cpu(fn, *args, **kw):
    """``(fn(...), CPU seconds of this process during it)``."""
    c0 = _cpu_s()
    out = fn(*args, **kw)
    return out, _cpu_s() - c0


def _load() -> float:
    """The machine's 1-minute load average (``nan`` where unknown)."""
    return os.getloadavg()[0] if hasattr(os, "getloadavg") else math.nan


def project_workers(dist: dict, workers: int = 64, runs: int = 100000) -> float:
    """PROJECTION, not a measurement: wall time of ``runs`` NLP runs on ``workers`` workers
    with a core each, ``runs x (CPU per run + overhead per run) / workers``, from the
    in-process CPU time per run and the scheduler's CPU overhead per run measured by
    :func:`montecarlo_distributed`. It assumes jobs as large as the measured ones (about
    ``runs / (2 workers)`` runs each: true from about 64 x 2 x 250 = 32000 runs on), no other
    bottleneck (the scheduler handles thousands of jobs a second; each job here takes
    seconds), cores as fast as these and none shared with other load."""
    return runs * (dist["per_run_cpu_s"] + dist["scheduler"]["overhead_per_run_cpu_s"]) / workers


# -- the "optimal" family ---------------------------------------------------------------------

NEW_SCENARIOS = ("mocap-rectangle", "two-zones")
"""The built-in scenarios beyond the paper's disk and circle (issue 12)."""

REPLAN_SCENARIOS = (SCENARIO,) + NEW_SCENARIOS + ("carrier",)
"""The scenarios of the optimal family's replanning benchmark: a disk, a rounded rectangle,
two zones, a moving disk (issue 29: the warm fast path on each)."""

OPTIMAL = nlp.NlpOptions(transitions="optimal")


def closed_loop_limits(scenario) -> tuple:
    """``(vmax, amax)`` of the NLP in closed loop: on ``paper-simulation`` the smootherstep
    design's peaks :data:`VMAX`, :data:`AMAX`; elsewhere as :func:`dwellplan.report.compare`
    picks them, the scenario's limits, else the smootherstep design's own peaks in its closed
    loop (one run of the scenario's first seed, its default duration)."""
    if scenario == SCENARIO:
        return VMAX, AMAX
    from dwellplan.report import fair_limits

    pb = as_problem(scenario)
    lim = pb.limits
    fig = None
    if lim.speed is None or lim.accel is None:
        fig = montecarlo(pb, SmootherstepPolicy, [pb.scenario.simulation.seed],
                         progress=False).average()
    lim = fair_limits(pb, fig)
    return lim.speed, lim.accel


def optimal_exits(scenario, count: int, *, vmax: float, amax: float, duration: float = 30.0,
                  seed: int = 0, max_runs: int = 20, failed_runs: list | None = None) -> list:
    """The warm solves the optimal family's online policy makes at the exits of its closed
    loop: ``count`` excursion switches (or as many as ``max_runs`` runs of ``duration`` s
    give), each the list of the :class:`~planner.nlp.SolveRecord` of every solve of the
    switch, recorded by :func:`planner.nlp.record_solves`: per program (a program per choice of
    the region returned to) the rungs of the policy's retry ladder as it climbed them, the first
    from the program's last solution (``"warm"``, or ``"fast"``, the fast path alone: its last
    solution and multipliers, its leading phases from the latest solve,
    :meth:`planner.nlp.plane.PlaneProgram.spliced`).

    An excursion switch's solves are those of the programs whose pattern starts with an
    excursion (``"XS..."``; a stable phase's start with ``"S"`` or ``"R"``), all from the
    switch's time ``t0``: a switch is a run of such records with one ``t0``.

    Raises :class:`~planner.policy.PlanningError` where the closed loop has no certified plan
    from its start (``kind`` infeasible). A run whose policy fails later (no certified plan
    found at a switch) keeps the exits it gave; it is recorded in ``failed_runs`` (a list of
    ``(seed, message)`` passed in, when given) and the next seed runs.
    """
    from planner.nlp import record_solves
    from planner.policy import PlanningError

    pb = as_problem(scenario)
    factory = online_policy("nlp", vmax=vmax, amax=amax, options=OPTIMAL)
    exits = []
    for run in range(max_runs):
        if len(exits) >= count:
            break
        with record_solves() as rec:
            try:
                montecarlo(pb, factory, [seed + run], duration=duration, progress=False)
            except PlanningError as exc:
                if exc.kind == "infeasible" or failed_runs is None:
                    raise
                failed_runs.append((seed + run, str(exc).splitlines()[0][:300]))
        exits += excursion_switches(rec.records, ladder=True)
    return exits[:count]


def excursion_switches(records, ladder: bool = False) -> list:
    """The solves of each excursion switch among ``records`` (in their order): per switch,
    the first solve of each program (:func:`optimal_exits`); with ``ladder``, every solve
    of the switch, each program's rungs as the policy climbed them."""
    switches, t_switch = [], None
    for rec in records:
        if rec.program.pattern[0] != "X":
            t_switch = None
            continue
        if rec.args[0] != t_switch:
            t_switch = rec.args[0]
            switches.append([])
        switches[-1].append(rec)
    return switches if ladder else [_firsts(calls) for calls in switches]


def _firsts(calls) -> list:
    """The first solve of each program among one switch's solves."""
    out = []
    for rec in calls:
        if all(r.program is not rec.program for r in out):
            out.append(rec)
    return out


def replan_optimal(*, scenario: str = SCENARIO, solves: int = 20, cold: int = 3,
                   duration: float = 30.0) -> dict:
    """Online replanning latency of the ``"optimal"`` family at an exit, as its policy
    replans in closed loop (:class:`planner.nlp.plane_plans.PlanePolicy`).

    The exits come from closed-loop runs (:func:`optimal_exits`, unmeasured); each is solved
    again, measured, exactly as the policy solved it there: every solve of the switch, each
    program (one per region the excursion may return to) from the policy's own last solution
    (spliced with the latest solve) and up its retry ladder as far as the policy climbed it,
    their times summed: the switch's replanning latency. ``solves`` exits are collected (runs
    of ``duration`` s, seeds 0, 1, ...); a run's first exit, not warm, is counted apart.
    ``cold``: the first ``cold`` exits, each program's first solve from the program's initial
    guess (its two-pass cold solve). The limits are the closed loop's
    (:func:`closed_loop_limits`).

    Returns
    -------
    dict
        ``scenario``, ``vmax``, ``amax``, ``warm`` and ``cold`` (timing summaries, ms, of the
        solve as the program reports it), ``warm_wall`` (the whole ``solve`` call),
        ``iterations_median``, ``failures`` (solves of the switches that did not succeed: a
        rung the ladder climbed past), ``warm_statuses``, ``same_as_closed_loop`` (the share of
        the solves that took as many iterations as in the closed loop: the same solve),
        ``warm_cpu_fast`` and ``warm_cpu_ipopt`` (CPU per switch, ms, of each program's first
        solve, a warm one, with the warm fast path first, :mod:`planner.nlp.plane_newton`, and
        with IPOPT alone, each solved again side by side in this process; a first solve by the
        fast path alone, the ``"fast"`` rung, is left out of both), ``fast_served`` of
        ``fast_solves`` (the same first solves the fast path took; ``fast_share`` their
        share), ``fast_failures`` (those that failed with the fast path first), ``exits``,
        ``solves`` (the
        warm ones), ``not_warm`` (a run's first exit: its program has no last solution yet;
        left out of ``warm``), ``programs_per_switch``, ``n_var``; or, where the closed loop
        has no certified plan, ``infeasible`` (the typed error's first line); and
        ``failed_runs``: ``(seed, message)`` of the closed-loop runs whose policy found no
        certified plan at a switch (their exits before it are kept).
    """
    from planner.policy import PlanningError

    vmax, amax = closed_loop_limits(scenario)
    failed_runs = []
    out = {"scenario": scenario, "vmax": vmax, "amax": amax, "failed_runs": failed_runs}
    try:
        exits = optimal_exits(scenario, max(solves, cold), vmax=vmax, amax=amax,
                              duration=duration, failed_runs=failed_runs)
    except PlanningError as exc:
        if exc.kind != "infeasible":
            raise
        return {**out, "infeasible": str(exc).splitlines()[0]}
    # a run's first exit has no last solution of its program yet (the policy starts from the
    # last solve's point, without multipliers): not a warm solve, counted apart
    warm_exits = [c for c in exits[:solves] if all(r.start == "warm" for r in _firsts(c))]
    warm_ms, warm_wall, iters, fails, statuses, same = [], [], [], 0, {}, 0
    # the fast path against IPOPT alone, side by side: each program's first solve both ways
    cpu = {"fast": [], "ipopt": []}
    served = n_solves = fast_failures = 0
    for calls in warm_exits:
        ms = wall = 0.0
        switch_cpu = {"fast": 0.0, "ipopt": 0.0}
        firsts = _firsts(calls)
        for rec in calls:
            sol, w = timed(rec.program.solve, *rec.args, **rec.kwargs)
            same += sol.iterations == rec.iterations
            ms += sol.solve_ms
            wall += w
            iters.append(sol.iterations)
            fails += not sol.success
            statuses[sol.status] = statuses.get(sol.status, 0) + 1
            if all(rec is not f for f in firsts) or rec.kwargs.get("fast_only"):
                continue
            kw = {k: v for k, v in rec.kwargs.items() if k != "fast_path"}
            for name, flag in (("fast", True), ("ipopt", False)):
                c0 = time.thread_time()
                again, _ = timed(rec.program.solve, *rec.args, **kw, fast_path=flag)
                switch_cpu[name] += time.thread_time() - c0
                if flag:
                    served += again.status == "Active_Set_Newton"
                    fast_failures += not again.success
            n_solves += 1
        warm_ms.append(ms / 1e3)
        warm_wall.append(wall)
        for name in cpu:
            cpu[name].append(switch_cpu[name])
    cold_ms, cold_fails = [], 0
    for calls in exits[:cold]:
        ms = 0.0
        for rec in _firsts(calls):
            kw = {k: v for k, v in rec.kwargs.items()
                  if k not in ("warm", "guess", "fast_only", "fast_path")}
            sol, _ = timed(rec.program.solve, *rec.args, **kw)
            ms += sol.solve_ms
            cold_fails += not sol.success
        cold_ms.append(ms / 1e3)
    return {**out, "exits": len(exits), "solves": len(warm_ms),
            "not_warm": len(exits[:solves]) - len(warm_exits),
            "warm": Timing(tuple(warm_ms)).summary(1e3),
            "warm_wall": Timing(tuple(warm_wall)).summary(1e3),
            "cold": Timing(tuple(cold_ms)).summary(1e3), "cold_failures": cold_fails,
            "iterations_median": float(np.median(iters)), "failures": fails,
            "warm_statuses": statuses, "same_as_closed_loop": same / max(1, len(iters)),
            "warm_cpu_fast": Timing(tuple(cpu["fast"])).summary(1e3),
            "warm_cpu_ipopt": Timing(tuple(cpu["ipopt"])).summary(1e3),
            "fast_served": served, "fast_solves": n_solves,
            "fast_share": served / max(1, n_solves), "fast_failures": fast_failures,
            "programs_per_switch": max(len(_firsts(c)) for c in exits),
            "n_var": exits[0][0].program.n_var}


def replan_optimal_all(*, scenarios=REPLAN_SCENARIOS, **sizes) -> dict:
    """:func:`replan_optimal` on each scenario: ``{scenario: result}``. ``sizes`` maps a
    scenario to its keyword arguments (``solves``, ``cold``, ``duration``), with ``"*"`` the
    default."""
    default = sizes.get("*", {})
    return {name: replan_optimal(scenario=name, **sizes.get(name, default))
            for name in scenarios}


def offline_optimal(*, cycles=(5, 20), repeats: int = 1, vmax: float = VMAX,
                    amax: float = AMAX) -> dict:
    """The optimal family's offline plan (:func:`planner.nlp.plan_offline` with
    ``transitions="optimal"``) on ``paper-simulation``, per cycle count: ``first_call_s`` (the
    program built and solved), ``total`` (the whole call with the program built: the solve,
    the certificate, the reference; s, median of ``repeats``), ``solve_s`` (IPOPT's solve,
    median), ``iterations``, ``certified``, ``attempts`` (the ladder's rungs)."""
    pb = _scenario()
    out = {}
    for N in cycles:
        res, first = timed(nlp.plan_offline, pb, cycles=N, options=OPTIMAL, vmax=vmax,
                           amax=amax)
        sols, walls = [], []
        for _ in range(repeats):
            res, w = timed(nlp.plan_offline, pb, cycles=N, options=OPTIMAL, vmax=vmax,
                           amax=amax)
            sols.append(res.solution)
            walls.append(w)
        out[N] = {"first_call_s": first, "total": Timing(tuple(walls)).summary(),
                  "solve_s": float(np.median([s.solve_ms for s in sols])) / 1e3,
                  "iterations": int(np.median([s.iterations for s in sols])),
                  "certified": bool(res.certificate.passed),
                  "attempts": [a.name for a in res.attempts]}
    return {"per_cycles": out}


def peer_states(count: int, *, seed: int = 3) -> list:
    """Starts of one excursion on ``paper-simulation`` for the rockit peer: ``(t0, E1, E2,
    start)``, the bound state of :func:`exit_states` and the reference at its depth below the
    boundary point of ``t0``, leaving it at 0.5 m/s along the outward normal."""
    from planner.nlp.plane import PlaneStart

    pb = _scenario()
    pos = list(pb.geometry.position)
    centre = np.asarray(pb.geometry.members[0].center, float)
    out = []
    for t0, E1, E2, depth in exit_states(count, seed=seed):
        p = np.asarray(pb.point_at_depth(depth, t0, 0)[pos], float)
        n = (p - centre) / np.linalg.norm(p - centre)
        out.append((t0, E1, E2, PlaneStart(tuple(p), tuple(0.5 * n))))
    return out


def rockit_peer(*, solves: int = 3, cold: int = 1, vmax: float = VMAX,
                amax: float = AMAX) -> dict:
    """One excursion of the ``"optimal"`` family (its program over ``"X"`` on
    ``paper-simulation``) by ours and by the same program written in rockit
    (:mod:`benchmarks.rockit_peer`), from the same parameters (:func:`peer_states`): cold
    from the same initial guess, then warm, each from its own last solution moved to the new
    start time by the circle's symmetry.

    Returns
    -------
    dict
        ``ours_cold``, ``rockit_cold``, ``ours_warm``, ``rockit_warm`` (timing summaries, ms:
        ours the solve as the program reports it, rockit the whole ``Ocp.solve`` call),
        ``ours_iterations`` and ``rockit_iterations`` (medians, cold and warm), the optima:
        ``objective_rel_diff_max`` (``|f_rockit - f_ours| / |f_ours|``), ``share_diff_max``,
        ``T_diff_max`` (largest difference of ``T1, T2, T3``, s), ``violation_max`` (the
        largest violation of our program's constraints at rockit's optimum), ``objectives``
        (per solve, both), ``failures``, ``build_s`` (rockit's OCP), ``first_solve_ms``
        (rockit's first solve, which transcribes the OCP and builds the solver; unmeasured
        otherwise).
    """
    from planner.nlp import plane

    from .rockit_peer import RockitExcursion, our_objective

    pb = _scenario()
    prog = plane.program(pb, "X", OPTIMAL)
    peer, build = timed(RockitExcursion, pb, OPTIMAL)
    states = peer_states(cold + solves)
    # rockit transcribes the OCP and builds its solver at the first solve: unmeasured (ours
    # is built by plane.program)
    t0, E1, E2, start = states[0]
    first = peer.solve(t0, E1, E2, start, vmax=vmax, amax=amax,
                       guess=peer.guess_from(prog, prog.initial_guess(t0, E1, E2, start)))
    times = {k: [] for k in ("ours_cold", "rockit_cold", "ours_warm", "rockit_warm")}
    iters = {k: [] for k in times}
    rel, share, dT, viol, objectives, fails = [], [], [], [], [], {"ours": 0, "rockit": 0}

    def compare(t0, E1, E2, start, a, b):
        fails["ours"] += not a.success
        fails["rockit"] += not b["success"]
        if not (a.success and b["success"]):
            return
        p = prog.parameters(t0, E1, E2, start, vmax, amax)
        fa, fb = our_objective(prog, a.warm_start.x, p), b["objective"]
        objectives.append((fa, fb))
        rel.append(abs(fb - fa) / abs(fa))
        share.append(abs(a.share - b["share"]))
        ph = a.phases[0]
        dT.append(max(abs(x - y) for x, y in zip((ph.T1, ph.T2, ph.T3), b["T"])))
        g = prog.constraints(peer.as_ours(prog, a.warm_start.x, p), p)
        viol.append(float(np.max(np.maximum(prog.lbg - g, g - prog.ubg))))

    last = None
    for k, (t0, E1, E2, start) in enumerate(states):
        warm = k >= cold and last is not None
        key = "warm" if warm else "cold"
        if warm:
            a = prog.solve(t0, E1, E2, start, vmax=vmax, amax=amax, warm=last)
            b = peer.solve(t0, E1, E2, start, vmax=vmax, amax=amax, warm=True)
        else:
            a = prog.solve(t0, E1, E2, start, vmax=vmax, amax=amax)
            guess = peer.guess_from(prog, prog.initial_guess(t0, E1, E2, start))
            b = peer.solve(t0, E1, E2, start, vmax=vmax, amax=amax, guess=guess)
        last = a.warm_start or last
        times[f"ours_{key}"].append(a.solve_ms / 1e3)
        times[f"rockit_{key}"].append(b["wall_ms"] / 1e3)
        iters[f"ours_{key}"].append(a.iterations)
        iters[f"rockit_{key}"].append(b["iterations"])
        compare(t0, E1, E2, start, a, b)
    res = {k: Timing(tuple(v)).summary(1e3) for k, v in times.items() if v}
    res["iterations"] = {k: float(np.median(v)) for k, v in iters.items() if v}
    nan = math.nan
    res.update(objective_rel_diff_max=max(rel, default=nan),
               share_diff_max=max(share, default=nan), T_diff_max=max(dT, default=nan),
               violation_max=max(viol, default=nan), objectives=objectives,
               compared=len(rel), failures=fails, build_s=build,
               first_solve_ms=first["wall_ms"])
    return res


def moving_command(*, runs: int = 5, repeats: int = 3, scenario: str = "carrier",
                   baseline: str = "paper-simulation") -> dict:
    """The user's command on a moving region against the same command on the paper's static
    disk, interleaved (issue 22): ``python -m dwellplan SCENARIO --runs RUNS``, each a fresh
    process (its programs built, its like-for-like limits run), wall time per repeat.

    The moving region's default NLP family is the optimal one; the static disk's is the
    paper-blends family: the ratio is what a user of each default waits."""
    import subprocess
    import sys

    def once(name):
        tic = time.perf_counter()
        out = subprocess.run([sys.executable, "-m", "dwellplan", name, "--runs", str(runs)],
                             capture_output=True, text=True)
        if out.returncode != 0:
            raise RuntimeError(f"dwellplan {name} --runs {runs} exited {out.returncode}: "
                               f"{out.stderr.strip().splitlines()[-1:]}")
        return time.perf_counter() - tic

    moving, static = [], []
    for _ in range(repeats):
        moving.append(once(scenario))
        static.append(once(baseline))
    return {"scenario": scenario, "baseline": baseline, "runs": runs,
            "moving_s": Timing(tuple(moving)).summary(),
            "baseline_s": Timing(tuple(static)).summary(),
            "ratio": float(np.median(moving) / np.median(static))}
