"""Certified plans played back in closed loop to their exact end, and past it.

The certificate covers a plan's own time only; a playback stops at the last sample at or
before the plan's end (:func:`planner.plan.playback_duration`), and a policy asked for more
holds the reference where the plan left it, so that ``V`` does not jump there (issue 31: an
optimal plan on a rectangle, played 0.3 ms past its end, held the reference at a blend anchor
away from its curve's last point, and ``V`` jumped from 2.4e-5 to 0.264)."""

import warnings

import numpy as np
import pytest

import planner
from planner.policy import UncertifiedPlanWarning
from planner.nlp import NlpOptions
from planner.plan import PlaybackPolicy, playback_duration
from sim import figures, simulate

LIMITS = {"vmax": 5.54, "amax": 39.3}

# (scenario, design, family, start): every family, a disk, a rectangle, two disjoint disks and
# a moving disk; the quick tier flies one blend plan and one curve plan of the disk
CASES = [
    ("paper-simulation", "nlp", "optimal", "initial"),
    ("paper-simulation", "nlp", "paper-blends", "initial"),
    pytest.param("paper-simulation", "nlp", "quintic", "initial", marks=pytest.mark.slow),
    pytest.param("paper-simulation", "nlp", "free", "initial", marks=pytest.mark.slow),
    pytest.param("paper-simulation", "smootherstep", None, "exit", marks=pytest.mark.slow),
    pytest.param("mocap-rectangle", "nlp", "optimal", "exit", marks=pytest.mark.slow),
    pytest.param("mocap-rectangle", "smootherstep", None, "exit", marks=pytest.mark.slow),
    pytest.param("two-zones", "smootherstep", None, "exit", marks=pytest.mark.slow),
    pytest.param("carrier", "nlp", "optimal", "initial", marks=pytest.mark.slow),
    pytest.param("carrier", "smootherstep", None, "exit", marks=pytest.mark.slow),
]


def _plan(name, design, family, start):
    kw = {"options": NlpOptions(transitions=family), **LIMITS} if design == "nlp" else {}
    with warnings.catch_warnings():
        warnings.simplefilter("error", UncertifiedPlanWarning)
        return planner.plan(name, design, cycles=1, start=start, **kw)


def _flown(sc, p, start):
    """The scenario the plan holds for: its own initial state, or for steady cycles from the
    exit state (``e1 = 0``, ``||e2|| = sqrt(2 V_T)``) the estimate on the reference's first
    point and the state just inside that error from it."""
    if start == "initial":
        return sc
    xd = np.asarray(p.reference([0.0])[0][0], float)
    e2 = np.zeros_like(xd)
    e2[sc.system.position[0]] = 0.999 * np.sqrt(2.0 * sc.bounds.V_T)
    return sc.replace({"system.xhat0": tuple(xd), "system.x0": tuple(xd + e2)})


@pytest.mark.parametrize("name, design, family, start", CASES)
def test_a_certified_plan_played_to_its_end_and_past_it_has_no_violation(name, design, family,
                                                                        start):
    p = _plan(name, design, family, start)
    sc = _flown(planner.load_scenario(name), p, start)
    assert p.certificate.passed
    dt = sc.simulation.dt
    end = playback_duration(p, dt)
    assert p.duration - dt < end <= p.duration
    log, = simulate(sc, lambda s: PlaybackPolicy(s, p), disturbance="adversarial",
                    duration=end + 0.5)
    assert log.t[-1] == pytest.approx(end + 0.5)
    k = int(np.searchsorted(log.t, end, side="right"))       # the samples of the plan
    assert log.t[k - 1] == pytest.approx(end) and log.t[k - 1] <= p.duration
    # the reference does not jump at the plan's end: one step of the plan's own speed
    step = np.linalg.norm(np.diff(log.xbar[k - 3:k + 3, list(sc.system.position)], axis=0),
                          axis=1)
    assert step.max() <= 6.0 * dt + 1e-9
    assert log.V[k - 1:].max() <= max(log.V[k - 1] * 1.5, log.V[k - 1] + 1e-3)
    assert figures(log, sc).violations == 0
    assert log.V[k:].max() < sc.bounds.V_M


def test_playback_duration_is_the_last_sample_at_or_before_the_end():
    class P:
        duration = 43.6467

    assert playback_duration(P, 1e-3) == pytest.approx(43.646)
    P.duration = 2.0
    assert playback_duration(P, 1e-3) == 2.0
    P.duration = 0.0995
    assert playback_duration(P, 1e-3) == pytest.approx(0.099)
