"""``python -m benchmarks``: run the benchmarks, print the table, optionally write JSON."""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time

from sim.montecarlo import cpu_count

from . import suite
from .harness import Row, format_table

# (full, quick) sizes of each benchmark
SIZES = {
    "replan": ({"solves": 200, "cold": 10}, {"solves": 40, "cold": 5}),
    "replan_free": ({"solves": 50, "cold": 5, "transitions": "free"},
                    {"solves": 15, "cold": 3, "transitions": "free"}),
    "floor": ({"calls": 2000}, {"calls": 300}),
    "slsqp": ({"solves": 30, "cold": 5}, {"solves": 8, "cold": 3}),
    "offline": ({"cycles": (1, 5, 10, 20, 50, 100), "repeats": 3},
                {"cycles": (1, 5, 20, 50), "repeats": 1}),
    "offline_variants": ({"variants": 10, "cycles": (5, 20, 50)},
                         {"variants": 2, "cycles": (5, 20)}),
    "single": ({"duration": 30.0, "repeats": 3}, {"duration": 30.0, "repeats": 1}),
    "batched": ({"runs": 1000, "duration": 30.0, "repeats": 3}, {"runs": 1000, "duration": 30.0,
                                                                  "repeats": 1}),
    "ivp": ({"duration": 5.0}, {"duration": 2.0}),
    # the batched closed loop with an expression drift against the linear one (issue 23)
    "expression": ({"runs": 1000, "duration": 10.0, "repeats": 3},
                   {"runs": 200, "duration": 5.0, "repeats": 2}),
    # the whole switch in the closed loop, per NLP family (also the extrapolation's input)
    "switch": ({"runs": 20}, {"runs": 4}),
    "switch_quintic": ({"runs": 10, "transitions": "quintic"},
                       {"runs": 2, "transitions": "quintic"}),
    "switch_free": ({"runs": 4, "transitions": "free"}, {"runs": 1, "transitions": "free"}),
    # the default family with the fast path's KKT system in generated C
    "switch_codegen": ({"runs": 20, "codegen": True}, {"runs": 4, "codegen": True}),
    "codegen": ({"solves": 200}, {"solves": 200}),
    # the "optimal" family (issue 12): warm replanning at the closed loop's exits on each
    # built-in scenario ("*": the default sizes; the rectangle's closed loop is slower),
    # the offline plan, the whole switch, and the rockit peer of one excursion
    "replan_optimal": ({"*": {"solves": 40, "cold": 5},
                        "mocap-rectangle": {"solves": 15, "cold": 3}},
                       {"*": {"solves": 8, "cold": 2, "duration": 30.0},
                        "mocap-rectangle": {"solves": 3, "cold": 1, "duration": 15.0}}),
    "offline_optimal": ({"cycles": (5, 20), "repeats": 3}, {"cycles": (5, 20), "repeats": 1}),
    "switch_optimal": ({"runs": 2, "transitions": "optimal"},
                       {"runs": 1, "transitions": "optimal", "duration": 15.0}),
    "rockit": ({"solves": 10, "cold": 3}, {"solves": 3, "cold": 1}),
    # the NLP's 1000-run Monte Carlo on one process, measured (full run only)
    "mc_nlp_1000": ({"runs": 1000}, None),
    # the whole 1000-run Monte Carlo of both designs, measured (full run only)
    "mc_full": ({"runs": 1000, "duration": 30.0}, None),
    # the NLP's runs in this process, on a local cluster and on a scheduler (quick: 50 runs)
    "mc_dask": ({"runs": 1000, "duration": 30.0}, {"runs": 50, "duration": 30.0}),
    # the command on a moving region (issue 22) against the same on the paper's disk
    "moving": ({"runs": 5, "repeats": 3}, {"runs": 5, "repeats": 1}),
}
BENCHMARKS = tuple(SIZES)


def _log(msg: str) -> None:
    print(f"benchmarks: {msg}", file=sys.stderr, flush=True)


