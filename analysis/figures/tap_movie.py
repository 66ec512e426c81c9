"""Animation of one tap: every disk every few steps from a movie dump (``tapcolumn movie``).

Reads a LAMMPS custom dump (id type x y z vx vy radius; ``analysis.dumps.read_frames``) written by
a deck with ``movie_every > 0``, and the run's ``log.liggghts`` next to it for the time step and the
first step of the tap (options ``dt`` and ``start_step`` override).  The tap is shown in the frame
of the container, as simulated: launch (every disk gets -v0), free flight for 2 v0 / g during which
the column, bounced off the base, spreads upwards, dead-stop landing (-v0 again) and settling.
The axis is fixed and tall enough for the highest disk of the whole tap; disks are coloured by
their vertical velocity (container frame), the title gives the time since launch and the phase.

Writes out.gif (matplotlib's PillowWriter) and, with the option ``strip=<png>``, a strip of a few
frames of the tap side by side (the report shows PNGs, not GIFs).  Times, phases and the frames
kept are ``analysis.tap_timeline``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display

import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.animation import PillowWriter  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.colors import Normalize  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402

from analysis import dumps, tap_timeline  # noqa: E402

MAX_FRAMES = 120  # the GIF keeps every k-th frame beyond this (uniform in time)
STRIP_FRAMES = 8
WALL = 0.22
CMAP = "coolwarm"

OUTPUTS: tuple[str, ...] = (".gif",)
"""Files ``draw`` writes under the stem ``out`` (the animation; no PNG or PDF)."""
OUTPUT_OPTIONS: tuple[str, ...] = ("strip",)
"""Options whose value is a further file ``draw`` writes (when given)."""


def run_facts(movie: Path, log: Path | None = None) -> dict[str, float]:
    """dt and the first step of the tap, from the engine log (default: log.liggghts beside it)."""
    log = Path(movie).with_name("log.liggghts") if log is None else Path(log)
    if not log.is_file():
        raise ValueError(f"{log}: no engine log next to the movie (give dt= and start_step=)")
    try:
        return tap_timeline.log_facts(log.read_text(errors="replace"))
    except ValueError as exc:
        raise ValueError(f"{log}: {exc}") from None


def read_movie(movie: Path) -> list[dumps.Frame]:
    frames = list(dumps.read_frames(movie))
    if not frames:
        raise ValueError(f"{movie}: no frames")
    return frames


class _Column:
    """The channel, walls, base and disks of one axis, updated frame by frame."""

    def __init__(self, ax: plt.Axes, H: float, top: float, n: int, norm: Normalize) -> None:
        wall = {"facecolor": "0.35", "edgecolor": "none"}
        ax.add_patch(Rectangle((-WALL, -WALL), WALL, top + WALL, **wall))
        ax.add_patch(Rectangle((H, -WALL), WALL, top + WALL, **wall))
        ax.add_patch(Rectangle((-WALL, -WALL), H + 2 * WALL, WALL, **wall))
        self.circles = [Circle((0.0, 0.0), 0.5) for _ in range(n)]
        self.disks = PatchCollection(
            self.circles, cmap=CMAP, norm=norm, edgecolor="black", linewidth=0.5
        )
        ax.add_collection(self.disks)
        ax.set_xlim(-0.4, H + 0.4)
        ax.set_ylim(-0.4, top)
        ax.set_aspect("equal")
        ax.set_xticks([])  # a narrow channel has no room for two tick labels
        ax.set_xlabel(f"$H = {H:g}$", fontsize=7)
        ax.tick_params(labelsize=7, length=2)
        for side in ("top", "right"):
            ax.spines[side].set_visible(False)

    def show(self, frame: dumps.Frame) -> None:
        for c, x, y, r in zip(self.circles, frame.x, frame.y, frame.radius, strict=True):
            c.center = (x, y)
            c.radius = r
        self.disks.set_paths(self.circles)
        self.disks.set_array(frame.vy)


def draw(
    steps: pd.DataFrame | None = None,
    taps: pd.DataFrame | None = None,
    *,
    out: Path,
    movie: Path,
    H: float | None = None,
    gamma: float | None = None,
    dt: float | None = None,
    start_step: float | None = None,
    gravity: float = 1.0,
    fps: int = 15,
    max_frames: int = MAX_FRAMES,
    strip: Path | None = None,
    log: Path | None = None,
) -> list[Path]:
    """Write out.gif (the tap) and, if ``strip`` is given, that PNG (a strip of frames).

    ``movie``: the movie dump.  H (sigma), gamma (sqrt(sigma g)) and the scene come from ``taps``
    (the movie run's own taps.parquet, its last row) unless given; dt (sqrt(sigma/g)) and
    start_step from the engine's ``log`` (default: log.liggghts next to the dump) unless given;
    ``gravity`` in g.
    """
    movie, out = Path(movie), Path(out)
    row = taps.iloc[-1] if taps is not None and len(taps) else None
    if H is None or gamma is None:
        if row is None:
            raise ValueError("tap_movie needs the movie run's taps table (--taps) or H= and gamma=")
        H = float(row["H"]) if H is None else H
        gamma = float(row["gamma"]) if gamma is None else gamma
    facts = run_facts(movie, log) if dt is None or start_step is None else {}
    dt = dt if dt is not None else facts["dt"]
    start = start_step if start_step is not None else facts["start_step"]
    frames = read_movie(movie)
    times = tap_timeline.frame_times([f.timestep for f in frames], dt, start)
    flight = tap_timeline.flight_time(gamma, gravity)
    phases = [tap_timeline.phase(t, flight) for t in times]
    top = max(float(f.y.max()) for f in frames) + 0.5 + 0.4
    norm = Normalize(-max(gamma, 1e-9), max(gamma, 1e-9))
    who = "" if row is None else f"{row['scene']}\n"
    if row is not None:
        who += rf"$\mu$ = {row['mu']:g}, "
    who += rf"$\Gamma = {gamma:g}$"
    out.parent.mkdir(parents=True, exist_ok=True)
    written = [out.with_suffix(".gif")]

    # the animation: one tall axis, fixed for the whole tap
    keep = tap_timeline.subsample(len(frames), max_frames)
    height = 7.0
    with plt.rc_context({"font.size": 8}):
        fig = plt.figure(figsize=(2.3, height), layout="constrained")
        ax = fig.add_subplot()
        column = _Column(ax, H, top, len(frames[0].x), norm)
        bar = fig.colorbar(column.disks, ax=ax, location="bottom", shrink=0.8, pad=0.01, aspect=12)
        bar.set_label(r"$v_y$ ($\sqrt{\sigma g}$), container frame", fontsize=7)
        bar.ax.tick_params(labelsize=6)
        ax.set_ylabel(r"$y$ ($\sigma$)")
        title = ax.set_title("", fontsize=7, loc="left")

        column.show(frames[-1])
        title.set_text(f"{who}\n$t = {times[-1]:6.2f}$, {phases[-1]}")
        fig.canvas.draw()  # lay the figure out once, then freeze it: frames only move disks
        fig.set_layout_engine("none")
        writer = PillowWriter(fps=fps)
        with writer.saving(fig, str(written[0]), dpi=80):
            for i in keep:
                column.show(frames[i])
                title.set_text(f"{who}\n$t = {times[i]:6.2f}$, {phases[i]}")
                writer.grab_frame()
        plt.close(fig)

    if strip is None:
        return written
    # the strip: a few frames side by side, same axis
    written.append(Path(strip))
    written[1].parent.mkdir(parents=True, exist_ok=True)
    picks = tap_timeline.spread_frames(len(frames), STRIP_FRAMES)
    with plt.rc_context({"font.size": 8}):
        fig, axes = plt.subplots(
            1,
            len(picks),
            figsize=(0.95 * len(picks) + 0.8, height),
            layout="constrained",
            sharey=True,
            squeeze=False,
        )
        for a, i in zip(axes.flat, picks, strict=True):
            col = _Column(a, H, top, len(frames[i].x), norm)
            col.show(frames[i])
            a.set_title(f"$t = {times[i]:.2f}$\n{phases[i]}", fontsize=7)
        axes.flat[0].set_ylabel(r"$y$ ($\sigma$)")
        fig.colorbar(col.disks, ax=axes.flat[-1], shrink=0.5, pad=0.05).set_label(
            r"$v_y$ ($\sqrt{\sigma g}$)", fontsize=7
        )
        fig.suptitle(who.replace("\n", ", "), fontsize=8)
        fig.savefig(written[1], dpi=150)
        plt.close(fig)
    return written
