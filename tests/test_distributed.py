"""Runs on dask.distributed clusters: the sweep command everywhere, failed runs, killed workers."""

import csv
import math
import os
import signal

import pytest

from dwellplan.cli import main
from sim.distributed import connect, run_jobs
from sim.jobs import Design, jobs_for
from sim.metrics import TIMED as METRIC_TIMED

pytestmark = pytest.mark.slow

TIMED = tuple(f"{k}_{s}" for k in METRIC_TIMED for s in ("mean", "std"))   # wall-clock


def _table(path):
    """The sweep table without its timing columns."""
    lines = list(csv.reader(path.read_text().splitlines()))
    keep = [i for i, name in enumerate(lines[0]) if name not in TIMED]
    return [[row[i] for i in keep] for row in lines]


def test_the_sweep_command_writes_the_same_table_here_and_on_clusters(dask_scheduler, tmp_path,
                                                                       capsys):
    """In this process, with --workers 2 and with --scheduler: the same table; the runs that
    raise (a speed limit the excursion cannot meet) are reported with their seeds and
    messages, and the sweep goes on."""
    address, _ = dask_scheduler
    spec = tmp_path / "limits.toml"
    spec.write_text('designs = ["nlp", "smootherstep"]\nseeds = 2\nduration = 3.0\n'
                    '[nlp]\namax = 37.6\n[grid]\nvmax = [1.5, 5.54]\n')
    tables = []
    for flags in ([], ["--workers", "2"], ["--scheduler", address]):
        out = tmp_path / f"out{len(tables)}"
        assert main(["--sweep", str(spec), "--out", str(out), *flags]) == 0
        err = capsys.readouterr().err
        assert err.startswith("optimize: warning: 2 of 6 runs failed (first: nlp, vmax = 1.5: "
                              "seed 0: PlanningError: the excursion needs"), err
        assert sorted(p.name for p in out.iterdir()) == ["limits.csv", "limits.png"]
        tables.append(_table(out / "limits.csv"))
    assert tables[0] == tables[1] == tables[2]
    head, *rows = tables[0]
    col = {name: i for i, name in enumerate(head)}
    assert [(r[col["design"]], r[col["vmax"]], r[col["runs"]], r[col["failures"]])
            for r in rows] == [("nlp", "1.5", "0", "2"), ("nlp", "5.54", "2", "0"),
                               ("smootherstep", "", "2", "0")]
    failed = rows[0][col["failed"]]
    assert failed.startswith("seed 0: PlanningError: the excursion needs") and "seed 1:" in failed
    assert math.isnan(float(rows[0][col["on_path_share_mean"]]))
    assert all(float(r[col["on_path_share_mean"]]) > 0 for r in rows[1:])


def test_a_killed_worker_loses_no_run():
    """One worker process of a local cluster killed in the middle of the runs: the scheduler
    runs its jobs again elsewhere, every run comes back once, with the same figures."""
    design = Design("nlp", vmax=5.54, amax=39.3)
    jobs = [job for s in range(8)
            for job in jobs_for("paper-simulation", design, [s], duration=6.0, tag=s)]
    here = {r.tag: r.figures for r in run_jobs(jobs, progress=False)}
    got, killed = {}, None
    with connect(workers=2) as client:
        for res in run_jobs(jobs, client=client, window=4, progress=False):
            assert res.tag not in got
            got[res.tag] = res.figures
            if killed is None:
                busy = [w for w, keys in client.processing().items() if keys]
                assert busy, "no job running to lose"
                killed = client.run(os.getpid, workers=busy[:1])[busy[0]]
                os.kill(killed, signal.SIGKILL)
        assert killed not in client.run(os.getpid).values()    # that worker was replaced
    assert sorted(got) == sorted(here)
    for tag, figs in here.items():
        for a, b in zip(figs, got[tag]):
            a, b = a.as_dict(), b.as_dict()
            assert all(a[k] == b[k] or (math.isnan(a[k]) and math.isnan(b[k])) for k in a
                       if k not in METRIC_TIMED), (tag, a, b)


def test_optimize_with_workers_gives_the_same_report(tmp_path):
    """More runs than the comparison logs: the streamed ones go to the local cluster, with
    the same figures."""
    import json

    reports = []
    for flags in ([], ["--workers", "2"]):
        path = tmp_path / f"r{len(reports)}.json"
        assert main(["--design", "smootherstep", "--runs", "22", "--duration", "2",
                     "--report", str(path), *flags]) == 0
        reports.append(_untimed(json.loads(path.read_text())))
    assert reports[0] == reports[1]


def _untimed(o):
    """A report without its wall-clock figures."""
    if isinstance(o, dict):
        return {k: _untimed(v) for k, v in o.items() if k not in METRIC_TIMED}
    return [_untimed(v) for v in o] if isinstance(o, list) else o
