"""Infeasibility that tells the user what to change (issue 29 item 7): the binding condition,
its numbers, and the change that would make the bound stop proving it; checked against an
independent computation of the same closed forms."""

import math

import pytest
from scipy.optimize import brentq

from planner.nlp.diagnose import ACCEL_PEAK, SPEED_PEAK, _crossing_limit, diagnose
from planner.problem import as_problem


@pytest.fixture
def pb():
    return as_problem("paper-simulation")


def _need(pb, T):
    """The inward speed condition 6 asks at the reach's edge, T s after the bounds began to
    grow from E2 = 0 (the least they can be), written out: (c + k2) E2(T) + dbar (1 + sqrt 2)
    with E2(T) = dbar (exp(c T) - 1) / c."""
    tb = pb.tight
    e2 = tb.dbar * math.expm1(tb.c * T) / tb.c
    return (tb.c + tb.k2) * e2 + tb.dbar * (1 + math.sqrt(2))


def test_condition_6_against_the_speed_limit_names_the_margin_and_the_limit(pb):
    """Checked after the time budget (which binds first on paper-simulation): called alone."""
    E1, E2 = pb.exit_state()

    def diagnosis(vmax):
        return _crossing_limit(pb, E1, E2, pb.path_clearance, vmax, 8.0,
                               (SPEED_PEAK, ACCEL_PEAK), 2.67)

    message = diagnosis(1.0)
    assert message.startswith("condition 6 against the speed limit")
    gap = pb.path_clearance
    T_lb = SPEED_PEAK * gap / 1.0                      # the exit reaches the route no sooner
    T_allow = brentq(lambda T: _need(pb, T) - 1.0, 0.0, T_lb)
    v_star = brentq(lambda v: _need(pb, SPEED_PEAK * gap / v) - v, 1.0, 100.0)
    near = T_allow * 1.0 / SPEED_PEAK
    for text in (f"outside at least {T_lb:.3g} s", f"pushed out at {_need(pb, T_lb):.3g} m/s",
                 f"within {T_allow:.3g} s of leaving", f"short by {T_lb - T_allow:.3g} s",
                 f"at least {v_star:.3g} m/s", f"within {near:.3g} m of F"):
        assert text in message, text
    # the change it names is where the bound stops proving it
    assert diagnosis(v_star * 1.001) is None and diagnosis(v_star * 0.999) is not None


def test_no_proof_claimed_where_certified_plans_exist(pb):
    """paper-simulation has certified NLP plans at 5.54 m/s and 39.3 m/s^2 (tests/test_nlp.py):
    the diagnosis there proves nothing, and says how much time is to spare."""
    dg = diagnose(pb, pb.tight, *pb.exit_state(), "S", vmax=5.54, amax=39.3)
    assert not dg.definite and "no bound here proves it infeasible" in dg.message
    # a stable phase may last past V_T: the bound from where it settles (sliding mode: 0)
    best = pb.tight.decay(*pb.exit_state(), 60.0)
    assert float(best[1]) < 1e-30
    Tmax = float(pb.tight.max_dwell(*best))
    assert Tmax > float(pb.tight.max_dwell(*pb.exit_state()))
    reach = float(pb.tight.reach(*pb.tight.grow(*best, Tmax)))
    need = sum(max(SPEED_PEAK * D / 5.54, math.sqrt(ACCEL_PEAK * D / 39.3))
               for D in (pb.path_clearance, pb.path_clearance + reach))
    assert f"max dwell {Tmax:.3g} s, transitions need at least {need:.3g} s" in dg.message
    assert f"{Tmax - need:.3g} s to spare" in dg.message


def test_the_time_budget_names_the_binding_limit_the_margin_and_the_limit_that_would_do(pb):
    """At 1.3 m/s the transitions (a smootherstep's peak speed 1.875 times its mean) need
    1.875 (2 gap + reach) / v seconds against the max dwell: the speed limit binds."""
    E1, E2 = 0.0, 0.01
    Tmax = float(pb.tight.max_dwell(E1, E2))
    reach = float(pb.tight.reach(*pb.tight.grow(E1, E2, Tmax)))
    gap = pb.path_clearance
    need = SPEED_PEAK * (2 * gap + reach) / 1.3
    v_star = SPEED_PEAK * (2 * gap + reach) / Tmax
    dg = diagnose(pb, pb.tight, E1, E2, "X", vmax=1.3, amax=37.0)
    assert dg.definite
    assert (f"needs {need:.3g} s to reach the path and return (speed limit 1.3 m/s, accel "
            f"limit 37 m/s^2) but the max dwell is {Tmax:.3g} s: the speed limit binds, short "
            f"by {need - Tmax:.3g} s; raise the speed limit to at least {v_star:.3g} m/s"
            ) in dg.message
    assert not diagnose(pb, pb.tight, E1, E2, "X", vmax=v_star * 1.001, amax=37.0).definite


def test_where_neither_limit_alone_would_do_both_are_named(pb):
    """1.3 m/s and 1 m/s^2 (tests/malformed/infeasible_limits.toml): each transition's time
    is the larger of a speed term (1 / v) and an accel term (1 / sqrt(a)); both limits scaled
    by f and f^2 with f = need / T_max shorten every term by f. T_max from where the bound
    settles in a stable phase that lasts past V_T (sliding mode: e2 -> 0)."""
    E1, E2 = pb.exit_state()
    dg = diagnose(pb, pb.tight, E1, E2, "S", vmax=1.3, amax=1.0)
    Tmax = float(pb.tight.max_dwell(0.0, 0.0))
    reach = float(pb.tight.reach(*pb.tight.grow(0.0, 0.0, Tmax)))
    need = sum(max(SPEED_PEAK * D / 1.3, math.sqrt(ACCEL_PEAK * D / 1.0))
               for D in (pb.path_clearance, pb.path_clearance + reach))
    f = need / Tmax
    assert dg.definite and "the accel limit binds" in dg.message
    assert (f"raise both, the speed limit to at least {1.3 * f:.3g} m/s and the accel limit to "
            f"at least {f * f:.3g} m/s^2, or V_M") in dg.message
    assert not diagnose(pb, pb.tight, E1, E2, "S", vmax=1.3 * f * 1.001,
                        amax=f * f * 1.002).definite
