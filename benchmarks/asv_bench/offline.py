"""The 20-cycle offline plan of the NLP design (``offline_planning``)."""

from . import need


class OfflinePlan:
    """``plan_offline`` of 20 cycles on ``paper-simulation`` with its program built (the whole
    call: solve, certificate, reference) and IPOPT's solve alone (ms)."""

    unit = "ms"
    timeout = 900

    def setup_cache(self):
        r = need("offline_planning")(cycles=(20,), repeats=1)["per_cycles"][20]
        return {"total": r["total"]["median"], "solve": r["solve"]["median"]}

    def track_total_20_cycles_ms(self, cache):
        return cache["total"]

    def track_solve_20_cycles_ms(self, cache):
        return cache["solve"]