def run(quick: bool = False, only=None, workers: int = 2) -> dict:
    """Run the benchmarks; returns ``{"raw": {...}, "report": {...}}``."""
    pick = lambda name: SIZES[name][1 if quick else 0]  # noqa: E731
    todo = [b for b in BENCHMARKS if (only is None or b in only)
            and SIZES[b][1 if quick else 0] is not None]
    raw = {}
    for name in todo:
        tic = time.perf_counter()
        _log(f"{name} ...")
        if name in ("replan", "replan_free"):
            raw[name] = suite.replan_nlp(**pick(name))
        elif name == "floor":
            raw[name] = suite.replan_smootherstep(**pick(name))
        elif name == "slsqp":
            raw[name] = suite.replan_slsqp(**pick(name))
        elif name == "offline":
            raw[name] = suite.offline_planning(**pick(name))
        elif name == "offline_variants":
            raw[name] = suite.offline_variants(**pick(name))
        elif name == "single":
            raw[name] = suite.throughput_single(**pick(name))
        elif name == "batched":
            raw[name] = suite.throughput_batched(**pick(name), workers=1)
            if workers > 1:
                raw["batched_workers"] = suite.throughput_batched(**pick(name), workers=workers)
        elif name == "ivp":
            raw[name] = suite.ivp_baseline(**pick(name))
        elif name == "expression":
            raw[name] = suite.throughput_expression(**pick(name))
        elif name.startswith("switch"):
            raw[name] = suite.whole_switch(**pick(name))
        elif name == "codegen":
            raw[name] = suite.codegen_agreement(**pick(name))
        elif name == "replan_optimal":
            raw[name] = suite.replan_optimal_all(**pick(name))
        elif name == "offline_optimal":
            raw[name] = suite.offline_optimal(**pick(name))
        elif name == "rockit":
            raw[name] = suite.rockit_peer(**pick(name))
        elif name == "mc_nlp_1000":
            raw[name] = suite.montecarlo_nlp_1000(**pick(name))
        elif name == "mc_full":
            raw[name] = suite.montecarlo_both(**pick(name), workers=workers)
        elif name == "mc_dask":
            raw[name] = suite.montecarlo_distributed(**pick(name), workers=workers)
        elif name == "moving":
            raw[name] = suite.moving_command(**pick(name))
        _log(f"{name} done in {time.perf_counter() - tic:.1f} s")
    return {"raw": raw, "report": report(raw, quick)}


def _get(d, *keys, default=math.nan):
    for k in keys:
        if not isinstance(d, dict) or k not in d:
            return default
        d = d[k]
    return d


