"""The ``"optimal"`` family's IPOPT settings: its cold, warm and capped solvers, built once
per program (:class:`planner.nlp.plane.PlaneProgram`), and the measurements behind them; the
derivatives one program's solvers share (:func:`derivatives_of`, the blend families' too)."""

from __future__ import annotations

import casadi as ca

__all__ = ["ACCEPTABLE", "PLANE_MU_INIT", "STATIC_WARM_ITERATIONS", "WARM_ITERATIONS",
           "WARM_MU_MAX", "derivatives_of", "solvers"]

WARM_ITERATIONS = 150
"""IPOPT's iteration limit of a warm solve (from a solution and its multipliers) in a moving
region; the ladder's next rung follows."""

STATIC_WARM_ITERATIONS = 300
"""IPOPT's iteration limit of the warm solver (from a solution and its multipliers) in a static
region; the ladder's next rung follows. Over 30 s missions the warm solves that succeeded took
52-209 iterations on mocap-rectangle (22 solves), 26-192 on convoy's and carrier's and 65-296 on
two-zones' but one of 835; two-zones' four that failed ran to the limit of 1000 (5-11 s of
CPU per switch)."""

PLANE_MU_INIT = 1e-6
"""IPOPT's initial barrier parameter of a cold solve here (IPOPT's default: 0.1; 1e-3 before
the rows were smooth: from 1e-6 the relaxed passes took 1.3 to 6 times fewer iterations)."""

ACCEPTABLE = {"ipopt.acceptable_tol": 1e-5, "ipopt.acceptable_iter": 10,
              "ipopt.acceptable_constr_viol_tol": 1e-8}
"""IPOPT's acceptable termination of a cold solve (its relaxed pass and the full program
from it): 10 iterations in a row within 1e-5 of a KKT point, the rows held to 1e-8. On
two-zones' 30 s mission (seed 0) five of its 24 relaxed passes ran to the iteration limit
(1000) with the objective settled to 8 digits by iteration 350: the dual infeasibility
stayed at 2e-6 to 8e-6 while a keeping-out row's direction ``n`` wandered along a flat
valley (steps of 0.2, no change in the objective). With it those 24 passes took 7,243
iterations against 10,066, two of them at the limit, to the same objectives. The certificate
judges the plan as before. IPOPT's own ``acceptable_constr_viol_tol`` (1e-2) would let the
rows go; the warm solver keeps IPOPT's defaults (acceptable termination changed none of its
solves there)."""

WARM_MU_MAX = 1e-3
"""The warm solves' adaptive barrier is capped here: uncapped, it rose to 10^0.8 from spliced
starts and two warm SXS solves hit the iteration limit that end in 53 and 41 capped."""


def derivatives_of(solver) -> dict:
    """The derivative functions IPOPT's ``solver`` made of its program (the objective's
    gradient, the rows' Jacobian, the Lagrangian's Hessian), as the options that hand them to
    another solver of the same program, which then does not differentiate it again; ``{}``
    where the solver has none of them (a quasi-Newton Hessian).

    Building mocap-rectangle's 6-cycle offline program's second solver took 2.28 s of CPU, and
    0.27 s with these (the solves are the same: the same functions).

    Examples
    --------
    >>> x = ca.SX.sym("x")
    >>> nlp = {"x": x, "f": (x - 1) ** 2, "g": x}
    >>> first = ca.nlpsol("a", "ipopt", nlp, {"ipopt.print_level": 0, "print_time": False})
    >>> sorted(derivatives_of(first))
    ['grad_f', 'hess_lag', 'jac_g']
    >>> again = ca.nlpsol("b", "ipopt", nlp, {"ipopt.print_level": 0, "print_time": False,
    ...                                       "ipopt.sb": "yes", **derivatives_of(first)})
    >>> round(float(again(x0=3.0, lbg=-10, ubg=10)["x"]), 6)
    1.0
    """
    try:
        return {"grad_f": solver.get_function("nlp_grad_f"),
                "jac_g": solver.get_function("nlp_jac_g"),
                "hess_lag": solver.get_function("nlp_hess_l")}
    except RuntimeError:
        return {}


def solvers(nlp: dict, solver_options: dict, moving: bool) -> tuple:
    """``(cold, warm, capped)``: IPOPT on ``nlp`` from a guess, from a solution with its
    multipliers, and (in a moving region, ``moving``) the warm one capped at
    :data:`WARM_ITERATIONS`, made on first use (a callable; ``None`` in a static region).
    ``solver_options`` (:attr:`NlpOptions.solver_options`) go over every setting here.

    Examples
    --------
    >>> x = ca.SX.sym("x")
    >>> cold, warm, capped = solvers({"x": x, "f": (x - 1) ** 2}, {}, False)
    >>> round(float(cold(x0=3.0)["x"]), 6), capped is None
    (1.0, True)
    """
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
            "ipopt.tol": 1e-8, "ipopt.max_iter": 1000, "ipopt.mu_strategy": "monotone"}
    opts.update(solver_options)
    # cold solves (from a guess) start with a small barrier parameter: from IPOPT's 0.1,
    # starts 1e-9 apart ended differently (Restoration_Failed, or another local optimum;
    # tests/test_knife_edges.py)
    cold = {"ipopt.mu_init": PLANE_MU_INIT}
    if moving:
        # in a moving region the monotone update took 895 iterations on a relaxed SXS
        # solve that the adaptive one capped at the same barrier took in tens (a 30 s
        # mission: 23.7 s of solving against 7.4 s)
        cold.update({"ipopt.mu_strategy": "adaptive", "ipopt.mu_max": WARM_MU_MAX})
    cold.update(ACCEPTABLE)
    cold.update(solver_options)
    cold_solver = ca.nlpsol("plane_program", "ipopt", nlp, {**opts, **cold})
    # warm solves start at the last optimum: the adaptive barrier update stays there
    warm = {"ipopt.warm_start_init_point": "yes", "ipopt.mu_strategy": "adaptive",
            "ipopt.mu_max": WARM_MU_MAX,
            **({} if moving else {"ipopt.max_iter": STATIC_WARM_ITERATIONS}),
            "ipopt.warm_start_bound_push": 1e-6, "ipopt.warm_start_mult_bound_push": 1e-6}
    warm.update(solver_options)
    derivatives = derivatives_of(cold_solver)       # differentiated once
    warm_solver = ca.nlpsol("plane_program_warm", "ipopt", nlp, {**opts, **derivatives, **warm})
    capped_solver = None
    if moving:     # a warm start that does not converge soon is not one: the ladder
        # goes on to its next rung (built on first use)
        capped = {**opts, **derivatives, **warm, "ipopt.max_iter": WARM_ITERATIONS,
                  **solver_options}
        capped_solver = lambda: ca.nlpsol("plane_program_capped", "ipopt", nlp, capped)  # noqa: E731
    return cold_solver, warm_solver, capped_solver
