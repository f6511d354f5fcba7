"""Sweeps and jobs in this process: the file's one-line errors, the table and figure, the
failed runs of a job, the exact reduction, an unreachable scheduler."""

import csv
import math
import random
import statistics

import pytest

from dwellplan.cli import main
from planner.policy import PlanningError
from sim import distributed, jobs
from sim.distributed import _Group
from sim.jobs import Design, Job, JobResult, run_job
from sim.metrics import FIGURES
from sim.montecarlo import montecarlo

GRID = '[grid]\n"bounds.V_M" = [0.15, 0.2025]\n'


@pytest.mark.parametrize("text, message", [
    ('[grid]\n"limits.sped" = [5.0]\n',
     '[grid] "limits.sped" = [5.0]: unknown key of [limits]; did you mean \'speed\'? '
     '(allowed: speed, accel)'),
    ('[grid]\n"limit.speed" = [5.0]\n',
     '[grid] "limit.speed" = [5.0]: unknown section \'limit\'; did you mean \'limits\'? '
     '(allowed: system, disturbance, gains, bounds, region, path, limits, design, simulation)'),
    ('[grid]\n"limits.speed" = [-1.0]\n', "[grid] limits.speed = -1.0: must be > 0"),
    ('[grid]\n"bounds.V_T" = [0.3]\n', "[grid] bounds.V_T = 0.3: must be < bounds.V_M = 0.2025"),
    ('[grid]\ntransitions = ["fast"]\n',
     "[grid] transitions = 'fast': allowed: 'paper-blends', 'quintic', 'free', 'optimal'"),
    ('[grid]\ntransition = ["free"]\n',
     '[grid] transition = ["free"]: unknown key; did you mean \'transitions\'? (allowed: a '
     'scenario field as "section.field", or an NLP option: method, samples, backoff, '
     'min_partition, margin, v_margin, on_failure, transitions, remeasure, entry_speed, '
     'aggregate, fast_path, codegen, vmax, amax)'),
    ('designs = ["smootherstep"]\n[grid]\nsamples = [5]\n',
     '[grid] samples: an option of the NLP design, but designs = ["smootherstep"]'),
    ('[grid]\nsamples = [5.5]\n', "[grid] samples = 5.5: must be an integer >= 1"),
    ('[grid]\n"limits.speed" = []\n', '[grid] "limits.speed" = []: must be a non-empty list '
                                      'of values'),
    ('designs = ["npl"]\n' + GRID, 'designs = ["npl"]: a non-empty list of different names '
                                   "from 'nlp', 'smootherstep'; did you mean 'nlp'?"),
    ("seeds = 0\n" + GRID, "seeds = 0: must be a count from 1 to 10000000, or a list of seeds"),
    ("sedes = 3\n" + GRID, "sedes = 3: unknown key; did you mean 'seeds'? (allowed: scenario, "
                           "designs, seeds, duration, disturbance, batch, nlp, grid)"),
    ("duration = 0.001\n" + GRID, "simulation.duration = 0.001: must be at least 10 steps of "
                                  "simulation.dt = 0.001 s (at least 0.01 s)"),
    ('[nlp]\nremeasure = 0.1\n' + GRID, "[nlp] remeasure needs transitions = 'free' or "
                                        "'optimal' (the stable phase must hold the reference "
                                        "at rest to be cut at a checkpoint)"),
    ("[nlp]\nvmax = 5.0\n[grid]\n\"limits.speed\" = [5.5]\n",
     "vmax = 5.0: the scenario sets limits.speed = 5.5, which the NLP takes; give one of them"),
    ("[grid]\n", "[grid]: give at least one key = [values]: a scenario field as "
                 '"section.field" or an NLP option (method, samples, backoff, min_partition, '
                 "margin, v_margin, on_failure, transitions, remeasure, entry_speed, aggregate, "
                 "fast_path, codegen, vmax, amax)"),
    ("[grid\n", "TOML syntax error: Expected ']' at the end of a table declaration (at line 1, "
                "column 6)"),
])
def test_a_bad_sweep_file_is_one_line_exit_2_and_nothing_written(tmp_path, capsys, text,
                                                                  message):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    out = tmp_path / "out"
    assert main(["--sweep", str(f), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err == f"optimize: {f}: {message}\n" or (
        "TOML" in message and err.startswith(f"optimize: {f}: TOML syntax error")), err
    assert not out.exists()


@pytest.mark.parametrize("args, message", [
    (["--design", "nlp"], "--design: not with --sweep (the sweep file sets the designs, seeds, "
                          "duration, disturbance and NLP options)"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"],
     "--workers and --scheduler: give one (a local cluster of N worker processes, or the "
     "address of a running scheduler)"),
])
def test_flags_that_do_not_go_with_a_sweep(tmp_path, capsys, args, message):
    f = tmp_path / "s.toml"
    f.write_text(GRID)
    assert main(["--sweep", str(f), "--out", str(tmp_path / "out"), *args]) == 2
    assert capsys.readouterr().err == f"optimize: {message}\n"


def test_an_unreachable_scheduler_is_one_line_exit_2_and_nothing_written(tmp_path, capsys,
                                                                        monkeypatch):
    monkeypatch.setattr(distributed, "CONNECT_TIMEOUT_S", 0.3)
    out = tmp_path / "out"
    assert main(["--scheduler", "tcp://127.0.0.1:1", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("optimize: --scheduler tcp://127.0.0.1:1: cannot reach the "
                          "scheduler: ") and err.endswith("; nothing written\n"), err
    assert len(err.splitlines()) == 1 and not out.exists()


def test_the_sweep_command_writes_its_table_and_figure(tmp_path, capsys):
    f = tmp_path / "vm.toml"
    f.write_text('designs = ["smootherstep"]\nseeds = [4, 9]\nduration = 2.0\n' + GRID)
    out = tmp_path / "out"
    assert main(["--sweep", str(f), "--out", str(out)]) == 0
    stdout = capsys.readouterr().out
    assert stdout.splitlines()[0].startswith("vm: paper-simulation, 2 rows x 2 seeds = 4 runs, "
                                             "in this process")
    assert stdout.splitlines()[-2:] == [f"wrote {out / 'vm.csv'}", f"wrote {out / 'vm.png'}"]
    assert (out / "vm.png").read_bytes()[:4] == b"\x89PNG"
    head, *rows = list(csv.reader((out / "vm.csv").read_text().splitlines()))
    assert head[:5] == ["design", "bounds.V_M", "runs", "failures", "violations"]
    assert head[5:-1] == [f"{k}_{s}" for k in FIGURES for s in ("mean", "std")]
    assert head[-1] == "failed"
    assert [r[:4] for r in rows] == [["smootherstep", "0.15", "2", "0"],
                                     ["smootherstep", "0.2025", "2", "0"]]
    # the row's figures are those of the same runs from the Monte Carlo API
    from planner import load_scenario

    sc = load_scenario("paper-simulation").replace(bounds__V_M=0.15)
    per = montecarlo(sc, Design("smootherstep"), [4, 9], duration=2.0, progress=False).figures
    col = head.index("on_path_share_mean")
    shares = [p.on_path_share for p in per]
    assert float(rows[0][col]) == pytest.approx(statistics.fmean(shares), rel=1e-14)
    assert float(rows[0][col + 1]) == pytest.approx(statistics.stdev(shares), rel=1e-9)


def test_a_job_finds_its_failing_run_and_keeps_the_others(monkeypatch):
    """When the batch raises, each seed runs alone: only seed 3 fails, the others' figures
    are those of the batch without it."""
    real = jobs.montecarlo

    def failing(problem, design, seeds, *a, **kw):
        if 3 in seeds:
            raise PlanningError("no certified phase (a test)", "solver")
        return real(problem, design, seeds, *a, **kw)

    job = Job.of("paper-simulation", Design("smootherstep"), [1, 3, 5], duration=2.0)
    monkeypatch.setattr(jobs, "montecarlo", failing)
    res = run_job(job)
    monkeypatch.setattr(jobs, "montecarlo", real)
    assert [str(f) for f in res.failures] == ["seed 3: PlanningError: no certified phase (a test)"]
    assert res.failures[0].kind == "solver" and res.figures[1] is None
    want = run_job(Job.of("paper-simulation", Design("smootherstep"), [1, 5], duration=2.0))
    got = [f for f in res.figures if f is not None]
    assert [g.on_path_share for g in got] == [w.on_path_share for w in want.figures]
    assert [g.max_V for g in got] == [w.max_V for w in want.figures]


def test_the_reduction_does_not_depend_on_the_order_of_arrival():
    res = run_job(Job.of("paper-simulation", Design("smootherstep"), range(6), duration=2.0))
    pieces = [JobResult("g", (s,), (f,)) for s, f in zip(res.seeds, res.figures)]
    stats = []
    for seed in range(4):
        random.Random(seed).shuffle(pieces)
        g = _Group()
        for p in pieces:
            g.add(p)
        stats.append(g.stats())
    assert all(s == stats[0] for s in stats)
    for key in FIGURES:
        vals = [getattr(f, key) for f in res.figures]
        vals = [v for v in vals if not math.isnan(v)]
        if len(vals) > 1:
            assert getattr(stats[0].mean, key) == math.fsum(vals) / len(vals) or \
                getattr(stats[0].mean, key) == pytest.approx(statistics.fmean(vals), rel=1e-15)
            assert getattr(stats[0].std, key) == pytest.approx(statistics.stdev(vals), rel=1e-9,
                                                               abs=1e-15)