def report(raw: dict, quick: bool) -> dict:
    """The machine-readable report (the keys of the issue, and more)."""
    off20 = _get(raw, "offline", "per_cycles", 20)
    ss_mc = _get(raw, "batched", "wall", "median")
    nlp_mc = (suite.extrapolate_nlp(raw["switch"], ss_mc) if "switch" in raw
              and math.isfinite(ss_mc) else math.nan)
    single = _get(raw, "single", "simulate_steps_per_s")
    ivp = _get(raw, "ivp", "ivp_steps_per_s")
    rep = {
        "switch_ms_median": _get(raw, "switch", "switch_ms", "median"),
        "switch_ms_p95": _get(raw, "switch", "switch_ms", "p95"),
        "switch_free_ms_median": _get(raw, "switch_free", "switch_ms", "median"),
        "switch_free_ms_p95": _get(raw, "switch_free", "switch_ms", "p95"),
        "switch_quintic_ms_median": _get(raw, "switch_quintic", "switch_ms", "median"),
        "switch_quintic_ms_p95": _get(raw, "switch_quintic", "switch_ms", "p95"),
        "montecarlo_1000_nlp_s": _get(raw, "mc_nlp_1000", "wall_s"),
        "codegen_switch_ms_median": _get(raw, "switch_codegen", "switch_ms", "median"),
        "codegen_switch_ms_p95": _get(raw, "switch_codegen", "switch_ms", "p95"),
        "codegen_max_rel_diff": _get(raw, "codegen", "max_rel_diff"),
        "codegen_solve_ms_median": _get(raw, "codegen", "c_ms", "median"),
        "codegen_python_solve_ms_median": _get(raw, "codegen", "python_ms", "median"),
        "offline50_ms": _get(raw, "offline", "per_cycles", 50, "solve", "median"),
        "offline50_total_ms": _get(raw, "offline", "per_cycles", 50, "total", "median"),
        "offline_worst_local_slope": max(_get(raw, "offline", "worst_local_slope"),
                                         _get(raw, "offline_variants", "worst_local_slope",
                                              default=-math.inf)),
        "offline_per_cycle_ratio": max(_get(raw, "offline", "per_cycle_ratio"),
                                       _get(raw, "offline_variants", "per_cycle_ratio",
                                            default=-math.inf)),
        "offline_variants_worst_local_slope": _get(raw, "offline_variants",
                                                   "worst_local_slope"),
        "offline_variants_all_certified": _get(raw, "offline_variants", "all_certified"),
        "replan_ms_median": _get(raw, "replan", "warm", "median"),
        "replan_ms_p95": _get(raw, "replan", "warm", "p95"),
        "replan_cold_ms": _get(raw, "replan", "cold", "median"),
        "replan_free_ms_median": _get(raw, "replan_free", "warm", "median"),
        "replan_free_ms_p95": _get(raw, "replan_free", "warm", "p95"),
        "replan_free_cold_ms": _get(raw, "replan_free", "cold", "median"),
        "offline20_ms": _get(off20, "solve", "median"),
        "growth_exponent": _get(raw, "offline", "growth_exponent"),
        "sim_steps_per_s_single": single,
        "sim_steps_per_s_batched": _get(raw, "batched", "steps_per_s"),
        "montecarlo_1000_s": (_get(raw, "mc_full", "total_s") if "mc_full" in raw
                              else ss_mc + nlp_mc),
        "speedup_vs_scipy_slsqp": _get(raw, "slsqp", "speedup_warm"),
        "speedup_vs_solve_ivp": single / ivp,
        "cpu_count": cpu_count(),
        # more
        "replan_first_solve_ms": _get(raw, "replan", "first_ms"),
        "replan_wall_ms_median": _get(raw, "replan", "warm_wall", "median"),
        "replan_build_ms": _get(raw, "replan", "build_ms"),
        "replan_failures": _get(raw, "replan", "failures"),
        "smootherstep_plan_excursion_us": _get(raw, "floor", "excursion", "median"),
        "smootherstep_plan_stable_us": _get(raw, "floor", "stable", "median"),
        "slsqp_warm_ms_median": _get(raw, "slsqp", "slsqp_warm", "median"),
        "slsqp_cold_ms_median": _get(raw, "slsqp", "slsqp_cold", "median"),
        "speedup_vs_scipy_slsqp_cold": _get(raw, "slsqp", "speedup_cold"),
        "slsqp_share_diff_max": _get(raw, "slsqp", "share_diff_max"),
        "slsqp_var_rel_diff_max": _get(raw, "slsqp", "var_rel_diff_max"),
        "offline20_total_ms": _get(off20, "total", "median"),
        "offline20_build_ms": _get(off20, "build_ms"),
        "offline_solve_ms": {str(N): _get(v, "solve", "median")
                             for N, v in _get(raw, "offline", "per_cycles", default={}).items()},
        "offline_total_ms": {str(N): _get(v, "total", "median")
                             for N, v in _get(raw, "offline", "per_cycles", default={}).items()},
        "offline_build_ms": {str(N): _get(v, "build_ms")
                             for N, v in _get(raw, "offline", "per_cycles", default={}).items()},
        "growth_exponent_total": _get(raw, "offline", "growth_exponent_total"),
        "growth_exponent_local": _get(raw, "offline", "growth_exponent_local", default={}),
        "sim_steps_per_s_single_streaming": _get(raw, "single", "montecarlo_steps_per_s"),
        "sim_steps_per_cpu_s_batched": _get(raw, "batched", "steps_per_cpu_s"),
        "sim_steps_per_s_batched_workers": _get(raw, "batched_workers", "steps_per_s"),
        "batched_workers": _get(raw, "batched_workers", "workers"),
        "speedup_vs_solve_ivp_batched": _get(raw, "batched", "steps_per_s") / ivp,
        "solve_ivp_steps_per_s": ivp,
        "solve_ivp_max_state_diff": _get(raw, "ivp", "max_state_diff"),
        "montecarlo_1000_s_smootherstep": ss_mc,
        "montecarlo_1000_s_smootherstep_workers": _get(raw, "batched_workers", "wall",
                                                       "median"),
        "montecarlo_1000_s_nlp_extrapolated": nlp_mc,
        "montecarlo_nlp_runs_measured": _get(raw, "switch", "runs"),
        "montecarlo_nlp_measured_wall_s": _get(raw, "switch", "wall_s"),
        "montecarlo_nlp_switch_s_per_run": _get(raw, "switch", "switch_s_per_run"),
        "montecarlo_nlp_switch_ms_median": _get(raw, "switch", "switch_ms", "median"),
        "montecarlo_nlp_solve_ms_median": _get(raw, "switch", "solve_ms", "median"),
        "montecarlo_nlp_solve_share_of_switch": _get(raw, "switch", "solve_share_of_switch"),
        "montecarlo_1000_nlp_violations": _get(raw, "mc_nlp_1000", "violations"),
        "replan_warm_statuses": _get(raw, "replan", "warm_statuses", default={}),
        "montecarlo_1000_nlp_extrapolated": "mc_full" not in raw,
        "montecarlo_1000_measured_workers": _get(raw, "mc_full", "workers"),
        "montecarlo_1000_measured_nlp_s": _get(raw, "mc_full", "nlp_s"),
        "montecarlo_1000_measured_smootherstep_s": _get(raw, "mc_full", "smootherstep_s"),
        "montecarlo_1000_measured_nlp_violations": _get(raw, "mc_full", "nlp_violations"),
        "dask_runs": _get(raw, "mc_dask", "runs"),
        "dask_workers": _get(raw, "mc_dask", "workers"),
        "dask_in_process_s": _get(raw, "mc_dask", "in_process_s"),
        "dask_per_run_cpu_ms": _get(raw, "mc_dask", "per_run_cpu_s") * 1e3,
        "dask_batch_fixed_cpu_s": _get(raw, "mc_dask", "batch_fixed_cpu_s"),
        "dask_local_s": _get(raw, "mc_dask", "local", "wall_s"),
        "dask_scheduler_s": _get(raw, "mc_dask", "scheduler", "wall_s"),
        "dask_local_overhead_per_run_cpu_ms": _get(raw, "mc_dask", "local",
                                                   "overhead_per_run_cpu_s") * 1e3,
        "dask_scheduler_overhead_per_run_cpu_ms": _get(raw, "mc_dask", "scheduler",
                                                       "overhead_per_run_cpu_s") * 1e3,
        "dask_projection_64_workers_1e5_runs_s": (suite.project_workers(raw["mc_dask"])
                                                  if "mc_dask" in raw else math.nan),
        "dask_projection_64_workers_1e6_runs_s": (suite.project_workers(raw["mc_dask"],
                                                                        runs=1000000)
                                                  if "mc_dask" in raw else math.nan),
        **_optimal_report(raw),
        "quick": quick,
        "load_average_1min": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
        "python": platform.python_version(),
    }
    rep["expression_drift_steps_ratio"] = _get(raw, "expression", "ratio")
    return rep


