"""The closed loop: the batched Monte Carlo (``throughput_batched``) and the whole switch of the
NLP design as the closed loop meets it (``whole_switch``)."""

from . import need


class BatchedClosedLoop:
    """200 runs of 30 s of the paper's design on ``paper-simulation`` in one batch: CPU time
    of the wall time per system-step (ns; lower is better: the inverse of steps/s)."""

    unit = "ns/step"
    timeout = 900

    def setup_cache(self):
        r = need("throughput_batched")(runs=200, duration=30.0, repeats=3)
        return {"wall": 1e9 / r["steps_per_s"],
                "cpu": 1e9 / r["steps_per_cpu_s"] if "steps_per_cpu_s" in r else None}

    def track_wall_ns_per_step(self, cache):
        return cache["wall"]

    def track_cpu_ns_per_step(self, cache):
        if cache["cpu"] is None:
            raise NotImplementedError("no CPU time in this commit's throughput_batched")
        return cache["cpu"]


class WholeSwitch:
    """Every switch of the NLP design (default family) in 4 closed-loop runs of 30 s: the
    solve, the certificate of what is flown, the unpacking, the records (ms)."""

    unit = "ms"
    timeout = 900

    def setup_cache(self):
        r = need("whole_switch")(runs=4)
        return {"median": r["switch_ms"]["median"], "p95": r["switch_ms"].get("p95")}

    def track_median_ms(self, cache):
        return cache["median"]

    def track_p95_ms(self, cache):
        if cache["p95"] is None:
            raise NotImplementedError("no p95 in this commit's whole_switch")
        return cache["p95"]
