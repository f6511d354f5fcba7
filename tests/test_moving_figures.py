"""Figures and the animation of a moving feedback region: F drawn where it is at each time, the
reference and the vehicle marked at those times, the writers present or missing."""

import os
from types import SimpleNamespace

import matplotlib.animation
import numpy as np
import pytest

from planner import as_problem
from planner import animation as anim
from planner import plotting
from planner.plotting import new_figure


@pytest.fixture(scope="module")
def carrier():
    return as_problem("carrier")


def _orbit(t):
    """carrier's disk centre: 1.5 m orbit at 0.2 rad/s about the origin (its scenario)."""
    return 1.5 * np.column_stack([np.cos(0.2 * t), np.sin(0.2 * t)])


def _fake_log(pb, t_end=12.0, name="nlp"):
    """A run whose reference sits at F's centre and whose vehicle is 0.3 m east of it, inside F
    for the first half: every figure's marks have a closed form."""
    t = np.linspace(0.0, t_end, int(t_end * 100) + 1)
    ref = _orbit(t)
    x = np.column_stack([ref + [0.3, 0.0], np.zeros(t.size)])
    xbar = np.column_stack([ref, np.zeros(t.size)])
    return SimpleNamespace(t=t, x=x, xbar=xbar, xhat=x, inside=t < t_end / 2,
                           policy=SimpleNamespace(name=name, problem=pb))


def _ax():
    return new_figure()[1][0, 0]


def test_region_times_span_one_lap_or_the_mission(carrier):
    lap = 2 * np.pi / 0.2
    assert np.allclose(plotting.region_times(carrier), np.linspace(0, 30, 5))
    assert np.allclose(plotting.region_times(carrier, 2 * lap, n=4), lap * np.arange(4) / 4)
    assert np.allclose(plotting.region_times("paper-simulation", 10.0, n=3), [0, 5, 10])


def test_draw_region_draws_the_moving_disk_where_it_is_at_each_time(carrier):
    ax = _ax()
    times = np.array([0.0, 4.0, 11.0])
    drawn = plotting.draw_region(ax, carrier, times)
    assert np.array_equal(drawn, times)
    assert len(ax.patches) == 3
    for patch, tk, c in zip(ax.patches, times, _orbit(times)):
        xy = patch.get_xy()[:-1]
        assert np.allclose(xy.mean(0), c, atol=1e-3)          # its centre on the orbit
        assert np.allclose(np.hypot(*(xy - c).T), 1.0, atol=1e-9)   # radius 1 m
    assert [t.get_text() for t in ax.texts] == ["t = 0 s", "t = 4 s", "t = 11 s"]
    assert ax.patches[0].get_label() == "feedback region F(t)"


def test_draw_region_of_a_static_region_is_unchanged():
    ax = _ax()
    assert plotting.draw_region(ax, "paper-simulation", [0.0, 1.0]) is None
    assert len(ax.patches) == 1 and not ax.texts
    assert ax.patches[0].get_label() == "feedback region F"


def test_plot_moving_region_marks_the_reference_and_vehicle_at_the_times(carrier):
    log = _fake_log(carrier)
    times = np.array([0.0, 3.0, 9.0])
    ax = plotting.plot_moving_region(log, times=times, ax=_ax())
    marks = [ln.get_xydata()[0] for ln in ax.lines if ln.get_marker() in "o^"
             and len(ln.get_xydata()) == 1]
    ref, veh = np.array(marks[0::2]), np.array(marks[1::2])
    assert np.allclose(ref, _orbit(times), atol=1e-12)
    assert np.allclose(veh, _orbit(times) + [0.3, 0.0], atol=1e-12)
    assert len(ax.patches) == 3 and "nlp" in ax.get_title()


