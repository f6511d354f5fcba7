"""The user's own drift: the expression parser against Python, the CasADi callable, the
constants c and mu against closed forms, the closed loop against the exact linear one."""

import math
import random

import casadi as ca
import numpy as np
import pytest

from planner import SmootherstepPolicy
from planner.drift import Drift, DriftError, function_name, import_function, parse_expression
from planner.scenario import BUILTIN_SCENARIOS, ScenarioError, System
from sim.closed_loop import simulate
from sim.metrics import TIMED

SIM = BUILTIN_SCENARIOS["paper-simulation"]()
HALF = ("0.5 * x1", "0.5 * x2", "0.5 * x3")


def random_expression(rng: random.Random, depth: int) -> str:
    """A random expression of the allowed grammar (numbers, x1 .. x3, t, pi, the calls)."""
    if depth == 0 or rng.random() < 0.2:
        return rng.choice(["x1", "x2", "x3", "t", "pi", f"{rng.uniform(0.1, 3):.3f}",
                           str(rng.randint(1, 5))])
    k = rng.random()
    a = random_expression(rng, depth - 1)
    if k < 0.45:
        b = random_expression(rng, depth - 1)
        op = rng.choice(["+", "-", "*", "/"])
        return f"({a} {op} {b})"
    if k < 0.55:
        return f"({a}) ** {rng.choice(['2', '3', '0.5', '-1'])}"
    if k < 0.65:
        return f"-({a})"
    name = rng.choice(["sin", "cos", "tan", "exp", "log", "sqrt", "tanh", "abs", "min",
                       "max"])
    if name in ("min", "max"):
        return f"{name}({a}, {random_expression(rng, depth - 1)})"
    if name == "exp":
        return f"exp(tanh({a}))"          # bounded, so no overflow
    return f"{name}({a})"


def python_value(text: str, x, t: float) -> float:
    """Python's own evaluation (the independent reference; math functions, builtins)."""
    env = {"sin": math.sin, "cos": math.cos, "tan": math.tan, "exp": math.exp,
           "log": math.log, "sqrt": math.sqrt, "tanh": math.tanh, "abs": abs, "min": min,
           "max": max, "pi": math.pi, "t": t, "x1": x[0], "x2": x[1], "x3": x[2]}
    return eval(text, {"__builtins__": {}}, env)  # noqa: S307 - the test's reference only


def test_parser_agrees_with_python_on_random_expressions():
    rng = random.Random(2023)
    x, t = ca.SX.sym("x", 3), ca.SX.sym("t")
    compared = 0
    for _ in range(400):
        text = random_expression(rng, 4)
        f = ca.Function("f", [x, t], [parse_expression(text, 3, "f", x, t)])
        for _ in range(3):
            pt = [rng.uniform(0.1, 2.0) for _ in range(3)]
            tt = rng.uniform(0.0, 5.0)
            try:
                want = python_value(text, pt, tt)
            except (ValueError, ZeroDivisionError, OverflowError, TypeError):
                continue   # outside the domain in Python (CasADi gives nan or inf there)
            if isinstance(want, complex) or not math.isfinite(want) or abs(want) > 1e12:
                continue
            got = float(f(pt, tt))
            assert got == pytest.approx(want, rel=1e-9, abs=1e-9), text
            compared += 1
    assert compared >= 800      # most draws are in the domain


@pytest.mark.parametrize("text, token", [
    ("x4", "unknown name 'x4'"), ("x0 + 1", "unknown name 'x0'"),
    ("open('f')", "call 'open' is not allowed"), ("sin(x1, x2)", "sin takes 1 argument"),
    ("x1 if x2 else 0", "'x1 if x2 else 0' is not allowed"), ("[x1]", "is not allowed"),
    ("x1 % 2", "operator '%' is not allowed"), ("True", "'True' is not allowed"),
    ("lambda: 0", "is not allowed"), ("x1 +", "syntax error"), ("", "is empty"),
    ("max(x1)", "max takes 2 arguments"), ("sin(x=1)", "keyword arguments"),
    ("x1 < x2", "is not allowed"), ("(1).__class__", "is not allowed"),
    ("1e999 * x1", "'1e999' is not a finite number"), ("-" * 5000 + "x1", "nested too deeply"),
    ("x1 + " * 2500 + "1", "at most 10000"),
])
def test_bad_expressions_are_one_line_naming_the_field_and_token(text, token):
    x, t = ca.SX.sym("x", 3), ca.SX.sym("t")
    with pytest.raises(DriftError) as err:
        parse_expression(text, 3, "system.f[1]", x, t)
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith("system.f[1] = ") and token in msg, msg


