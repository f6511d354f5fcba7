"""The generator of the optimal family's fuzz measurement (benchmarks/optimal_fuzz.py): seeded,
valid, and varied. The measurement itself (40 plans and closed loops, 8 minutes of CPU, 16
failures today) is issue 29's and is not a test yet."""

from benchmarks.optimal_fuzz import geometry
from planner.scenario import BUILTIN_SCENARIOS, ScenarioError
from planner.scenario.files import fit_defaults


def test_the_generator_is_seeded_and_its_geometries_mostly_valid_and_varied():
    assert geometry(3) == geometry(3) and geometry(3) != geometry(4)
    kinds, valid = set(), 0
    for seed in range(12):
        data = geometry(seed)
        members = data.get("regions", [data.get("region")])
        kinds |= {m["kind"] for m in members}
        try:
            fit_defaults(data, BUILTIN_SCENARIOS["paper-simulation"]())
        except ScenarioError:
            continue
        valid += 1
    assert valid >= 10 and {"ellipse", "rectangle", "polygon"} <= kinds