def test_plot_moving_region_in_the_region_frame_holds_the_riding_points_still(carrier):
    """The reference rides at F's centre: in F's frame it is the origin at every time; the
    vehicle, 0.3 m east in the world, turns about it at the orbit's rate (spin 0)."""
    log = _fake_log(carrier)
    times = np.array([0.0, 5.0, 10.0])
    ax = plotting.plot_moving_region(log, times=times, ax=_ax(), frame="region")
    ref_line = next(ln for ln in ax.lines if "reference" in str(ln.get_label()))
    assert np.allclose(ref_line.get_xydata(), 0.0, atol=1e-12)
    veh_line = next(ln for ln in ax.lines if str(ln.get_label()) == "vehicle $x$")
    assert np.allclose(veh_line.get_xydata(), [0.3, 0.0], atol=1e-12)
    assert len(ax.patches) == 1                       # F0, still


def test_plot_moving_region_refuses_what_it_cannot_draw(carrier):
    with pytest.raises(ValueError, match="frame = 'body'"):
        plotting.plot_moving_region(_fake_log(carrier), ax=_ax(), frame="body")
    static = _fake_log(as_problem("paper-simulation"))
    with pytest.raises(ValueError, match="single moving region.*static"):
        plotting.plot_moving_region(static, ax=_ax(), frame="region")


def test_the_trajectory_figure_and_a_log_plot_draw_the_moving_region(carrier):
    log = _fake_log(carrier)
    for ax in (plotting.plot_trajectory(log, carrier, ax=_ax()),
               plotting.plot_log(log, "trajectory", ax=_ax())):
        assert len(ax.patches) == plotting.REGION_TIMES
        assert np.allclose(ax.patches[-1].get_xy()[:-1].mean(0), _orbit(12.0), atol=1e-3)


def test_plot_plan_draws_a_moving_region_over_the_plan(carrier):
    plan = SimpleNamespace(problem=carrier, duration=6.0, design="nlp", on_path_share=0.5,
                           scenario=carrier.scenario,
                           reference=lambda tt: (np.column_stack([_orbit(tt), 0 * tt]),))
    ax = plotting.plot_plan(plan, ax=_ax())
    assert len(ax.patches) == plotting.REGION_TIMES and "on path 50%" in ax.get_title()
    ref_line = next(ln for ln in ax.lines if "reference" in str(ln.get_label()))
    assert np.allclose(ref_line.get_xydata(), _orbit(np.linspace(0.0, 6.0, 4000)))


def test_drift_field_frames_the_moving_region_and_the_path(carrier):
    ax = plotting.plot_drift_field(carrier, ax=_ax(), n=5)
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert x0 <= -3.5 and x1 >= 3.5 and y0 <= -3.5 and y1 >= 3.5   # the path's circle


# -- the animation ------------------------------------------------------------------------------
@pytest.mark.slow     # 1.1 s
@pytest.mark.skipif(not matplotlib.animation.writers.is_available("pillow"),
                    reason="Pillow is not installed: matplotlib's GIF writer is unavailable")
def test_animation_writes_a_gif_with_one_frame_per_step(carrier, tmp_path):
    from PIL import Image

    log = _fake_log(carrier, t_end=6.0)
    out = anim.animate_moving_region(log, path=tmp_path / "run.gif", fps=5, speed=4.0, dpi=40)
    assert out == tmp_path / "run.gif" and out.read_bytes()[:4] == b"GIF8"
    im = Image.open(out)
    assert im.n_frames == 8                      # t = 0, 0.8, ..., 5.6 s
    first = np.asarray(im.convert("RGB"), float)
    im.seek(7)
    assert np.abs(np.asarray(im.convert("RGB"), float) - first).mean() > 1.0   # F moved
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.gif"]


def test_animation_writes_an_mp4_when_ffmpeg_is_found(carrier, tmp_path):
    """With ffmpeg on the PATH an MP4; without it (this machine) the one-line error of the real
    environment, nothing written: the test runs either way."""
    path = tmp_path / "run.mp4"
    if not matplotlib.animation.writers.is_available("ffmpeg"):
        with pytest.raises(anim.WriterUnavailable, match="not available"):
            anim.animate_moving_region(_fake_log(carrier, t_end=2.0), path=path, fps=5, dpi=40)
        assert not path.exists()
        return
    out = anim.animate_moving_region(_fake_log(carrier, t_end=2.0), path=path, fps=5, dpi=40)
    assert b"ftyp" in out.read_bytes()[:32]


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_animation_without_its_writer_says_so_in_one_line(carrier, tmp_path, monkeypatch,
                                                          suffix):
    monkeypatch.setattr(matplotlib.animation.writers, "is_available", lambda name: False)
    with pytest.raises(anim.WriterUnavailable) as err:
        anim.animate_moving_region(_fake_log(carrier), path=tmp_path / f"run{suffix}")
    msg = str(err.value)
    assert "\n" not in msg and f"run{suffix}" in msg and "not available" in msg
    assert not list(tmp_path.iterdir())


