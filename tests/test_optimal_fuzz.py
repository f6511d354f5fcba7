"""The NLP on 40 random valid geometries (benchmarks/optimal_fuzz.py): each through the
default command path, ``plan`` and a short closed loop, ends in a certified plan without
violations or in a typed infeasibility with its numbers (full tier); and its generator is
seeded, valid and varied (quick)."""

import pytest

from benchmarks.optimal_fuzz import COUNT, geometry, outcome, scenario, valid_seeds

SEEDS = [s for s in range(COUNT + 1) if s != 38]
"""The first 40 valid seeds (seed 38 draws a route that the scenario's checks refuse);
``test_the_seeds_are_the_first_40_valid_ones`` checks the list."""

KNOWN: dict = {}
"""Seeds that fail today, with the reason: strict, so a fix shows. Seed 29 (a rectangle with
corners of 6 mm, from its centre) failed until the program saw sharp corners rounded
(``planner.nlp.plane_models.CORNER_FLOOR``): every rung of its steady cycle's ``RXS`` ended
at IPOPT's iteration limit (1,127-1,164 iterations each); it is certified since, in 123.
Seed 32 (a thin ellipse,
semi-axes 0.99 x 0.26 m) failed until 8197661: every rung of its steady cycle's plan ended at
IPOPT's iteration limit or failed condition 6; it is certified since the ellipse's signed
distance became the same bits alone or in a batch, which moved its solves: a knife edge too.
Seeds 0 and 8 draw thinner ellipses whose steady cycle failed the same way, but from the
default start they are typed infeasible first (the 0.1 m estimate error is more than their
depth allows)."""


def test_the_generator_is_seeded_and_its_geometries_valid_and_varied():
    assert geometry(3) == geometry(3) and geometry(3) != geometry(4)
    assert all(scenario(s) is not None for s in SEEDS[:6])
    kinds, moving, paths, starts = set(), 0, set(), set()
    for seed in SEEDS[:12]:
        data = geometry(seed)
        members = data.get("regions", [data.get("region")])
        kinds |= {m["kind"] for m in members} | ({"union"} if len(members) > 1 else set())
        moving += any("motion" in m for m in members)
        paths.add(data["path"]["kind"])
        starts.add("system" in data)
    assert kinds == {"ellipse", "rectangle", "polygon", "disk", "union"}
    assert moving and paths == {"circle", "waypoints", "lemniscate"} and starts == {True, False}
    assert scenario(38) is None


@pytest.mark.slow   # 16 s: 41 scenarios built and checked; quick sibling above (6 of them)
def test_the_seeds_are_the_first_40_valid_ones():
    assert valid_seeds(COUNT) == SEEDS


@pytest.mark.slow
@pytest.mark.parametrize("seed", [pytest.param(s, marks=pytest.mark.xfail(
    strict=True, reason=KNOWN[s])) if s in KNOWN else s for s in SEEDS])
def test_a_random_geometry_ends_certified_or_typed_infeasible(seed, record_property):
    out = outcome(seed)
    record_property("fallbacks", out.fallbacks)
    assert out.kind in ("certified", "infeasible"), str(out)


@pytest.mark.slow   # 3 s: one seed's 1-cycle offline plan
def test_the_offline_mode_prints_each_seeds_plan_and_its_status(capsys):
    from benchmarks.optimal_fuzz import main, offline_outcome

    assert main(["--offline", "1", "--seeds", "9"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("seed   9 (") and "certified Solve_Succeeded 0." in out[0]
    assert out[1].startswith("certified 1;")
    assert offline_outcome(38, 1).kind == "invalid"


@pytest.mark.slow   # 2 s: one seed's one-cycle plan, its corners made sharp
def test_the_plan_mode_prints_each_seeds_solves_and_the_sharp_rectangle_certifies(capsys):
    """Seed 29's rectangle with sharp corners (issue 29's wall until the program saw them
    rounded): certified, no solve at the iteration limit."""
    from benchmarks.optimal_fuzz import main

    assert main(["--plan", "--sharp", "--seeds", "29"]) == 0
    line = capsys.readouterr().out.splitlines()[0]
    assert "certified share" in line and line.endswith(", 0 at the iteration limit"), line