def test_expression_scenario_errors_are_scenario_errors():
    with pytest.raises(ScenarioError, match=r"system.f\[0\] .* unknown name 'q'"):
        SIM.replace(system__drift="expression", system__f=("q", "0", "0"))
    with pytest.raises(ScenarioError, match="has 2 expressions"):
        SIM.replace(system__drift="expression", system__f=("x1", "x2"))


def test_parameters_are_names_of_the_expressions():
    sc = SIM.replace(system__drift="expression", system__f=("-w * x2", "w * x1", "0"),
                     system__parameters={"w": 0.25})
    assert sc.constants.sampled_c == pytest.approx(0.25, abs=1e-12)
    with pytest.raises(ScenarioError, match="system.parameters.t"):
        SIM.replace(system__parameters={"t": 1.0})


def test_expression_closed_loop_matches_the_exact_linear_one():
    """``0.5 x`` as expressions (RK4 with held inputs) against the exact ZOH of ``A x``."""
    expr = SIM.replace(system__drift="expression", system__f=HALF, system__lipschitz=0.5,
                       system__mu=0.5)
    a = simulate(SIM, SmootherstepPolicy, seeds=[0, 1], duration=5.0)
    b = simulate(expr, SmootherstepPolicy, seeds=[0, 1], duration=5.0)
    for la, lb in zip(a, b):
        assert np.max(np.abs(la.x - lb.x)) < 1e-9
        assert la.crossings == lb.crossings


def test_expression_run_is_the_same_alone_and_in_a_batch():
    sc = SIM.replace(system__drift="expression", system__f=("0.5 * x1 - 0.2 * sin(x2)",
                                                           "0.5 * x2 + 0.1 * cos(t)", "0"))
    alone = simulate(sc, SmootherstepPolicy, seeds=[4], duration=3.0)[0]
    batch = simulate(sc, SmootherstepPolicy, seeds=[1, 4, 7], duration=3.0)[1]
    assert np.array_equal(alone.x, batch.x)


# -- a drift from Python ----------------------------------------------------------------------

def rotation(x, t):
    """A module-level drift of CasADi operations (importable by name)."""
    return ca.vertcat(-0.4 * x[1], 0.4 * x[0], 0.0 * x[2])


def test_callable_drift_importable_is_stored_by_name():
    sy = System(drift=rotation)
    assert sy.drift == "python" and sy.function.endswith("test_drift:rotation")
    assert import_function(sy.function) is rotation
    sc = SIM.replace(system=sy)
    assert sc.constants.sampled_c == pytest.approx(0.4, abs=1e-12)
    assert sc.constants.sampled_mu == pytest.approx(0.0, abs=1e-12)


def test_callable_drift_not_importable_runs_here_and_refuses_toml():
    from planner.scenario import scenario_to_toml

    fn = lambda x, t: ca.vertcat(-0.4 * x[1], 0.4 * x[0], 0.0)  # noqa: E731
    assert function_name(fn) is None
    sc = SIM.replace(system=System(drift=fn))
    log = simulate(sc, SmootherstepPolicy, seeds=[0], duration=1.0)[0]
    assert np.isfinite(log.x).all()
    with pytest.raises(ScenarioError, match="cannot be written as TOML nor sent to a worker"):
        scenario_to_toml(sc)


def test_callable_drift_errors():
    with pytest.raises(ScenarioError, match="returned 2 components"):
        System(drift=lambda x, t: ca.vertcat(x[0], x[1]))
    with pytest.raises(ScenarioError, match="failed on CasADi symbols"):
        System(drift=lambda x, t: x.no_such_operation())


# -- the constants --------------------------------------------------------------------------

def test_linear_constants_are_the_closed_forms():
    A = ((0.2, 1.0, 0.0), (-0.3, 0.1, 0.0), (0.0, 0.0, -0.5))
    sc = SIM.replace(system__A=A, gains__k2=3.0)
    M = np.array(A)
    assert sc.lipschitz == pytest.approx(np.linalg.norm(M, 2), rel=1e-14)
    assert sc.one_sided == pytest.approx(np.linalg.eigvalsh((M + M.T) / 2)[-1], rel=1e-14)
    assert sc.constants.c_source == "exact"
    # the same matrix as expressions: sampled exactly, then the safety factor
    f = tuple(" + ".join(f"({a}) * x{j + 1}" for j, a in enumerate(row)) for row in A)
    ex = SIM.replace(system__drift="expression", system__f=f)
    assert ex.constants.sampled_c == pytest.approx(sc.lipschitz, rel=1e-12)
    assert ex.constants.sampled_mu == pytest.approx(sc.one_sided, rel=1e-12)
    assert ex.constants.c_source == "estimated"
    assert ex.lipschitz == pytest.approx(1.1 * sc.lipschitz, rel=1e-12)


