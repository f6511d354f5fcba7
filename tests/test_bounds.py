"""Bounds: closed forms of the paper and the Appendix, the tight bound, and their ordering."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.bounds import BoundModel

DBAR = 0.06 * math.sqrt(3)


def sim_model(method="paper"):
    return BoundModel(3.0, 3.0, 0.5, DBAR, 0.2025, 1e-4, method)


def test_paper_max_dwell_reproduces_paper_value():
    # V at the exit equal to V_T gives the paper's 2.16 s (eq. 22)
    b = sim_model()
    assert float(b.max_dwell(0.0, math.sqrt(2e-4))) == pytest.approx(2.147, abs=1e-3)


def test_paper_dwell_closed_forms_match_their_own_inequalities():
    b = sim_model()
    V0 = 0.01
    E = (0.0, math.sqrt(2 * V0))
    tu = float(b.max_dwell(*E))
    # eq. (22) is the time where the growth bound of eq. (20) equals V_M
    grown = V0 * math.exp(b.lam_u * tu) + b.beta * (math.exp(b.lam_u * tu) - 1)
    assert grown == pytest.approx(b.V_M, rel=1e-12)
    ta = float(b.min_dwell(*E))
    assert V0 * math.exp(-b.lam_s * ta) == pytest.approx(b.V_T, rel=1e-12)
    assert float(b.min_dwell(0.0, 1e-3)) == 0.0  # already below V_T


def test_appendix_bound_is_the_positive_root():
    b = BoundModel(0.4, 0.6, 0.0, 0.035, 0.2025, 0.0049, "single-integrator")
    e2, V0 = 0.05, 0.004
    e1 = math.sqrt(2 * V0 - e2 ** 2)
    T = float(b.max_dwell(e1, e2))
    assert 0.5 * b.dbar ** 2 * T ** 2 + b.dbar * e2 * T + V0 == pytest.approx(b.V_M)
    # the experiment's values: at most 18.2 s (docs/DESIGN.md, section 6)
    assert float(b.max_dwell(0.0, 0.0)) == pytest.approx(math.sqrt(2 * 0.2025) / 0.035)


def test_tight_growth_is_attained_with_aligned_disturbance():
    # f(x) = 0.5 x, d = dbar e2/||e2||: ||e2|| obeys ||e2||' = 0.5 ||e2|| + dbar exactly
    b = sim_model("tight")
    e, h = 0.01, 1e-5
    for _ in range(round(1.0 / h)):   # RK4 of the scalar ODE
        k1 = 0.5 * e + DBAR
        k2 = 0.5 * (e + h / 2 * k1) + DBAR
        k3 = 0.5 * (e + h / 2 * k2) + DBAR
        k4 = 0.5 * (e + h * k3) + DBAR
        e += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert float(b.tight_e2_out(0.01, 1.0)) == pytest.approx(e, rel=1e-9)


def test_tight_max_dwell_by_bisection_matches_closed_form():
    # with E1 = 0 the tight max dwell has a closed form
    b = sim_model("tight")
    E2 = 0.01
    target = math.sqrt(2 * b.V_M)
    closed = math.log((target + DBAR / 0.5) / (E2 + DBAR / 0.5)) / 0.5
    assert float(b.max_dwell(0.0, E2)) == pytest.approx(closed, rel=1e-10)


def test_high_gain_inside_bound_solves_its_ode():
    b = BoundModel(0.4, 0.6, 0.0, 0.035, 0.2025, 0.0049, "tight", "high-gain", 0.1)
    lam = 0.6 + 0.035 ** 2 / 0.1
    s = 2.0
    E = float(b.tight_e2_in(0.3, s))
    h = 1e-6
    dE = (float(b.tight_e2_in(0.3, s + h)) - float(b.tight_e2_in(0.3, s - h))) / (2 * h)
    assert dE == pytest.approx(-lam * E + 0.035, rel=1e-6)


pos = st.floats(1e-4, 0.5)


@settings(max_examples=200, deadline=None)
@given(k1=st.floats(0.2, 5), dk=st.floats(0.05, 5), c=st.floats(0.0, 2), dbar=st.floats(1e-3, 0.5),
       e1=st.floats(0, 0.3), e2=st.floats(0, 0.3), s=st.floats(0, 5))
def test_tight_never_looser_than_paper(k1, dk, c, dbar, e1, e2, s):
    paper = BoundModel(k1, c + dk, c, dbar, 0.2025, 1e-4, "paper")
    tight = paper.with_method("tight")
    Vp = paper.V(*paper.grow(e1, e2, s))
    Vt = tight.V(*tight.grow(e1, e2, s))
    assert Vt <= Vp * (1 + 1e-9) + 1e-15
    Vp_in = paper.V(*paper.decay(e1, e2, s))
    Vt_in = tight.V(*tight.decay(e1, e2, s))
    assert Vt_in <= Vp_in * (1 + 1e-9) + 1e-15
    assert float(tight.max_dwell(e1, e2)) >= float(paper.max_dwell(e1, e2)) * (1 - 1e-9)
    assert float(tight.min_dwell(e1, e2)) <= float(paper.min_dwell(e1, e2)) * (1 + 1e-9) + 1e-12


@settings(max_examples=100, deadline=None)
@given(dbar=st.floats(1e-3, 0.5), e1=st.floats(0, 0.3), e2=st.floats(0, 0.3))
def test_tight_never_looser_than_appendix(dbar, e1, e2):
    app = BoundModel(0.4, 0.6, 0.0, dbar, 0.2025, 0.0049, "single-integrator")
    tight = app.with_method("tight")
    assert float(tight.max_dwell(e1, e2)) >= float(app.max_dwell(e1, e2)) * (1 - 1e-9)


def test_vectorised_dwell_times():
    b = sim_model("tight")
    E2 = np.array([0.001, 0.01, 0.1])
    out = b.max_dwell(np.zeros(3), E2)
    assert out.shape == (3,) and np.all(np.diff(out) < 0)
