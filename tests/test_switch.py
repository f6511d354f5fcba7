"""The faster switch gives the same answers: certificates, root finders, the fast path, C."""

import math

import numpy as np
import pytest

from planner import ccode
from planner.certificate import Cause, Condition, certify, phase_intervals
from planner.nlp import ExcursionProgram, NlpOptions, NlpPolicy
from planner.problem import as_problem
from planner.reference import Reference, Segment
from planner.smootherstep import excursion_segments

VMAX, AMAX = 5.54, 37.6


@pytest.fixture(scope="module")
def flown():
    """A policy's flown phases over ten switches, each measured inside the bounds the last
    certificate left (as the closed loop measures them)."""
    pol = NlpPolicy("paper-simulation", vmax=VMAX, amax=AMAX)
    pb = pol.problem
    t = pol.begin(0.0, *pb.initial_errors(pol.start_point(0.0)))
    for _ in range(10):
        c = pol.certificates[-1]
        t = pol.switch(t, 0.8 * float(c.E1[-1]), 0.8 * float(c.E2[-1]))
    return pol


def _same(a, b):
    """Same verdict, failures and margins (to rounding: the two samplings of the reference)."""
    assert a.passed == b.passed
    assert [(f.condition, f.cause) for f in a.failures] == \
        [(f.condition, f.cause) for f in b.failures]
    for name, x in vars(a.margins).items():
        y = getattr(b.margins, name)
        assert (x == y) if math.isinf(x) else abs(x - y) <= 1e-9 * max(1.0, abs(x)), name


def test_flown_phases_are_certified(flown):
    """Every flown phase passed its certificate, and it covered that phase to its end."""
    pol = flown
    assert len(pol.certificates) == len(pol.schedule) == 11
    for rec, cert in zip(pol.schedule, pol.certificates):
        assert cert.passed
        assert abs(cert.t[-1] - (rec.t0 + rec.duration)) < 1e-9


def test_radius_profile_certificate_equals_the_frame_one_on_many_phases(flown):
    """The certificate of a concentric reference sampled as a radius profile gives the same
    verdicts, failures and margins as sampled by the boundary frame, on every flown phase and
    from bounds that pass and fail (48 certificates)."""
    pol, pb = flown, flown.problem
    ref = pol.reference
    verdicts = set()
    for kind, a, b in phase_intervals(ref)[1:-1]:
        rec = next(r for r in pol.schedule if abs(r.t0 - a) < 1e-9)
        for scale in (1.0, 3.0, 10.0, 30.0):
            E1, E2 = rec.e1 * scale, rec.e2 * scale
            kw = dict(t0=a, t1=b, first_stable_relaxed=False,
                      limits=type(pb.limits)(VMAX, AMAX))
            polar = certify(ref, pb, E1, E2, **kw)
            frame = certify(Reference(ref.geometry, ref.segments, polar=False), pb, E1, E2, **kw)
            _same(polar, frame)
            verdicts.add(polar.passed)
    assert verdicts == {True, False}


def test_cushion_checked_when_the_check_stops_at_the_excursion_end(paper_sim):
    """An excursion that ends on the boundary fails condition 3 also when the certificate
    stops at its end (a phase follows it in the reference)."""
    geo = as_problem(paper_sim).geometry
    segs = excursion_segments(0.0, (0.4, 0.6, 0.4), 0.05, 0.0)   # back to depth 0: the edge
    end = segs[-1].t1
    segs.append(Segment(end, end + 1.0, 0.0, 0.05, "stable"))
    cert = certify(Reference(geo, segs), paper_sim, 1e-3, 0.01, t1=end,
                   first_stable_relaxed=False)
    assert cert.failed(condition=Condition.CUSHION, cause=Cause.CUSHION_SHORT)
    alone = certify(Reference(geo, segs[:-1]), paper_sim, 1e-3, 0.01, first_stable_relaxed=False)
    assert not alone.failed(condition=Condition.CUSHION)   # nothing follows: no cushion


def test_root_finders_on_one_element_equal_those_on_arrays():
    """The float path of one element gives the bits of the array path."""
    rng = np.random.default_rng(3)
    for method in ("tight", "paper", "single-integrator"):
        bm = as_problem("paper-simulation").bound_model(method)
        for _ in range(8):
            E1, E2, d = rng.uniform(0, 0.3), rng.uniform(0, 0.6), rng.uniform(0, 1)
            for name, args in (("max_dwell", (E1, E2)), ("min_dwell", (E1, E2)),
                               ("fit_time", (E1, E2, d)), ("hold_time", (E1, E2, d))):
                one = getattr(bm, name)(*args)
                many = getattr(bm, name)(*(np.array([a, a]) for a in args))
                assert np.shape(one) == () and np.array_equal(many, [one, one]), (name, args)


