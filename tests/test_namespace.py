"""The public namespace: ``import dwellplan``, the packages' ``__all__``, ``--version``."""

import importlib
import subprocess
import sys
from importlib import metadata

import pytest

import dwellplan


def test_version_is_the_installed_metadata_and_the_command_prints_it():
    assert dwellplan.__version__ == metadata.version("dwellplan")
    r = subprocess.run([sys.executable, "-m", "dwellplan", "--version"], capture_output=True,
                       text=True)
    assert r.returncode == 0 and r.stdout.strip() == f"optimize (dwellplan) {dwellplan.__version__}"


def test_dwellplan_gives_the_public_api_lazily():
    code = ("import sys, dwellplan\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('planner', 'sim')))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.stdout.strip() == "[]"           # nothing heavy until a name is used
    for name in ("plan", "compare", "load_scenario", "simulate", "montecarlo", "Ellipse",
                 "Polygon", "Lemniscate", "WaypointRoute", "NlpOptions", "Plan", "Certificate",
                 "SimLog", "RunFigures"):
        assert name in dwellplan.__all__ and getattr(dwellplan, name) is not None
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        dwellplan.nope


@pytest.mark.parametrize("package", ["planner", "sim", "dwellplan"])
def test_every_name_of_all_exists_and_has_a_docstring(package):
    mod = importlib.import_module(package)
    for name in mod.__all__:
        value = getattr(mod, name)
        if callable(value):
            assert (value.__doc__ or "").strip(), f"{package}.{name} has no docstring"
    assert "PATH" not in mod.__all__ and "kinematics" not in mod.__all__


def test_planner_exports_every_region_and_path_kind():
    import planner
    from planner.paths import PATH_KINDS
    from planner.regions import REGION_KINDS

    for cls in list(REGION_KINDS.values()) + list(PATH_KINDS.values()):
        assert getattr(planner, cls.__name__) is cls
