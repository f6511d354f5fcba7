"""A moving region: the certificates of every plan the NLP flew online."""

from __future__ import annotations

import math


from planner.plan import online_policy
from planner.problem import as_problem

from ..report import like_for_like_limits


__all__ = [
    "online_certificates",
]


def online_certificates(problem, seeds, disturbance: str | None = None,
                        duration: float | None = None) -> dict:
    """The certificates of every plan the NLP design flew online, over closed-loop runs at the
    like-for-like limits (:func:`dwellplan.report.like_for_like_limits`): how many plans, how
    many certified, the fallbacks, and the least margin of each kind over all of them.

    Examples
    --------
    >>> row = online_certificates("carrier", [0], duration=6.0)
    >>> row["plans"] > 0, row["certified"] == row["plans"], row["fallbacks"]
    (True, True, 0)
    """
    from sim import simulate

    pb = as_problem(problem)
    lim = like_for_like_limits(pb, disturbance, duration)
    logs = simulate(pb, online_policy("nlp", vmax=lim.speed, amax=lim.accel),
                    seeds=list(seeds), disturbance=disturbance, duration=duration)
    certs = [c for lg in logs for c in lg.policy.certificates]
    low = lambda name: min((getattr(c.margins, name) for c in certs), default=math.nan)  # noqa
    return {"scenario": pb.name, "runs": len(logs), "plans": len(certs),
            "certified": sum(c.passed for c in certs),
            "fallbacks": sum(len(lg.policy.fallbacks) for lg in logs),
            "V_M margin / V_M": low("V_M") / pb.V_M, "inside margin (m)": low("inside"),
            "cushion margin (m)": low("cushion"), "outside margin (m)": low("outside"),
            "crossing margin (m/s)": low("crossing")}
