"""Figures for a paper (issue 31): the legend lies outside the data, and every mark drawn has
an entry in it (the switch lines, the crossing ticks along the top of ``V(t)``)."""

import io

import matplotlib.image as mpimg
import numpy as np
import pytest
from matplotlib.colors import to_rgba

from planner import SmootherstepPolicy, load_scenario, plotting
from sim import simulate


@pytest.fixture(scope="module")
def run():
    sc = load_scenario("paper-simulation")
    log, = simulate(sc, SmootherstepPolicy, duration=4.0)
    assert log.crossings and len({k for _, k in log.switches}) == 2   # both kinds, crossings
    return sc, log


def _style(line):
    return (line.get_linestyle(), to_rgba(line.get_color()), line.get_marker())


@pytest.mark.parametrize("draw", [plotting.plot_lyapunov, plotting.plot_z,
                                  plotting.plot_trajectory, plotting.plot_errors])
def test_every_mark_has_a_legend_entry_and_the_legend_is_outside_the_axes(run, draw):
    sc, log = run
    fig, axes = plotting.new_figure()
    ax = axes[0, 0]
    draw(log, sc, ax=ax)
    plotting.figure_png(fig)                                 # lays the figure out
    legend = ax.get_legend()
    named = {_style(h) for h in legend.legend_handles if hasattr(h, "get_linestyle")
             and hasattr(h, "get_marker")}
    for line in ax.lines:
        assert _style(line) in named, (line.get_label(), _style(line))
    entries = [t.get_text() for t in legend.get_texts()]
    assert all(entries) and len(entries) == len(set(entries))
    box, frame = legend.get_window_extent(), ax.get_window_extent()
    assert box.x0 >= frame.x1 or box.y1 <= frame.y0, (box, frame)   # beside or below


def test_the_lyapunov_plot_names_its_ticks_and_switches(run):
    sc, log = run
    fig, axes = plotting.new_figure()
    plotting.plot_lyapunov(log, sc, ax=axes[0, 0])
    entries = [t.get_text() for t in axes[0, 0].get_legend().get_texts()]
    assert r"$x$ crosses $\partial F$" in entries
    assert {"stable phase starts", "excursion starts"} <= set(entries)


def test_the_trajectory_legend_leaves_a_rounded_rectangle_and_its_route_uncovered():
    sc = load_scenario("mocap-rectangle")
    log, = simulate(sc, SmootherstepPolicy, duration=2.0)
    fig, axes = plotting.new_figure()
    ax = plotting.plot_trajectory(log, sc, ax=axes[0, 0])
    image = mpimg.imread(io.BytesIO(plotting.figure_png(fig)))
    box, frame = ax.get_legend().get_window_extent(), ax.get_window_extent()
    assert box.x0 >= frame.x1                                 # right of the route's corners
    edges = np.concatenate([image[:, 0, :3], image[:, -1, :3], image[0, :, :3], image[-1, :, :3]])
    assert edges.min() > 0.99                                 # nothing cut at the file's edges


# optimize on mocap-rectangle (12 s); quick: each figure's legend on its own axes above
@pytest.mark.slow
def test_the_commands_figures_hold_their_legends(tmp_path):
    """optimize's trajectory.png, z_norm.png and lyapunov.png: nothing cut at the edges (the
    legends right of the axes are inside the files)."""
    from dwellplan.cli import main

    out = tmp_path / "out"
    assert main(["mocap-rectangle", "--design", "smootherstep", "--runs", "1", "--duration",
                 "2", "--out", str(out)]) == 0
    for name in ("trajectory.png", "z_norm.png", "lyapunov.png"):
        image = mpimg.imread(out / name)
        edges = np.concatenate([image[:, 0, :3], image[:, -1, :3], image[0, :, :3],
                                image[-1, :, :3]])
        assert edges.min() > 0.99, name


def test_a_legend_outside_one_axes_does_not_lie_under_its_neighbour(run):
    sc, log = run
    fig, axes = plotting.new_figure(1, 2, figsize=(12, 4.5))
    plotting.plot_trajectory(log, sc, ax=axes[0, 0])
    plotting.plot_lyapunov(log, sc, ax=axes[0, 1])
    plotting.figure_png(fig)
    legend = axes[0, 0].get_legend().get_window_extent()
    assert legend.x1 <= axes[0, 1].get_tightbbox().x0      # the neighbour is pushed aside
