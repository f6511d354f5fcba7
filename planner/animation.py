"""An animation of a closed-loop run over a moving ``F``, written as a GIF or an MP4.

The writer follows the file's suffix: ``.gif`` with matplotlib's Pillow writer, ``.mp4`` with
its FFmpeg writer. Neither is a dependency of dwellplan; when the one a file needs is missing,
:func:`animate_moving_region` raises :class:`WriterUnavailable` (one line naming the writer and
what to install) before drawing anything. The frames are drawn without pyplot (the user's
backend is never touched) and written to a temporary file renamed over the target: a failed
write leaves no partial file.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from .plotting import COLORS, region_boundaries, path_trace, new_figure, time_colors
from .problem import as_problem

__all__ = ["animate_moving_region", "WriterUnavailable", "WRITERS", "writer_for"]

WRITERS = {".gif": ("pillow", "Pillow (pip install pillow)"),
           ".mp4": ("ffmpeg", "ffmpeg (an ffmpeg executable on the PATH)")}
"""Suffix -> (matplotlib's writer name, what provides it)."""


class WriterUnavailable(RuntimeError):
    """The animation writer that a file's suffix needs is not installed."""


def writer_for(path, fps: float):
    """The matplotlib writer for ``path``'s suffix at ``fps`` frames per second.

    Raises ``ValueError`` for a suffix other than those of :data:`WRITERS`, and
    :class:`WriterUnavailable` when its writer is not installed.

    Examples
    --------
    >>> writer_for("run.gif", 10).fps
    10
    >>> writer_for("run.avi", 10)
    Traceback (most recent call last):
    ...
    ValueError: animation file run.avi: the suffix must be .gif or .mp4
    """
    from matplotlib import animation

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in WRITERS:
        raise ValueError(f"animation file {path.name}: the suffix must be "
                         + " or ".join(WRITERS))
    name, needs = WRITERS[suffix]
    if not animation.writers.is_available(name):
        raise WriterUnavailable(f"cannot write {path.name}: matplotlib's {name!r} writer is "
                                f"not available; install {needs}, or choose "
                                + " or ".join(s for s in WRITERS if s != suffix))
    return animation.writers[name](fps=fps)


def animate_moving_region(log, problem=None, path="moving-region.gif", *, fps: float = 10,
                          speed: float = 2.0, t_end: float | None = None, trail: float = 4.0,
                          dpi: int = 72, figsize=(5.0, 5.0)) -> Path:
    """Write an animation of a closed-loop run: ``F(t)``, the reference and the vehicle.

    Each frame shows ``F`` at the frame's time (shaded while the vehicle is inside it: its
    state measured), the desired path, the reference and the vehicle (the true state) with
    their last ``trail`` seconds. ``speed`` seconds of the run pass per second of the
    animation: ``ceil(t_end * fps / speed)`` frames, ``t_end`` the run's end by default.

    Parameters
    ----------
    log
        A closed-loop run (the fields of ``sim.SimLog``: ``t``, ``x``, ``xbar``, ``inside``).
    problem
        Its scenario or problem (default: the run's policy's).
    path
        The file to write; its suffix chooses the writer (:data:`WRITERS`).

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    WriterUnavailable
        The writer the suffix needs is not installed (nothing is drawn or written).
    ValueError
        An unknown suffix, or a non-positive ``fps``, ``speed`` or ``t_end``.
    """
    path = Path(path)
    for key, val in (("fps", fps), ("speed", speed), ("t_end", t_end)):
        if val is not None and not (np.isfinite(val) and val > 0):
            raise ValueError(f"{key} = {val!r}: must be a positive number")
    writer = writer_for(path, fps)
    pb = as_problem(problem if problem is not None else log.policy.problem)
    geo = pb.geometry
    i, j = geo.position
    t = np.asarray(log.t, float)
    ref, veh = log.xbar[:, [i, j]], log.x[:, [i, j]]
    inside = np.asarray(log.inside, bool)
    t_end = float(t[-1]) if t_end is None else min(float(t_end), float(t[-1]))
    frames = np.arange(int(np.ceil(t_end * fps / speed - 1e-9)) + 1) * speed / fps
    frames = frames[frames <= t_end + 1e-12]

    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig, axes = new_figure(figsize=figsize)
    FigureCanvasAgg(fig)
    ax = axes[0, 0]
    edges = [b for tk in frames[:: max(1, frames.size // 40)]
             for b in region_boundaries(geo, tk if geo.moving else None)]
    trace = path_trace(geo, t_end)
    box = np.vstack(edges + [trace, ref[t <= t_end], veh[t <= t_end]])
    lo, hi = box.min(0), box.max(0)
    pad = 0.05 * float(np.max(hi - lo))
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.plot(trace[:, 0], trace[:, 1], "k--", lw=0.8, label="desired path $x_d$")
    col = time_colors([0.0])[0]
    regions = [ax.fill([], [], facecolor="0.85", edgecolor=col, lw=1.0, zorder=0,
                       label="feedback region F(t)" if k == 0 else None)[0]
               for k in range(len(geo.members))]
    name = getattr(log.policy, "name", "")
    ref_line, = ax.plot([], [], color=COLORS.get(name, "C0"), lw=1.0,
                        label=r"reference $\bar x_d$")
    veh_line, = ax.plot([], [], color="k", lw=0.7, label="vehicle $x$")
    ref_dot, = ax.plot([], [], "o", color=COLORS.get(name, "C0"), mec="k", ms=6)
    veh_dot, = ax.plot([], [], "^", color="k", ms=6)
    ax.legend(loc="upper right", fontsize=6)
    title = ax.set_title("")

    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix,
                               dir=path.parent if str(path.parent) else ".")
    os.close(fd)
    try:
        with writer.saving(fig, tmp, dpi):
            for tk in frames:
                n = min(int(np.searchsorted(t, tk)), t.size - 1)
                a = int(np.searchsorted(t, tk - trail))
                for patch, pts in zip(regions, region_boundaries(geo, tk if geo.moving else None)):
                    patch.set_xy(pts)
                    patch.set_facecolor("0.75" if inside[n] else "0.92")
                ref_line.set_data(ref[a:n + 1, 0], ref[a:n + 1, 1])
                veh_line.set_data(veh[a:n + 1, 0], veh[a:n + 1, 1])
                ref_dot.set_data(ref[n:n + 1, 0], ref[n:n + 1, 1])
                veh_dot.set_data(veh[n:n + 1, 0], veh[n:n + 1, 1])
                title.set_text(f"{pb.name}: {name}, t = {tk:5.2f} s, "
                               + ("measured (in F)" if inside[n] else "dead reckoning"))
                writer.grab_frame()
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path
