"""Fig. 1 (settled columns from the taps table) and the movie tap (deck macro, engine, GIF).

The Fig. 1 tests inspect the matplotlib artists (gids set by analysis.figures.fig1_columns), not
pixels. The engine test runs one Gamma = 2 tap of an N = 6 column at the fast preset (seconds).
"""

from __future__ import annotations

import copy
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Rectangle
from PIL import Image

from analysis import dumps, geometry, selection, tap_timeline
from analysis.figures import fig1_columns, tap_movie
from tapcolumn import config as cfg
from tapcolumn import scene
from tapcolumn.deck import DeckFiles, DeckPhysics
from tapcolumn.engine_log import parse_log
from tapcolumn.render import render_deck
from tapcolumn.segment import MOVIE_FILE, run_segment

REPO = Path(__file__).resolve().parent.parent
CONFIG = cfg.load(REPO / "config.yaml")


def column_row(H: float, code: str, tap: int = 0, mu: float = 1e-5, gamma: float = 3.0) -> dict:
    """A taps-table row of an exact column: disk 0 on the left wall on the base, then one disk per
    letter of ``code`` (z: to the other wall, zigzag gap; s: same wall, stacked gap)."""
    z = geometry.zigzag_gap(H)
    ys, xs, side = [0.5], [0.5], 0
    for letter in code:
        if letter == "z":
            side = 1 - side
        ys.append(ys[-1] + (z if letter == "z" else 1.0))
        xs.append(0.5 if side == 0 else H - 0.5)
    n = len(ys)
    V = H * (1.0 + ys[-1] - ys[0])
    return {
        "scene": f"H{H:g}_N{n}_mu{mu:g}",
        "H": H,
        "N": n,
        "mu": mu,
        "frictional": mu >= 1e-4,
        "protocol": "ramp",
        "kind": "ramp",
        "instance": 0,
        "tap": tap,
        "gamma": gamma,
        "phi": geometry.packing_fraction(n, V),
        "V": V,
        "n_stacked": code.count("s"),
        "gap_code": code,
        "heights": ys,
        "xs": xs,
    }


def artists(ax, kind: type, prefix: str) -> list:
    pool = ax.patches if kind is not Line2D else ax.lines
    return [a for a in pool if isinstance(a, kind) and (a.get_gid() or "").startswith(prefix)]


def test_fig1_zigzag_column_draws_n_disks_and_n_minus_1_zigzag_gaps() -> None:
    H, n = 1.846, 7
    row = column_row(H, "z" * (n - 1))
    fig = fig1_columns.columns_figure(pd.DataFrame([row]))
    axes = [ax for ax in fig.axes if artists(ax, Circle, "disk")]
    assert len(axes) == 1  # one tap: its lowest and highest phi are the same column
    ax = axes[0]
    disks = artists(ax, Circle, "disk")
    assert len(disks) == n
    assert all(d.get_radius() == 0.5 for d in disks)  # diameter 1, to scale
    centres = np.array([d.center for d in disks])
    np.testing.assert_allclose(centres[:, 1], row["heights"])
    np.testing.assert_allclose(centres[:, 0], row["xs"])
    bands = artists(ax, Rectangle, "gap-")
    assert [b.get_gid() for b in bands] == ["gap-z"] * (n - 1)
    z = geometry.zigzag_gap(H)
    for k, band in enumerate(bands):  # the gap's local volume: H wide, one zigzag gap high
        assert band.get_x() == 0.0 and band.get_width() == pytest.approx(H)
        assert band.get_y() == pytest.approx(row["heights"][k])
        assert band.get_height() == pytest.approx(z)
    branches = artists(ax, Line2D, "branch-")
    assert [b.get_gid() for b in branches] == ["branch-z"] * (n - 1)
    assert ax.get_aspect() == 1.0
    assert len(artists(ax, Rectangle, "wall")) == 2 and len(artists(ax, Rectangle, "base")) == 1
    assert "H = 1.846" in ax.get_title(loc="left")