def test_rotation_constants():
    w = 0.7
    d = Drift.from_expressions((f"-{w} * (x2 - 1)", f"{w} * (x1 + 2)", "0"), 3)
    pts = np.random.default_rng(1).normal(size=(3, 50))
    c, mu, _ = d.constants(pts, np.zeros(50))
    assert c == pytest.approx(w, rel=1e-14) and mu == pytest.approx(0.0, abs=1e-15)


def double_gyre(A=0.2, eps=0.25, omega=2 * math.pi / 10, L=4.0):
    from planner.scenario import double_gyre_drift

    return Drift.from_expressions(double_gyre_drift(), 3,
                                  {"amp": A, "eps": eps, "omega": omega, "L": L})


def test_double_gyre_constants_at_known_points():
    A, L = 0.2, 4.0
    d = double_gyre(A=A, L=L)
    k = math.pi ** 2 * A / L
    # t = 0: the gyre centre (L/2, L/2) is a rotation (c = k, mu = 0); the corner (L, 0)
    # a saddle (c = mu = k)
    c, mu, _ = d.constants(np.array([[L / 2], [L / 2], [0.0]]), np.zeros(1))
    assert c == pytest.approx(k, rel=1e-12) and mu == pytest.approx(0.0, abs=1e-12)
    c, mu, _ = d.constants(np.array([[L], [0.0], [0.0]]), np.zeros(1))
    assert c == pytest.approx(k, rel=1e-12) and mu == pytest.approx(k, rel=1e-12)
    # incompressible: the Jacobian's trace is zero everywhere
    pts = np.random.default_rng(2).uniform(0, 2 * L, size=(3, 200))
    J = d.jacobians(pts, np.linspace(0, 20, 200))
    assert np.max(np.abs(J[:, 0, 0] + J[:, 1, 1])) < 1e-12


def test_declared_constants_are_checked_and_kept():
    f = ("-0.4 * x2", "0.4 * x1", "0")
    sc = SIM.replace(system__drift="expression", system__f=f, system__lipschitz=0.4,
                     system__mu=0.0)
    assert (sc.lipschitz, sc.one_sided) == (0.4, 0.0)
    assert (sc.constants.c_source, sc.constants.mu_source) == ("declared", "declared")
    with pytest.raises(ScenarioError, match=r"system.lipschitz = 0.39: .* 2-norm 0.4 at x = "):
        SIM.replace(system__drift="expression", system__f=f, system__lipschitz=0.39)
    with pytest.raises(ScenarioError, match=r"system.mu = -0.1: .* logarithmic norm"):
        SIM.replace(system__drift="expression", system__f=f, system__mu=-0.1)
    with pytest.raises(ScenarioError, match="system.lipschitz = 0.4: .* 2-norm 0.5"):
        SIM.replace(system__lipschitz=0.4)            # the linear drift's closed form


# -- everything follows: the TOML, the sweep, the jobs --------------------------------------

def test_show_scenario_round_trips_an_expression_drift(tmp_path, capsys):
    from dwellplan.cli import main
    from planner.scenario import load_scenario

    assert main(["double-gyre", "--show-scenario"]) == 0
    f = tmp_path / "dg.toml"
    f.write_text(capsys.readouterr().out)
    back = load_scenario(str(f))
    assert back == load_scenario("double-gyre")
    assert back.constants == load_scenario("double-gyre").constants


def test_a_sweep_varies_a_drift_parameter(tmp_path, capsys):
    import csv

    from dwellplan.cli import main

    f = tmp_path / "omega.toml"
    f.write_text('scenario = "rotating-current"\ndesigns = ["smootherstep"]\nseeds = [0]\n'
                 'duration = 2.0\n[grid]\n"system.parameters.omega" = [0.2, 0.4]\n')
    assert main(["--sweep", str(f), "--out", str(tmp_path), "--no-figures"]) == 0
    head, *rows = list(csv.reader((tmp_path / "omega.csv").read_text().splitlines()))
    assert head[1] == "system.parameters.omega" and [r[1] for r in rows] == ["0.2", "0.4"]
    assert all(r[3] == "0" for r in rows)       # no failures
    f.write_text('scenario = "rotating-current"\n[grid]\n"system.parameters.omga" = [0.2]\n')
    assert main(["--sweep", str(f), "--out", str(tmp_path)]) == 2
    assert "unknown drift parameter 'omga'; did you mean 'omega'?" in capsys.readouterr().err
    # the declared c = 0.4 is checked at each grid point
    f.write_text('scenario = "rotating-current"\n[grid]\n"system.parameters.omega" = [0.6]\n')
    assert main(["--sweep", str(f), "--out", str(tmp_path)]) == 2
    assert "system.lipschitz = 0.4: the drift's Jacobian has 2-norm 0.6" in \
        capsys.readouterr().err


