"""Shared scenario builders and fixtures for the tests."""

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from planner import load_scenario  # noqa: E402


@pytest.fixture
def paper_sim():
    return load_scenario("paper-simulation")


@pytest.fixture
def paper_exp():
    return load_scenario("paper-experiment")


def pytest_collection_modifyitems(config, items):
    """The notebooks run in the full tier only (``-m "not slow"`` is the quick tier)."""
    for item in items:
        if str(item.fspath).endswith(".ipynb"):
            item.add_marker(pytest.mark.slow)


@pytest.fixture(autouse=True)
def _fixed_seed():
    np.random.seed(12345)
    yield


@pytest.fixture(scope="session")
def dask_scheduler(tmp_path_factory):
    """The address of a ``dask scheduler`` on 127.0.0.1 with ``dask worker --nworkers 2
    --nthreads 1``, started here for the tests that ask for it and stopped after them (also
    when they fail). Yields ``(address, worker_group_pid)``."""
    import json
    import os
    import signal
    import subprocess
    import sys
    import time

    folder = tmp_path_factory.mktemp("dask")
    info = folder / "scheduler.json"
    dask = [sys.executable, "-m", "dask"]
    log = open(folder / "cluster.log", "wb")
    procs = []

    def stop():
        for p in reversed(procs):     # workers first, then the scheduler
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p in reversed(procs):
            try:
                p.wait(15)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(5)
        log.close()

    try:
        procs.append(subprocess.Popen(
            dask + ["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                    "--dashboard-address", "127.0.0.1:0", "--scheduler-file", str(info)],
            stdout=log, stderr=log, start_new_session=True))
        deadline = time.monotonic() + 60
        while not info.exists() or not info.read_text().strip():
            if time.monotonic() > deadline or procs[0].poll() is not None:
                raise RuntimeError(f"the scheduler did not start (log: {folder / 'cluster.log'})")
            time.sleep(0.1)
        address = json.loads(info.read_text())["address"]
        procs.append(subprocess.Popen(
            dask + ["worker", address, "--nworkers", "2", "--nthreads", "1", "--no-dashboard",
                    "--death-timeout", "60", "--local-directory", str(folder)],
            stdout=log, stderr=log, start_new_session=True))
        from distributed import Client

        with Client(address, timeout=30, set_as_default=False) as client:
            client.wait_for_workers(2, timeout=60)
        yield address, procs[1].pid
    finally:
        stop()
