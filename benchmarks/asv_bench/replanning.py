"""Warm and cold replanning at an exit, per NLP family (``replan_nlp``, ``replan_optimal``)."""

from . import need

FAMILIES = ["smootherstep", "quintic", "free"]
SIZES = {"smootherstep": {"solves": 100, "cold": 5}, "quintic": {"solves": 60, "cold": 5},
         "free": {"solves": 15, "cold": 3}}


def _replan(family):
    if family == "optimal":
        return need("replan_optimal")(solves=8, cold=2)
    return need("replan_nlp")(transitions=family, **SIZES[family])


class Replanning:
    """Median solve time (ms) of the warm solves (from the last solution) and the cold solves
    (from the paper-like guess) on ``paper-simulation``, as the program reports it."""

    params = FAMILIES
    param_names = ["family"]
    unit = "ms"
    timeout = 900

    def setup_cache(self):
        out = {}
        for family in FAMILIES:
            try:
                r = _replan(family)
            except (NotImplementedError, ValueError, KeyError, TypeError):
                continue      # this commit has no such family or function
            out[family] = {"warm": r["warm"]["median"], "cold": r["cold"]["median"]}
        return out

    def setup(self, cache, family):
        if family not in cache:
            raise NotImplementedError(f"no {family} replanning in this commit")

    def track_warm_ms(self, cache, family):
        return cache[family]["warm"]

    def track_cold_ms(self, cache, family):
        return cache[family]["cold"]


class ReplanningOptimal:
    """The same figures of the ``"optimal"`` family, at the exits its closed loop meets (its
    runs are slow: a class of its own, to select or leave out with ``--bench``)."""

    unit = "ms"
    timeout = 1800

    def setup_cache(self):
        r = _replan("optimal")
        if "warm" not in r:
            raise NotImplementedError(r.get("infeasible", "no warm solves"))
        return {"warm": r["warm"]["median"], "cold": r["cold"]["median"]}

    def track_warm_ms(self, cache):
        return cache["warm"]

    def track_cold_ms(self, cache):
        return cache["cold"]