def _key(scenario: str) -> str:
    return scenario.replace("-", "_")


def _optimal_report(raw: dict) -> dict:
    """The keys of the ``"optimal"`` family (issue 12): replanning, offline plan, whole
    switch, rockit peer."""
    rep = {}
    ro = raw.get("replan_optimal", {})
    paper = suite.SCENARIO
    rep["optimal_replan_ms_median"] = _get(ro, paper, "warm", "median")
    rep["optimal_replan_ms_p95"] = _get(ro, paper, "warm", "p95")
    rep["optimal_cold_ms_median"] = _get(ro, paper, "cold", "median")
    rep["optimal_replan_failures"] = _get(ro, paper, "failures")
    for name in suite.REPLAN_SCENARIOS:
        # the warm fast path against IPOPT alone, the same solves side by side (CPU)
        k = _key(name)
        for which in ("fast", "ipopt"):
            for q in ("median", "p95"):
                rep[f"optimal_replan_{k}_cpu_{which}_ms_{q}"] = _get(ro, name,
                                                                    f"warm_cpu_{which}", q)
        rep[f"optimal_replan_{k}_fast_share"] = _get(ro, name, "fast_share")
    for name in suite.NEW_SCENARIOS:
        k = _key(name)
        rep[f"optimal_replan_{k}_ms_median"] = _get(ro, name, "warm", "median")
        rep[f"optimal_replan_{k}_ms_p95"] = _get(ro, name, "warm", "p95")
        rep[f"optimal_cold_{k}_ms_median"] = _get(ro, name, "cold", "median")
        rep[f"optimal_replan_{k}_failures"] = _get(ro, name, "failures")
        rep[f"optimal_infeasible_{k}"] = _get(ro, name, "infeasible", default="")
    for N in (5, 20):
        rep[f"optimal_offline{N}_s"] = _get(raw, "offline_optimal", "per_cycles", N, "total",
                                            "median")
        rep[f"optimal_offline{N}_first_call_s"] = _get(raw, "offline_optimal", "per_cycles", N,
                                                       "first_call_s")
    rep["switch_optimal_ms_median"] = _get(raw, "switch_optimal", "switch_ms", "median")
    rep["switch_optimal_ms_p95"] = _get(raw, "switch_optimal", "switch_ms", "p95")
    rep["rockit_ms_median"] = _get(raw, "rockit", "rockit_warm", "median")
    rep["rockit_cold_ms_median"] = _get(raw, "rockit", "rockit_cold", "median")
    rep["rockit_ours_ms_median"] = _get(raw, "rockit", "ours_warm", "median")
    rep["rockit_ours_cold_ms_median"] = _get(raw, "rockit", "ours_cold", "median")
    rep["rockit_optimum_rel_diff"] = _get(raw, "rockit", "objective_rel_diff_max")
    rep["rockit_iterations"] = _get(raw, "rockit", "iterations", default={})
    return rep


