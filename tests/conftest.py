"""Shared scenario builders and fixtures for the tests."""

import os

from dwellplan.threads import one_blas_thread

one_blas_thread()       # before numpy loads, here and in the notebooks' kernels

import matplotlib  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

matplotlib.use("Agg")
os.environ["DWELLPLAN_PROGRESS_EVERY"] = "inf"   # no progress lines in the commands tests run

from planner import load_scenario  # noqa: E402


@pytest.fixture
def paper_sim():
    return load_scenario("paper-simulation")


@pytest.fixture
def paper_exp():
    return load_scenario("paper-experiment")


SLOW_DOCTESTS = {"dwellplan.front.main", "dwellplan.figures.moving_region",
                 "dwellplan.studies.moving.online_certificates",
                 "dwellplan.studies.geometry.smoothing_peaks",
                 "dwellplan.studies.geometry.nlp_geometry_rows",
                 "dwellplan.studies.geometry_table.command_table"}
"""Doctests of the full tier only: ``dwellplan.front.main`` has a quick test of the same code
path (tests/test_tracking.py::test_front_command_prints_one_table_per_disturbance);
``dwellplan.figures.moving_region`` runs closed loops of both designs and
``dwellplan.studies.moving.online_certificates`` the NLP's (tens of seconds);
``smoothing_peaks`` and ``nlp_geometry_rows`` of ``dwellplan.studies.geometry`` (2 s each) run
in notebook 05 as well, and their quick sibling ``geometry_rows`` stays in the quick tier;
``dwellplan.studies.geometry_table.command_table`` runs an ``optimize`` command (10 s of
CPU), as its quick sibling tests/test_geometry_table.py does."""


def pytest_collection_modifyitems(config, items):
    """The notebooks and :data:`SLOW_DOCTESTS` run in the full tier only (``-m "not slow"``
    is the quick tier)."""
    for item in items:
        if str(item.fspath).endswith(".ipynb") or item.name in SLOW_DOCTESTS:
            item.add_marker(pytest.mark.slow)


@pytest.fixture(autouse=True)
def _fixed_seed():
    np.random.seed(12345)
    yield


@pytest.fixture(autouse=True)
def _no_progress_lines(monkeypatch):
    """No progress lines on the captured stderr (tests/test_names.py checks them)."""
    import sim.progress

    monkeypatch.setattr(sim.progress, "EVERY_S", float("inf"))



@pytest.fixture
def dask_scheduler(tmp_path_factory):
    """``(address, worker pid)`` of a ``dask scheduler`` on 127.0.0.1 with ``dask worker
    --nworkers 2 --nthreads 1``, started as their own processes for the test that asks for it,
    and stopped after it (also when it fails): an idle cluster's heartbeats would take CPU
    from the rest of the suite until its end (two tests ask for one, in two modules)."""
    from sim.distributed import spawn_cluster

    with spawn_cluster(2, folder=tmp_path_factory.mktemp("dask")) as cluster:
        yield cluster
