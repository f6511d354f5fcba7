"""Typed results: fields, not string keys; the dict spelling of 0.1 still works, deprecated."""

import dataclasses

import pytest

import planner
from planner.records import Cycle, ExcursionRecord, SolverStats, StableRecord
from sim import simulate
from sim.metrics import RunFigures, average_figures


@pytest.fixture(scope="module")
def nlp_plan():
    return planner.plan("paper-simulation", design="nlp", cycles=2, vmax=5.5, amax=38.0)


def test_plan_records_are_typed(nlp_plan):
    p = nlp_plan
    assert isinstance(p.cycles[1], Cycle)
    assert isinstance(p.cycles[1].stable, StableRecord)
    assert isinstance(p.cycles[1].excursion, ExcursionRecord)
    assert isinstance(p.solver, SolverStats) and p.solver.success
    assert p.cycles[-1].excursion is None
    w = p.cycles[1].excursion.weights
    assert len(w) == 3 and sum(w) == pytest.approx(1.0)
    times = p.cycles[1].excursion.switching_times
    assert list(times) == sorted(times) and times[0] == p.cycles[1].excursion.t0


def test_the_old_dict_spelling_works_with_a_deprecation_warning(nlp_plan):
    p = nlp_plan
    with pytest.warns(DeprecationWarning, match=r"Cycle\['excursion'\] is deprecated"):
        ex = p.cycles[1]["excursion"]
    with pytest.warns(DeprecationWarning, match="use .weights"):
        assert ex["weights"] == p.cycles[1].excursion.weights
    with pytest.warns(DeprecationWarning):
        assert p.solver["success"] is True
    log, = simulate("paper-simulation", planner.SmootherstepPolicy, duration=3.0)
    fig = average_figures([log], "paper-simulation")
    assert isinstance(fig, RunFigures)
    with pytest.warns(DeprecationWarning):
        assert fig["on_path_share"] == fig.on_path_share
    with pytest.raises(KeyError):
        fig["no_such_figure"]
    with pytest.raises(TypeError):
        list(fig)


def test_records_are_frozen(nlp_plan):
    with pytest.raises(dataclasses.FrozenInstanceError):
        nlp_plan.cycles[0].stable.duration = 1.0


def test_a_flown_excursions_record_has_its_phases_time_shares():
    """The record of an excursion flown from earlier segments: duration to the last end,
    weights the time in each phase over it."""
    from types import SimpleNamespace

    from planner.policy import PhaseRecord

    segs = [SimpleNamespace(phase=ph, duration=d, t1=t1)
            for ph, d, t1 in (("exit", 0.3, 2.3), ("path", 0.6, 2.9), ("path", 0.4, 3.3),
                              ("return", 0.2, 3.5))]
    r = PhaseRecord.flown_excursion(2.0, segs, 0.1, 0.2, 2.8, 0.6)
    assert r.kind == "excursion" and r.duration == pytest.approx(1.5) and r.cushion == 0.6
    assert r.dwell_bound == 2.8 and (r.e1, r.e2) == (0.1, 0.2)
    assert r.weights == pytest.approx((0.2, 1.0 / 1.5, 0.2 / 1.5))