def test_a_job_carries_an_expression_drift_as_text():
    from sim.jobs import Design, Job, run_job
    from sim.montecarlo import montecarlo

    job = Job.of("rotating-current", Design("smootherstep"), [3], duration=3.0)
    assert "drift = \"expression\"" in job.scenario_toml
    assert job.problem.scenario == BUILTIN_SCENARIOS["rotating-current"]()
    here = montecarlo("rotating-current", Design("smootherstep"), [3], duration=3.0,
                      progress=False).figures[0]
    there = run_job(job).figures[0].as_dict()
    here = here.as_dict()
    for k in TIMED:
        there.pop(k), here.pop(k)
    assert there == here        # bit-identical but the wall-clock solve time


def test_a_job_refuses_a_drift_it_cannot_carry():
    from sim.jobs import Design, Job

    sc = SIM.replace(system=System(drift=lambda x, t: 0.5 * x))
    with pytest.raises(ScenarioError, match="cannot be written as TOML nor sent to a worker"):
        Job.of(sc, Design("smootherstep"), [0])
    # an importable function travels by its name
    job = Job.of(SIM.replace(system=System(drift=rotation)), Design("smootherstep"), [0])
    assert "drift = \"python\"" in job.scenario_toml and "test_drift:rotation" in \
        job.scenario_toml


def test_the_docs_example_is_a_valid_scenario():
    import re
    import tomllib
    from pathlib import Path

    from planner.scenario import scenario_from_dict

    text = (Path(__file__).resolve().parents[1] / "docs" / "own_dynamics.md").read_text()
    block = re.findall(r"```toml\n(.*?)```", text, flags=re.S)[0]
    sc = scenario_from_dict(tomllib.loads(block))
    assert sc.bounds.growth == "one-sided" and (sc.lipschitz, sc.one_sided) == (0.4, 0.0)


def test_the_plan_file_labels_estimated_constants():
    from planner.plan import plan

    d = plan("double-gyre", "smootherstep").to_dict()["drift_constants"]
    assert (d["c_source"], d["mu_source"], d["growth"]) == ("estimated", "estimated",
                                                            "one-sided")
    assert d["c"] == pytest.approx(1.1 * d["sampled_c"], rel=1e-12)


def test_the_papers_bound_keeps_c_under_the_one_sided_law():
    from planner.problem import as_problem

    pb = as_problem("rotating-current")
    paper = pb.bound_model("paper")
    assert (paper.lam_u, paper.growth) == (2 * 0.4 + 1, "one-sided")
    E = pb.exit_state()
    V0 = paper.V(*E)
    beta = paper.dbar ** 2 / (2 * paper.lam_u)
    assert float(paper.max_dwell(*E)) == pytest.approx(
        math.log((pb.V_M + beta) / (V0 + beta)) / paper.lam_u, rel=1e-14)


def test_the_batched_step_without_a_compiler_is_casadis_own(monkeypatch):
    from planner import ccode
    from planner.drift import BatchDrift

    d = Drift.from_expressions(("0.3 * sin(x2) - x1 * t", "exp(-x1 ** 2)", "0.1 * x3"), 3)
    c = BatchDrift(d, 4)

    def no_compiler(*a, **k):
        raise ccode.CompilerError("no C compiler found")

    monkeypatch.setattr(ccode, "build", no_compiler)
    v = BatchDrift(d, 4)
    assert c.compiled and not v.compiled
    rng = np.random.default_rng(0)
    args = [rng.normal(size=(3, 4)) for _ in range(4)]
    out = []
    for b in (c, v):
        xh, e2 = args[0].copy(), args[1].copy()
        b.step(xh, e2, args[2], args[3], 0.3, 1e-3)
        out.append((xh, e2, b.f(args[0], 0.3, np.empty((3, 4)))))
    for a, b in zip(*out):
        assert np.allclose(a, b, rtol=1e-14, atol=1e-15)


@pytest.mark.slow
def test_the_docs_python_example_runs():
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "own_dynamics.md").read_text()
    code = re.findall(r"```python\n(.*?)```", text, flags=re.S)[0]
    scope = {"__name__": "docs_example"}
    exec(compile(code, "docs/own_dynamics.md", "exec"), scope)  # noqa: S102 - our own docs
    assert scope["p"].certificate.passed and scope["sc"].constants.c_source == "estimated"