def _optimal_rows(rep: dict, raw: dict, met, switch_rows) -> list:
    """The lines of the ``"optimal"`` family, each next to its target (issue 12)."""
    ro = raw.get("replan_optimal", {})
    out = []
    for name, target in ((suite.SCENARIO, 5.0),) + tuple((n, 20.0) for n in
                                                         suite.REPLAN_SCENARIOS[1:]):
        r = ro.get(name, {})
        med, p95 = _get(r, "warm", "median"), _get(r, "warm", "p95")
        cold = _get(r, "cold", "median")
        if r.get("infeasible"):
            note = f"no certified plan (typed infeasible): {r['infeasible']}"
        elif r:
            note = (f"p95 {p95:.3g} ms, {_get(r, 'solves')} warm switches at the closed "
                    f"loop's exits, each its ladder's solves summed "
                    f"({_get(r, 'same_as_closed_loop'):.0%} the closed loop's own solves), "
                    f"{_get(r, 'failures')} of them failed (a rung climbed past); median "
                    f"{_get(r, 'iterations_median'):.3g} iterations; limits "
                    f"{_get(r, 'vmax'):.3g} m/s, {_get(r, 'amax'):.3g} m/s^2")
        else:
            note = "not run"
        if r.get("failed_runs"):
            seed, msg = r["failed_runs"][0]
            note += (f"; {len(r['failed_runs'])} closed-loop run(s) found no certified plan at "
                     f"a switch (seed {seed}: {msg[:120]})")
        out.append(Row(f"optimal family replanning, warm, median, {name}", med, "ms",
                       f"<= {target:g}", met(med, target), note))
        fast, alone = _get(r, "warm_cpu_fast", "median"), _get(r, "warm_cpu_ipopt", "median")
        if r and not r.get("infeasible"):
            out.append(Row(
                f"optimal family warm fast path, CPU per switch, median, {name}", fast, "ms",
                "<= 5", met(fast, 5.0),
                f"p95 {_get(r, 'warm_cpu_fast', 'p95'):.3g} ms (<= 25); IPOPT alone on the "
                f"same solves: median {alone:.3g} ms, p95 "
                f"{_get(r, 'warm_cpu_ipopt', 'p95'):.3g} ms; the fast path served "
                f"{_get(r, 'fast_served')} of {_get(r, 'fast_solves')} warm solves "
                f"({_get(r, 'fast_share'):.0%}), {_get(r, 'fast_failures')} failed"))
        out.append(Row(f"optimal family cold solve, median, {name}", cold, "ms", "<= 100",
                       met(cold, 100.0), f"{_get(r, 'cold', 'n', default=0)} solves from the "
                       "program's initial guess" if r and not r.get("infeasible") else ""))
    off = _get(raw, "offline_optimal", "per_cycles", default={})
    out.append(Row("optimal family offline plan, 20 cycles", rep["optimal_offline20_s"], "s",
                   "<= 2", met(rep["optimal_offline20_s"], 2.0),
                   f"whole call (solve, certificate, reference), program built; solve "
                   f"{_get(off, 20, 'solve_s'):.3g} s; first call with the build "
                   f"{rep['optimal_offline20_first_call_s']:.3g} s; 5 cycles "
                   f"{rep['optimal_offline5_s']:.3g} s"))
    out += switch_rows("switch_optimal", "optimal", None)
    rk = raw.get("rockit", {})
    it = rep["rockit_iterations"]
    out.append(Row("rockit peer (one excursion, same program), warm, median",
                   rep["rockit_ms_median"], "ms", "", None,
                   f"ours {rep['rockit_ours_ms_median']:.3g} ms; cold: rockit "
                   f"{rep['rockit_cold_ms_median']:.3g} ms, ours "
                   f"{rep['rockit_ours_cold_ms_median']:.3g} ms; IPOPT iterations (median) "
                   + ", ".join(f"{k} {v:.0f}" for k, v in it.items())))
    out.append(Row("rockit peer, optimum vs ours, relative difference",
                   rep["rockit_optimum_rel_diff"], "", "<= 1e-5",
                   met(rep["rockit_optimum_rel_diff"], 1e-5),
                   f"largest over {_get(rk, 'compared', default=0)} solves; share within "
                   f"{_get(rk, 'share_diff_max'):.1e}, T1..T3 within "
                   f"{_get(rk, 'T_diff_max'):.1e} s; our constraints at rockit's optimum "
                   f"within {_get(rk, 'violation_max'):.1e}"))
    return out


