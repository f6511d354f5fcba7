"""The solve-time figures: a run's median and 95th percentile, and their pooling over runs."""

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from planner.plan import online_policy
from sim import simulate
from sim.metrics import FIGURES, RunFigures, average, figures, solve_times
from sim.montecarlo import montecarlo

LIMITS = dict(vmax=5.54, amax=39.3)


def _record_times(policy) -> list:
    """The solves straight from the schedule's records, written out again."""
    out = []
    for r in policy.schedule:
        out.append(r.solve_ms)
    for r in policy.schedule:
        out.extend(r.replans)
    return out


def _figures(**kw) -> RunFigures:
    base = dict.fromkeys(FIGURES, 0.0)
    base.update(violations=0, fallbacks=0)
    return RunFigures(**{**base, **kw})


def test_a_runs_median_and_p95_are_numpys_over_its_records():
    """The NLP's closed loop on two seeds: each run's figures against numpy on the schedule's
    records; averaged, the pooled records' median and percentile (not the mean of medians)."""
    logs = simulate("paper-simulation", online_policy("nlp", **LIMITS), seeds=[0, 1],
                    duration=6.0)
    per = [figures(lg, "paper-simulation") for lg in logs]
    pooled = []
    for lg, f in zip(logs, per):
        ms = _record_times(lg.policy)
        assert len(ms) >= 4
        assert f.solve_ms_median == float(np.median(ms))
        assert f.solve_ms_p95 == float(np.percentile(ms, 95))
        assert f.solve_ms_median <= f.solve_ms_p95 <= max(ms)
        pooled += ms
    avg = average(per)
    assert avg.solve_ms_median == float(np.median(pooled))
    assert avg.solve_ms_p95 == float(np.percentile(pooled, 95))
    assert sorted(avg.solve_times_ms) == sorted(pooled)


def test_replans_count_among_the_solves():
    """A schedule of 1, 2, ..., 20 ms, ten of them replans: the p95 of the linear interpolation
    is 19 + 0.05 * (20 - 19) = 19.05 ms (rank 0.95 * 19 = 18.05), the median 10.5 ms."""
    sched = [SimpleNamespace(solve_ms=float(k), replans=(float(k + 10),)) for k in range(1, 11)]
    ms = solve_times(SimpleNamespace(schedule=sched))
    assert sorted(ms) == [float(k) for k in range(1, 21)]
    f = _figures(solve_ms_median=1.0, solve_ms_p95=1.0, solve_times_ms=ms)
    one = average([f])
    assert one.solve_ms_p95 == pytest.approx(19.05, abs=1e-12)
    assert one.solve_ms_median == 10.5


def test_pooled_over_runs_and_honest_without_the_times():
    """Two runs of 1-10 ms and 11-20 ms pool to 1-20 ms: p95 19.05, median 10.5. Without
    the times (figures from a report's numbers) the median is the mean of the medians and the
    p95 the worst run's."""
    a = _figures(solve_ms_median=5.5, solve_ms_p95=9.55,
                 solve_times_ms=tuple(float(k) for k in range(1, 11)))
    b = _figures(solve_ms_median=15.5, solve_ms_p95=19.55,
                 solve_times_ms=tuple(float(k) for k in range(11, 21)))
    avg = average([a, b])
    assert avg.solve_ms_p95 == pytest.approx(19.05, abs=1e-12)
    assert avg.solve_ms_median == 10.5
    bare = average([replace(a, solve_times_ms=None), b])
    assert bare.solve_ms_median == pytest.approx(10.5) and bare.solve_ms_p95 == 19.55
    assert bare.solve_times_ms is None
    empty = average([_figures(solve_times_ms=())])
    assert (empty.solve_ms_median, empty.solve_ms_p95) == (0.0, 0.0)


def test_the_times_are_not_a_figure_and_the_monte_carlo_carries_them():
    """``solve_times_ms`` stays out of ``as_dict`` (report.json) and of comparisons; the batched
    Monte Carlo's runs carry the same number of solves as the logged ones."""
    logs = simulate("paper-simulation", online_policy("smootherstep"), seeds=[0, 1],
                    duration=4.0)
    res = montecarlo("paper-simulation", online_policy("smootherstep"), [0, 1], duration=4.0,
                     progress=False)
    for lg, f in zip(logs, res.figures):
        assert len(f.solve_times_ms) == len(_record_times(lg.policy))
        assert "solve_times_ms" not in f.as_dict() and "solve_ms_p95" in f.as_dict()
        assert f == replace(f, solve_times_ms=None)
    assert len(res.average().solve_times_ms) == sum(len(f.solve_times_ms) for f in res.figures)