def test_animation_refuses_bad_options_and_leaves_no_partial_file(carrier, tmp_path,
                                                                  monkeypatch):
    log = _fake_log(carrier, t_end=2.0)
    with pytest.raises(ValueError, match="suffix must be .gif or .mp4"):
        anim.animate_moving_region(log, path=tmp_path / "run.avi")
    with pytest.raises(ValueError, match="fps = 0"):
        anim.animate_moving_region(log, path=tmp_path / "run.gif", fps=0)
    calls, grab = [], matplotlib.animation.PillowWriter.grab_frame

    def fail(self, **kw):            # two frames written, then the disk is full
        calls.append(1)
        if len(calls) == 3:
            raise OSError("disk full")
        return grab(self, **kw)
    monkeypatch.setattr(matplotlib.animation.PillowWriter, "grab_frame", fail)
    with pytest.raises(OSError, match="disk full"):
        anim.animate_moving_region(log, path=tmp_path / "run.gif", fps=5, dpi=30)
    assert not list(tmp_path.iterdir()) and not os.path.exists(tmp_path / "run.gif")


def test_the_figures_command_writes_the_moving_figure_with_moving(tmp_path, monkeypatch,
                                                                  capsys):
    import importlib

    figures = importlib.import_module("dwellplan.figures")
    made = []
    fake = lambda name: (lambda **kw: (made.append(name) or new_figure()[0], None))  # noqa
    monkeypatch.setattr(figures, "moving_region", fake("moving"))
    monkeypatch.setattr(figures, "both_designs", fake("both"))
    assert figures.main(["--moving", str(tmp_path / "m.png")]) == 0
    assert figures.main([str(tmp_path / "b.png")]) == 0
    assert made == ["moving", "both"]
    assert (tmp_path / "m.png").read_bytes()[:4] == b"\x89PNG"
    assert figures.MOVING_FILE.as_posix() == "docs/moving-region.png"
    assert "wrote" in capsys.readouterr().out


def test_plan_plot_and_log_plot_of_real_runs_draw_f_where_it_is(carrier):
    """The objects users hold: a plan and a closed-loop run on carrier (2 s)."""
    import warnings

    from planner import SmootherstepPolicy, plan
    from sim import simulate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # the paper's plan is not certified here
        p = plan(carrier, design="smootherstep", cycles=1)
    log, = simulate(carrier, SmootherstepPolicy, seeds=[0], duration=2.0)
    for obj, t_end in ((p, p.duration), (log, 2.0)):
        ax = obj.plot(ax=_ax())
        assert len(ax.patches) == plotting.REGION_TIMES
        ends = ax.patches[-1].get_xy()[:-1].mean(0)
        assert np.allclose(ends, _orbit(t_end), atol=1e-3)


@pytest.mark.parametrize("name, family", [("carrier", "optimal"),
                                          ("paper-simulation", "paper-blends")])
def test_the_api_plans_a_moving_region_with_the_optimal_family(name, family, monkeypatch):
    """``planner.plan(..., design="nlp")`` without options: a moving region's default family is
    the optimal one (the blend families refuse it), a static one's is unchanged."""
    import importlib

    plan_module = importlib.import_module("planner.plan")

    seen = []

    def stop(pb, **kw):
        seen.append(kw["options"].transitions)
        raise RuntimeError("stop here")
    monkeypatch.setattr(plan_module, "plan_offline", stop)
    with pytest.raises(RuntimeError, match="stop here"):
        plan_module.plan(name, design="nlp", cycles=1)
    assert seen == [family]
