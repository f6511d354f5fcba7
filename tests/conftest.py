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