def rows(rep: dict, raw: dict) -> list:
    """The table of the report."""
    def met(v, limit, below=True):
        if v is None or not isinstance(v, (int, float)) or not math.isfinite(v):
            return None
        return v <= limit if below else v >= limit

    def spread(*keys, scale=1.0, unit=""):
        s = _get(raw, *keys, default=None)
        if not isinstance(s, dict):
            return ""
        return f"min {s['min'] * scale:.3g}, max {s['max'] * scale:.3g}{unit}, n = {s['n']}"

    ss_floor = rep["smootherstep_plan_excursion_us"]
    def switch_rows(name, label, target_ms):
        med = _get(raw, name, "switch_ms", "median")
        p95 = _get(raw, name, "switch_ms", "p95")
        kinds = "; ".join(f"{k} {_get(raw, name, k + '_ms', 'median'):.3g} ms"
                          for k in ("stable", "excursion") if k + "_ms" in raw.get(name, {}))
        note = (f"{spread(name, 'switch_ms')}, {_get(raw, name, 'runs', default='?')} runs; "
                f"median by phase planned: {kinds}; fast path "
                f"{_get(raw, name, 'fast_path_share'):.0%}; the solve "
                f"{_get(raw, name, 'solve_share_of_switch'):.0%} of the switch time")
        return [Row(f"whole switch, {label}, median", med, "ms",
                    "" if target_ms is None else f"<= {target_ms:g}",
                    None if target_ms is None else met(med, target_ms), note),
                Row(f"whole switch, {label}, p95", p95, "ms", "<= 3 x median",
                    met(p95 / med if med else math.nan, 3.0), f"p95 / median {p95 / med:.2f}"
                    if med else "")]

    R = [
        *switch_rows("switch", "paper-blends (default)", 1.0),
        *switch_rows("switch_quintic", "quintic", None),
        *switch_rows("switch_free", "free", 5.0),
        Row("whole switch, default family, KKT in generated C, median",
            rep["codegen_switch_ms_median"], "ms", "<= 0.2",
            met(rep["codegen_switch_ms_median"], 0.2),
            f"p95 {rep['codegen_switch_ms_p95']:.3g} ms; {spread('switch_codegen', 'switch_ms')}"
            f"; the Newton loop, the certificate and the records still in Python"),
        Row("warm solve, KKT in generated C vs Python, median", rep["codegen_solve_ms_median"],
            "ms", "", None,
            f"Python {rep['codegen_python_solve_ms_median']:.3g} ms; same optimum: max rel. "
            f"difference {rep['codegen_max_rel_diff']:.1e} over "
            f"{_get(raw, 'codegen', 'compared', default='?')} states (target 1e-9)"),
        Row("NLP replanning, warm, median", rep["replan_ms_median"], "ms", "<= 1",
            met(rep["replan_ms_median"], 1.0),
            f"{spread('replan', 'warm')}; pattern {_get(raw, 'replan', 'pattern', default='?')}"
            "; ends: " + ", ".join(f"{k} {v}" for k, v in rep["replan_warm_statuses"].items())),
        Row("NLP replanning, warm, p95", rep["replan_ms_p95"], "ms"),
        Row("NLP replanning, cold", rep["replan_cold_ms"], "ms", "",
            None, f"first solve after build {rep['replan_first_solve_ms']:.3g} ms; build "
                  f"{rep['replan_build_ms']:.0f} ms"),
        Row("NLP replanning, free transitions, warm, median", rep["replan_free_ms_median"],
            "ms", "", None,
            f"p95 {rep['replan_free_ms_p95']:.3g} ms, cold {rep['replan_free_cold_ms']:.3g} "
            f"ms; pattern {_get(raw, 'replan_free', 'pattern', default='?')}; failures "
            f"{_get(raw, 'replan_free', 'failures', default='?')}"),
        Row("smootherstep plan_excursion (floor)", ss_floor / 1e3, "ms", "", None,
            f"plan_stable {rep['smootherstep_plan_stable_us'] / 1e3:.3g} ms"),
        Row("SLSQP (numpy, FD gradients), warm, median", rep["slsqp_warm_ms_median"], "ms", "",
            None, f"cold {rep['slsqp_cold_ms_median']:.3g} ms; optima agree: share within "
                  f"{rep['slsqp_share_diff_max']:.1e}, T1..Ta within "
                  f"{rep['slsqp_var_rel_diff_max']:.1e} rel."),
        Row("speed-up NLP (CasADi) vs SLSQP, warm", rep["speedup_vs_scipy_slsqp"], "x",
            ">= 20",
            met(rep["speedup_vs_scipy_slsqp"], 20.0, below=False),
            f"cold {rep['speedup_vs_scipy_slsqp_cold']:.3g} x"),
        Row("offline plan, 20 cycles, solve", rep["offline20_ms"], "ms", "<= 100",
            met(rep["offline20_ms"], 100.0),
            f"whole call {rep['offline20_total_ms']:.0f} ms (certificate included); one-time "
            f"build {rep['offline20_build_ms']:.0f} ms"),
        Row("offline plan, 50 cycles, solve", rep["offline50_ms"], "ms", "<= 500",
            met(rep["offline50_ms"], 500.0),
            f"whole call {rep['offline50_total_ms']:.0f} ms (certificate included); started "
            f"from the 2-cycle optimum repeated"),
        Row("offline growth exponent (solve vs cycles, from 5)", rep["growth_exponent"], "",
            "", None,
            "solve ms by cycles: " + ", ".join(f"{k}: {v:.3g}" for k, v in
                                                rep["offline_solve_ms"].items())
            + "; local slopes " + ", ".join(f"{k}: {v:.2f}" for k, v in
                                            rep["growth_exponent_local"].items())),
        Row("offline worst local slope (and perturbed variants)",
            rep["offline_worst_local_slope"], "", "<= 1.3",
            met(rep["offline_worst_local_slope"], 1.3),
            f"time per cycle within a factor {rep['offline_per_cycle_ratio']:.2f} (target 2); "
            f"{len(_get(raw, 'offline_variants', 'variants', default=[]))} variants (speed "
            f"limit and V_M x U[0.9, 1.1]): worst slope "
            f"{rep['offline_variants_worst_local_slope']:.2f}, all certified: "
            f"{rep['offline_variants_all_certified']}"),
        Row("closed loop, one run", rep["sim_steps_per_s_single"], "steps/s", "", None,
            f"streaming {rep['sim_steps_per_s_single_streaming']:.3g} steps/s"),
        Row("closed loop, 1000 runs batched, 1 process", rep["sim_steps_per_s_batched"],
            "steps/s", ">= 5e6", met(rep["sim_steps_per_s_batched"], 5e6, below=False),
            f"wall {spread('batched', 'wall', unit=' s')}; per CPU-second (what the machine's "
            f"other load does not take): {rep['sim_steps_per_cpu_s_batched']:.3g}"),
        Row(f"closed loop, 1000 runs, {rep['batched_workers']} processes",
            rep["sim_steps_per_s_batched_workers"], "steps/s", "", None, ""),
        Row("solve_ivp baseline, one run", rep["solve_ivp_steps_per_s"], "steps/s", "", None,
            f"max state difference {rep['solve_ivp_max_state_diff']:.1e} m"),
        Row("speed-up vs solve_ivp, one run", rep["speedup_vs_solve_ivp"], "x", "", None,
            f"batched: {rep['speedup_vs_solve_ivp_batched']:.3g} x"),
        Row("Monte Carlo 1000 runs, smootherstep", rep["montecarlo_1000_s_smootherstep"], "s",
            "", None, f"{rep['batched_workers']} processes: "
                      f"{rep['montecarlo_1000_s_smootherstep_workers']:.3g} s"),
        Row("Monte Carlo 1000 runs, NLP (EXTRAPOLATED)",
            rep["montecarlo_1000_s_nlp_extrapolated"], "s", "", None,
            f"1000 x switch time per run of {rep['montecarlo_nlp_runs_measured']} measured "
            f"runs + the smootherstep line's array work; switch median "
            f"{rep['montecarlo_nlp_switch_ms_median']:.3g} ms, the solve "
            f"{rep['montecarlo_nlp_solve_ms_median']:.3g} ms of it"),
        Row("Monte Carlo 1000 runs, NLP, 1 process (measured)", rep["montecarlo_1000_nlp_s"],
            "s", "<= 20", met(rep["montecarlo_1000_nlp_s"], 20.0),
            f"{rep['montecarlo_1000_nlp_violations']} violations" if "mc_nlp_1000" in raw
            else "full run only"),
        Row("Monte Carlo 1000 runs, both designs", rep["montecarlo_1000_s"], "s", "<= 60",
            met(rep["montecarlo_1000_s"], 60.0),
            "NLP part extrapolated" if rep["montecarlo_1000_nlp_extrapolated"] else
            f"measured, {rep['montecarlo_1000_measured_workers']} processes: NLP "
            f"{rep['montecarlo_1000_measured_nlp_s']:.3g} s "
            f"({rep['montecarlo_1000_measured_nlp_violations']} violations), smootherstep "
            f"{rep['montecarlo_1000_measured_smootherstep_s']:.3g} s"),
    ]
    if "expression" in raw:
        e = raw["expression"]
        R.append(Row(f"closed loop, expression drift / linear, {e['runs']} runs",
                     e["ratio"], "x", ">= 0.5", met(e["ratio"], 0.5, below=False),
                     f"expression {e['expression_steps_per_s']:.3g} steps/s, linear "
                     f"{e['linear_steps_per_s']:.3g} steps/s (interleaved, medians of "
                     f"{e['repeats']})"))
    R += _optimal_rows(rep, raw, met, switch_rows)
    if "moving" in raw:
        m = raw["moving"]
        R.append(Row(f"optimize {m['scenario']} --runs {m['runs']} (a moving region)",
                     m["moving_s"]["median"], "s", "<= 60", met(m["moving_s"]["median"], 60.0),
                     f"min {m['moving_s']['min']:.3g}, max {m['moving_s']['max']:.3g} s, n = "
                     f"{m['moving_s']['n']}; {m['ratio']:.3g} x optimize {m['baseline']} "
                     f"--runs {m['runs']} ({m['baseline_s']['median']:.3g} s), interleaved"))
    if "mc_dask" in raw:
        R += _dask_rows(rep, raw["mc_dask"])
    return R