@pytest.mark.slow
def test_fast_path_changes_its_active_set_to_the_optimum(monkeypatch):
    """When Newton's point on the last active set violates a constraint left out (or an
    active one's multiplier has the wrong sign), the set changes and Newton ends at the
    optimum IPOPT finds from the same start (the quintic family's switches need it)."""
    import planner.nlp.program as program_module

    seen = []
    real = program_module.active_set_newton

    def record(program, x0, lam_x0, lam_g0, p, **kw):
        seen.append((program, x0, lam_x0, lam_g0, p, kw.get("g0")))
        return real(program, x0, lam_x0, lam_g0, p, **kw)

    monkeypatch.setattr(program_module, "active_set_newton", record)
    pol = NlpPolicy("paper-simulation", NlpOptions(transitions="quintic"), vmax=VMAX,
                    amax=AMAX)
    t = pol.begin(0.0, *pol.problem.initial_errors(pol.start_point(0.0)))
    for _ in range(12):
        c = pol.certificates[-1]
        t = pol.switch(t, 0.8 * float(c.E1[-1]), 0.8 * float(c.E2[-1]))
    changed = 0
    for prog, x0, lam_x0, lam_g0, p, g0 in seen:
        if real(prog, x0, lam_x0, lam_g0, p, g0=g0, rounds=1) is not None:
            continue
        out = real(prog, x0, lam_x0, lam_g0, p, g0=g0)
        if out is None:
            continue
        changed += 1
        ipopt = prog._warm_solver(x0=x0, lam_x0=lam_x0, lam_g0=lam_g0, p=p, lbx=prog.lbw,
                                  ubx=prog.ubw, lbg=prog.lbg, ubg=prog.ubg)
        x_ipopt = np.array(ipopt["x"]).ravel()
        assert abs(prog.share_of(out[0]) - prog.share_of(x_ipopt)) < 1e-8
    assert changed > 0


def test_no_compiler_fails_loudly(monkeypatch):
    """Without a C compiler the generated code cannot be built: an error says so."""
    monkeypatch.setattr(ccode, "compiler", lambda: None)
    with pytest.raises(ccode.CompilerError, match="no C compiler"):
        ExcursionProgram("paper-simulation", "XS", NlpOptions(codegen=True)).prepare_fast_path()


def test_export_writes_the_source_header_and_library(tmp_path):
    """What ``optimize --codegen DIR`` writes for each program, on a small function: the C
    and its header with CasADi's calling convention, and a library that computes it."""
    import ctypes

    import casadi as ca

    x = ca.SX.sym("x", 2)
    paths = ccode.export([ca.Function("norm2", [x], [ca.dot(x, x)])], tmp_path, "demo")
    assert [p.name for p in paths] == ["demo.c", "demo.h", "demo.so"]
    assert "int norm2(const casadi_real** arg, casadi_real** res" in paths[1].read_text()
    f = ccode.CFunction(ctypes.CDLL(str(paths[2])), ca.Function("norm2", [x], [ca.dot(x, x)]))
    assert f(np.array([3.0, 4.0]))[0].tolist() == [25.0]


@pytest.mark.slow
def test_generated_c_gives_the_same_optimum_on_200_states():
    """The warm solves by the generated C and by the Python path agree to 1e-9 on 200 exit
    states (needs the system C compiler: it fails, not skips, without one)."""
    assert ccode.compiler() is not None, "no C compiler: the codegen path cannot be tested"
    from benchmarks.suite import codegen_agreement

    res = codegen_agreement(solves=200)
    assert res["compared"] == 200
    assert res["max_rel_diff"] <= 1e-9 and res["share_diff_max"] <= 1e-9
    assert set(res["statuses"]) == {"Active_Set_Newton / Active_Set_Newton"}


@pytest.mark.slow
def test_offline_plan_from_the_repeated_short_plan_is_the_cold_optimum():
    """The long plan started from the 2-cycle optimum repeated is certified and reaches the
    optimum the paper-like start reaches."""
    from planner.nlp import plan_offline
    from planner.nlp.cache import program

    off = plan_offline("paper-simulation", cycles=4, vmax=VMAX, amax=AMAX)
    assert off.certificate.passed and off.attempts[0].name == "start"
    pb = as_problem("paper-simulation")
    prog = program(pb, "S" + "XS" * 4, NlpOptions())
    cold = prog.solve(off.hold, *(float(v) for v in pb.bound_model("tight").grow(
        *off.initial_errors, off.hold)), pb.design.cushion, vmax=VMAX, amax=AMAX)
    assert cold.success and abs(cold.share - off.solution.share) < 1e-6


@pytest.mark.slow
def test_exported_program_names_its_variables_constraints_and_parameters(tmp_path):
    """export_c writes the C, header and library with a layout file that matches the program
    (the names and bounds a Newton loop on another target needs)."""
    import json

    from planner.nlp.cache import program
    from planner.nlp.program import PARAMETERS

    prog = program(as_problem("paper-simulation"), "XS", NlpOptions())
    paths = prog.export_c(tmp_path)
    assert [p.suffix for p in paths] == [".c", ".h", ".so", ".json"]
    meta = json.loads(paths[-1].read_text())
    assert meta["parameters"] == list(PARAMETERS) and meta["pattern"] == "XS"
    n, m = len(prog.lbw), len(prog.lbg)
    assert len(meta["variables"]) == len(meta["lbx"]) == len(meta["ubx"]) == n
    assert len(meta["constraints"]) == len(meta["lbg"]) == len(meta["ubg"]) == m
    eq = set(meta["equalities"])
    assert eq == {i for i in range(m) if prog.lbg[i] == prog.ubg[i]}
    assert {int(k) for k in meta["inequality_functions"]} == set(range(m)) - eq