def test_fig1_picks_lowest_and_highest_phi_of_each_width_and_colours_their_gaps() -> None:
    loose = column_row(1.846, "zszzszz", tap=1, mu=0.5, gamma=8.0)  # M = 2: lower phi
    dense = column_row(1.846, "zzzzzzz", tap=2, gamma=2.0)
    middle = column_row(1.846, "zzszzzz", tap=3)
    narrow_lo = column_row(1.28, "zzszz", tap=4)
    narrow_hi = column_row(1.28, "zzzzz", tap=5)
    odd = column_row(1.28, "zzzzz", tap=6) | {"gap_code": "zzxzz", "phi": 0.6}
    taps = pd.DataFrame([loose, dense, middle, narrow_lo, narrow_hi, odd])
    chosen = selection.extreme_columns(taps)
    assert chosen["tap"].tolist() == [6, 5, 1, 2]  # by width, then low and high phi
    assert chosen["which"].tolist() == ["low", "high", "low", "high"]
    fig = fig1_columns.columns_figure(taps)
    axes = [ax for ax in fig.axes if artists(ax, Circle, "disk")]
    assert len(axes) == 4
    for ax, (_, row) in zip(axes, chosen.iterrows(), strict=True):
        assert len(artists(ax, Circle, "disk")) == row["N"]
        gids = [b.get_gid() for b in artists(ax, Rectangle, "gap-")]
        assert gids == [f"gap-{c}" for c in row["gap_code"]]
        assert ax.get_xlim()[1] - ax.get_xlim()[0] == pytest.approx(row["H"] + 2 * 0.35)
    assert len({ax.get_ylim() for ax in axes}) == 1  # one vertical scale for all columns


def test_fig1_writes_png_and_pdf_and_rejects_an_empty_table(tmp_path: Path) -> None:
    taps = pd.DataFrame([column_row(1.48, "zzszz"), column_row(1.48, "zzzzz", tap=1)])
    written = fig1_columns.draw(taps=taps, out=tmp_path / "fig1")
    assert [p.suffix for p in written] == [".png", ".pdf"]
    assert all(p.stat().st_size > 1000 for p in written)
    with pytest.raises(ValueError, match="non-empty taps table"):
        fig1_columns.draw(taps=taps.iloc[:0], out=tmp_path / "empty")


def short_scene(n: int, gamma_max: float) -> DeckPhysics:
    config = copy.deepcopy(CONFIG)
    config["material"]["total_mass"] = float(n)  # disks of mass 1
    sc = cfg.derive_scene({"H": 1.846, "mu": 0.5, "N": n}, config)
    return scene.deck_physics(sc, config, preset_name="fast", gamma_max=gamma_max)


def commands(deck: str) -> list[str]:
    return [line.split("#")[0].strip() for line in deck.splitlines() if line.split("#")[0].strip()]


def test_movie_dump_only_when_movie_every_is_positive() -> None:
    params = short_scene(6, 2.0)
    assert DeckFiles().movie_every == 0
    default = render_deck(params)
    assert "movie" not in default and MOVIE_FILE not in default
    deck = commands(render_deck(params, DeckFiles(movie_every=250)))
    dump = [c for c in deck if c.startswith("dump ")]
    assert len(dump) == 1
    assert re.fullmatch(
        rf"dump\s+movie all custom 250 {MOVIE_FILE} id type x y z vx vy radius", dump[0]
    )
    # during the taps only: after the start record, right before the tap loop
    at = deck.index(dump[0])
    assert deck[at - 1].startswith("print") and "TAPCOLUMN_START" in deck[at - 1]
    assert deck[at + 1].startswith("dump_modify") and deck[at + 2] == "label           tap_loop"
    # nothing else changes
    assert [c for c in deck if "movie" not in c] == commands(default)


@pytest.mark.engine
def test_movie_tap_dumps_every_disk_every_movie_every_steps(tmp_path: Path) -> None:
    """One Gamma = 2 tap of N = 6 (fast preset, fresh pour): movie.dump holds one frame per
    multiple of movie_every from the start of the tap to its end, each with all six disks,
    and the tap_movie module turns it into a GIF of that many frames."""
    n, gamma, every = 6, 2.0, 200
    params = short_scene(n, gamma)
    table = run_segment(params, [gamma], tmp_path, movie_every=every)
    assert len(table) == 1
    start, records = parse_log(tmp_path / "log.liggghts")
    end = records[-1]["step"]
    expected = math.floor(end / every) - math.ceil(start / every) + 1
    frames = list(dumps.read_frames(tmp_path / MOVIE_FILE, n_atoms=n))
    assert len(frames) == expected
    steps = np.array([f.timestep for f in frames])
    assert (steps % every == 0).all() and steps[0] >= start and steps[-1] <= end
    assert (np.diff(steps) == every).all()
    # the last frame is the settled state of the tap (same disks at the same place)
    np.testing.assert_allclose(np.sort(frames[-1].y), table["heights"].iloc[0], atol=1e-3)
    # the flight is in it: the top of the column rises above its settled height and comes back
    assert max(f.y.max() for f in frames) > max(table["heights"].iloc[0]) + 0.1
    written = tap_movie.draw(
        taps=table, out=tmp_path / "movie", movie=tmp_path / MOVIE_FILE, strip=tmp_path / "s.png"
    )
    assert [p.suffix for p in written] == [".gif", ".png"]
    with Image.open(written[0]) as gif:
        assert gif.n_frames == len(tap_timeline.subsample(expected, tap_movie.MAX_FRAMES))
