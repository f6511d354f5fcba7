"""Each run depends only on its scenario, its design options and its seed: never on its batch."""

import math

import pytest

from planner.nlp import NlpOptions
from planner.plan import online_policy
from sim.metrics import TIMED
from sim.montecarlo import montecarlo

LIMITS = dict(vmax=5.54, amax=39.3)


def _same(a, b):
    a, b = a.as_dict(), b.as_dict()
    return all(a[k] == b[k] or (math.isnan(a[k]) and math.isnan(b[k])) for k in a
               if k not in TIMED)


@pytest.mark.parametrize("options", [
    NlpOptions(),
    # the quintic programs and their fast path take 10 s to build: the full tier only (the
    # sharing of programs and the warm starts kept per run are the same code for each family)
    pytest.param(NlpOptions(transitions="quintic"), marks=pytest.mark.slow)],
    ids=["paper-blends", "quintic"])
def test_an_nlp_run_alone_equals_the_same_seed_in_any_batch(options):
    """The issue's measurement: the seed run alone, and fourth in a batch, gave 0.48138 and
    0.48234. Programs are shared, warm starts are not."""
    factory = online_policy("nlp", options=options, **LIMITS)
    kw = dict(duration=5.0, progress=False)      # three switches
    alone = montecarlo("paper-simulation", factory, [3], **kw).figures[0]
    ahead = montecarlo("paper-simulation", factory, [0, 1, 2, 3], **kw).figures[3]
    behind = montecarlo("paper-simulation", factory, [5, 3], batch=1, **kw).figures[1]
    assert _same(alone, ahead), (alone, ahead)
    assert _same(alone, behind), (alone, behind)


@pytest.mark.slow
def test_the_free_family_is_reproducible_too():
    factory = online_policy("nlp", options=NlpOptions(transitions="free", remeasure=0.1),
                            **LIMITS)
    kw = dict(duration=6.0, progress=False)
    alone = montecarlo("paper-simulation", factory, [2], **kw).figures[0]
    inside = montecarlo("paper-simulation", factory, [7, 2, 1], **kw).figures[1]
    assert _same(alone, inside), (alone, inside)


@pytest.mark.slow
def test_a_run_gives_the_same_figures_here_on_a_local_cluster_and_on_a_scheduler(
        dask_scheduler):
    """Jobs travel as data (scenario text, design, seeds); each run's figures are the same in
    this process (the old montecarlo API and run_jobs), on a local cluster of two worker
    processes and on a separately started scheduler with two workers."""
    from sim.distributed import connect, run_jobs
    from sim.jobs import Design, jobs_for

    address, _ = dask_scheduler
    kw = dict(duration=4.0)
    designs = {"quintic": Design("nlp", NlpOptions(transitions="quintic"), **LIMITS),
               "smootherstep": Design("smootherstep")}
    jobs = [job for tag, d in designs.items()
            for job in jobs_for("paper-simulation", d, range(4), batch=2, tag=tag, **kw)]

    def figures(results):
        out = {(r.tag, s): f for r in results for s, f in r.completed}
        assert len(out) == 8
        return out

    here = figures(run_jobs(jobs, progress=False))
    for tag, d in designs.items():
        old = montecarlo("paper-simulation", d, range(4), progress=False, **kw).figures
        assert all(_same(here[(tag, s)], f) for s, f in enumerate(old))
    with connect(workers=2) as client:
        local = figures(run_jobs(jobs, client=client, progress=False))
    remote = figures(run_jobs(jobs, client=address, progress=False))
    for key, f in here.items():
        assert _same(f, local[key]), (key, f, local[key])
        assert _same(f, remote[key]), (key, f, remote[key])
