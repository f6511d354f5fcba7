"""The benchmarks' baselines solve the same problems (agreement only, never time)."""

from benchmarks import suite


def test_slsqp_baseline_finds_the_nlp_optimum():
    """SciPy SLSQP on the excursion program written in numpy: the same optimum as IPOPT."""
    res = suite.replan_slsqp(solves=2, cold=1)
    assert res["slsqp_failures"] == 0 and res["nlp_failures"] == 0
    assert res["share_diff_max"] < 1e-6 and res["var_rel_diff_max"] < 1e-5


def test_solve_ivp_baseline_follows_the_same_closed_loop():
    res = suite.ivp_baseline(duration=0.5)
    assert res["max_state_diff"] < 1e-9