def _dask_rows(rep: dict, d: dict) -> list:
    """The lines of the runs beyond one process (:func:`suite.montecarlo_distributed`)."""
    n, w = d["runs"], d["workers"]
    load = lambda m: f"load average {m['load'][0]:.1f} to {m['load'][1]:.1f}"  # noqa: E731
    out = [Row(f"Monte Carlo {n} NLP runs, 1 process", d["in_process_s"], "s", "", None,
               f"one batch; CPU {d['in_process_cpu_s']:.3g} s, {d['per_run_cpu_s'] * 1e3:.0f} "
               f"ms a run; a batch's fixed cost (the per-step loop) "
               f"{d['batch_fixed_cpu_s']:.2g} s; {d['violations']} violations; {load(d)}")]
    for key, what in (("local", f"local cluster, {w} workers"),
                      ("scheduler", f"scheduler + {w} workers (own processes)")):
        m = d[key]
        out.append(Row(f"Monte Carlo {n} NLP runs, {what}", m["wall_s"], "s", "", None,
                       f"speed-up {m['speedup']:.2f} x in wall time, {m['speedup_per_worker']:.2f}"
                       f" per worker; CPU {m['cpu_s']:.3g} s, overhead "
                       f"{m['overhead_per_run_cpu_s'] * 1e3:.1f} ms a run (efficiency "
                       f"{m['cpu_efficiency']:.2f}); start-up {m['start_s']:.1f} s apart; "
                       f"figures identical {m['identical']}/{n}; {load(m)}"))
    out.append(Row("64 workers, 1e5 NLP runs (PROJECTION, not measured)",
                   rep["dask_projection_64_workers_1e5_runs_s"], "s", "", None,
                   "runs x (CPU per run + scheduler overhead per run) / 64, from the lines "
                   f"above, a free core per worker; 1e6 runs: "
                   f"{rep['dask_projection_64_workers_1e6_runs_s']:.3g} s"))
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks", description=(
        "Benchmarks of dwellplan on paper-simulation: NLP replanning latency and offline "
        "planning, closed-loop throughput, 1000-run Monte Carlo, next to SciPy SLSQP, SciPy "
        "solve_ivp and the paper's closed-form design."))
    p.add_argument("--quick", action="store_true", help="smaller sizes: under 2 minutes")
    p.add_argument("--json", metavar="FILE", help="write the report (and raw numbers) here")
    p.add_argument("--only", nargs="+", choices=BENCHMARKS, help="run only these")
    p.add_argument("--workers", type=int, default=2,
                   help="processes for the parallel Monte Carlo line (default 2)")
    args = p.parse_args(argv)
    tic = time.perf_counter()
    out = run(args.quick, args.only, args.workers)
    rep, raw = out["report"], out["raw"]
    if args.only is None:
        print(format_table(rows(rep, raw)))
    else:
        print(json.dumps(rep, indent=2, default=str))
    print(f"\n{'quick' if args.quick else 'full'} run, {time.perf_counter() - tic:.0f} s, "
          f"{rep['cpu_count']} cores, load average {rep['load_average_1min']:.2f} at the end",
          file=sys.stderr)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump({**rep, "raw": raw}, fh, indent=2, default=_jsonable)
    return 0


def _jsonable(o):
    if hasattr(o, "item"):
        return o.item()
    if isinstance(o, tuple):
        return list(o)
    return str(o)


if __name__ == "__main__":
    sys.exit(main())
