"""A user's own drift: the growth law's dwell times and the designs' rows per scenario."""

from __future__ import annotations



from planner.problem import as_problem



__all__ = [
    "growth_dwell", "own_dynamics_rows",
]


def growth_dwell(problem) -> dict:
    """The tight method's max dwell from the exit state (``Vbar = V_T``) under both growth
    laws, and the drift's constants.

    Examples
    --------
    >>> d = growth_dwell("rotating-current")
    >>> (d["c"], d["mu"]), round(d["one-sided / lipschitz"], 3)
    ((0.4, 0.0), 2.021)
    """
    pb = as_problem(problem)
    k = pb.scenario.constants
    E = pb.exit_state()
    one = float(pb.tight.with_growth("one-sided").max_dwell(*E))
    lip = float(pb.tight.with_growth("lipschitz").max_dwell(*E))
    return {"scenario": pb.name, "c": k.c, "c from": k.c_source, "mu": k.mu,
            "mu from": k.mu_source, "max dwell lipschitz s": lip, "max dwell one-sided s": one,
            "one-sided / lipschitz": one / lip,
            "max dwell paper s": float(pb.bound_model("paper").max_dwell(*E))}


def own_dynamics_rows(names, *, seeds=range(10), disturbances=("uniform", "adversarial"),
                      duration: float | None = None, options=None) -> list[dict]:
    """Both designs online on scenarios with a drift of their own, for each disturbance
    (:func:`dwellplan.report.compare`, the NLP's default family unless ``options``).

    Returns
    -------
    list of dict
        One row per scenario and disturbance: both designs' ``on-path share`` and
        ``violations``, their ratio ``nlp / paper``, the NLP's ``certified`` (every plan it
        flew passed the certificate and no switch fell back to the paper's design) and
        ``solve ms`` (median).

    Examples
    --------
    >>> row, = own_dynamics_rows(["rotating-current"], seeds=[0], disturbances=["uniform"],
    ...                          duration=5.0)
    >>> row["certified"], row["nlp violations"], row["nlp / paper"] > 1.5
    (True, 0, True)
    """
    from ..report import compare

    rows = []
    for name in names:
        for dist in disturbances:
            cmp = compare(name, seeds=list(seeds), duration=duration, disturbance=dist,
                          offline=False, options=options)
            fs, fn = cmp.figures["smootherstep"], cmp.figures["nlp"]
            pols = [log.policy for log in cmp.logs["nlp"]]
            certified = all(c.passed for p in pols for c in p.certificates) and not any(
                getattr(p, "fallbacks", ()) for p in pols)
            rows.append({"scenario": name, "disturbance": dist, "runs": len(cmp.seeds),
                         "paper on-path share": fs.on_path_share,
                         "nlp on-path share": fn.on_path_share,
                         "nlp / paper": fn.on_path_share / fs.on_path_share,
                         "paper violations": fs.violations, "nlp violations": fn.violations,
                         "certified": certified, "plans": sum(len(p.certificates) for p in pols),
                         "solve ms": fn.solve_ms_median})
    return rows
