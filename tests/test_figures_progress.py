"""The progress figures (phi_trace, cost_per_gamma) draw what the tables hold, read only the
columns they need, and read them from a single file or a partitioned dataset alike (engine-free,
on synthetic tables)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import synthetic as syn

from analysis import steps as step_stats
from analysis.figures import cost_per_gamma, declared_outputs, draw_figure, phi_trace
from tapcolumn import protocol
from tapcolumn.cli import main
from tapcolumn.tables import TIMING_COLUMNS

TAPS_AVERAGED = 4
TAPS_PER_STEP = 6


@pytest.fixture(scope="module")
def tables() -> dict[str, pd.DataFrame]:
    taps = syn.synthetic_taps(seed=3, taps_per_step=TAPS_PER_STEP, steady_taps=40)
    # the run's tables name each chain's kind (synthetic rows carry only the protocol)
    taps.insert(
        taps.columns.get_loc("protocol") + 1,
        "kind",
        [
            protocol.RAMP if p == "ramp" else protocol.steady_kind(g)
            for p, g in zip(taps["protocol"], taps["gamma_nominal"], strict=True)
        ],
    )
    rng = np.random.default_rng(7)
    # engine cost grows with Gamma and varies tap to tap, as measured (tapcolumn.resources)
    cpu = 0.2 + 0.05 * taps["gamma"].to_numpy() + 0.03 * rng.random(len(taps))
    timings = taps.assign(cpu_seconds=cpu)[TIMING_COLUMNS]
    steps = step_stats.aggregate_steps(taps, taps_averaged=TAPS_AVERAGED)
    return {"taps": taps.drop(columns="cpu_seconds"), "steps": steps, "timings": timings}


def _chains(taps: pd.DataFrame) -> dict[tuple[str, str, int], pd.DataFrame]:
    return {
        (str(s), str(k), int(i)): c.sort_values("tap")
        for (s, k, i), c in taps.groupby(["scene", "kind", "instance"])
    }


def _panels(fig: plt.Figure) -> dict[str, plt.Axes]:
    return {ax.get_title(): ax for ax in fig.axes if ax.get_visible()}


def _gid(ax: plt.Axes, gid: str):
    (found,) = [c for c in ax.collections if c.get_gid() == gid]
    return found


def test_each_chain_is_one_line_of_all_its_taps(tables):
    fig = phi_trace.trace_figure(tables["taps"], tables["steps"], TAPS_AVERAGED)
    panels = _panels(fig)
    chains = _chains(tables["taps"])
    assert set(panels) == {s for s, _, _ in chains}
    drawn = 0
    for (scene, kind, instance), chain in chains.items():
        lines = [
            ln
            for ln in panels[scene].get_lines()
            if ln.get_gid() == phi_trace.chain_label(kind, instance)
        ]
        assert len(lines) == 1, (scene, kind, instance)
        x, y = lines[0].get_data()
        assert len(x) == len(chain)  # one point per tap of the chain, none dropped or added
        np.testing.assert_array_equal(x, chain["tap"].to_numpy())
        np.testing.assert_allclose(y, chain["phi"].to_numpy(), rtol=0, atol=0)
        drawn += 1
    assert drawn == sum(len(p.get_lines()) for p in panels.values())
    plt.close(fig)


def test_every_step_window_is_shaded_and_its_mean_is_the_mean_of_its_taps(tables):
    taps, steps = tables["taps"], tables["steps"]
    fig = phi_trace.trace_figure(taps, steps, TAPS_AVERAGED)
    for scene, ax in _panels(fig).items():
        n_steps = steps.loc[steps["scene"] == scene, "step"].nunique()
        shaded = [p.vertices[:4] for p in _gid(ax, phi_trace.WINDOWS_GID).get_paths()]
        # the instances share a schedule: one shaded window per step, taps_averaged taps wide
        assert len(shaded) == n_steps
        widths = [v[:, 0].max() - v[:, 0].min() for v in shaded]
        np.testing.assert_allclose(widths, TAPS_AVERAGED, atol=1e-12)
        means = _gid(ax, phi_trace.MEANS_GID).get_segments()
        assert len(means) == (steps["scene"] == scene).sum()  # one per chain x step
        ramp = taps.loc[(taps["scene"] == scene) & (taps["protocol"] == "ramp")]
        drawn: dict[float, list[float]] = {}
        for (x0, y0), (x1, y1) in means:
            assert y0 == y1 and x1 - x0 == TAPS_AVERAGED
            drawn.setdefault(x0, []).append(y0)
        for x0, ys in drawn.items():
            window = ramp.loc[(ramp["tap"] > x0) & (ramp["tap"] < x0 + TAPS_AVERAGED)]
            assert window["tap"].nunique() == TAPS_AVERAGED
            # the marks over a window are its instances' means of the traced taps
            want = np.sort(window.groupby("instance")["phi"].mean().to_numpy())
            np.testing.assert_allclose(np.sort(ys), want, rtol=0, atol=1e-12)
    plt.close(fig)


def test_trace_reads_only_its_columns_from_a_file_or_a_partitioned_dataset(tables, tmp_path):
    taps = tables["taps"]
    single = tmp_path / "taps.parquet"
    taps.to_parquet(single, index=False)
    dataset = tmp_path / "taps"
    pq.write_to_dataset(
        pa.Table.from_pandas(taps, preserve_index=False), dataset, partition_cols=["scene"]
    )
    order = ["scene", "kind", "instance", "tap"]
    reference = taps[list(phi_trace.COLUMNS)].sort_values(order).reset_index(drop=True)
    for path in (single, dataset):
        read = phi_trace.read_columns(path, phi_trace.COLUMNS)
        assert set(read.columns) == set(phi_trace.COLUMNS)  # a partition column comes last
        assert "heights" not in read.columns and "gap_code" not in read.columns
        got = read[list(phi_trace.COLUMNS)].astype({c: str for c in ("scene", "kind")})
        got = got.sort_values(order).reset_index(drop=True)
        want = reference.astype({c: str for c in ("scene", "kind")})
        pd.testing.assert_frame_equal(got, want, check_dtype=False, check_categorical=False)
    kept = phi_trace.read_columns(single, phi_trace.COLUMNS, [("instance", "<", 1)])
    assert set(kept["instance"]) == {0} and len(kept) == (taps["instance"] == 0).sum()


def _lines(fig: plt.Figure) -> dict[tuple[str, str], tuple[np.ndarray, np.ndarray, str]]:
    return {
        (ax.get_title(), ln.get_gid()): (*ln.get_data(), ln.get_color())
        for ax in fig.axes
        for ln in ax.get_lines()
    }


def test_a_trace_read_chain_by_chain_is_the_trace_of_the_whole_table(tables, tmp_path):
    taps, steps = tables["taps"], tables["steps"]
    # row groups of 37 rows: chains split over row groups, row groups holding two chains
    split = tmp_path / "taps.parquet"
    pq.write_table(pa.Table.from_pandas(taps, preserve_index=False), split, row_group_size=37)
    dataset = tmp_path / "taps"
    pq.write_to_dataset(
        pa.Table.from_pandas(taps, preserve_index=False), dataset, partition_cols=["scene"]
    )
    whole = _chains(taps)
    for path, instances in ((split, None), (dataset, None), (split, 1)):
        read = list(phi_trace.read_chains(path, phi_trace.COLUMNS, instances))
        keys = [
            (str(c["scene"].iloc[0]), str(c["kind"].iloc[0]), int(c["instance"].iloc[0]))
            for c in read
        ]
        want = {k for k in whole if instances is None or k[2] < instances}
        assert len(keys) == len(set(keys)) and set(keys) == want  # each chain once, whole
        assert all(len(c) == len(whole[k]) for c, k in zip(read, keys, strict=True))
        streamed = _lines(phi_trace.chains_figure(iter(read), steps, TAPS_AVERAGED))
        reference = _lines(phi_trace.trace_figure(taps, steps, TAPS_AVERAGED, instances))
        assert streamed.keys() == reference.keys()
        for key, (x, y, colour) in reference.items():
            np.testing.assert_array_equal(streamed[key][0], x)
            np.testing.assert_array_equal(streamed[key][1], y)
            assert streamed[key][2] == colour, key
        plt.close("all")
    # a chain's rows in two places (not a run's table): refused, not drawn as two lines
    first = taps.loc[taps["instance"] == 0]
    apart = pd.concat([first.iloc[:10], taps.loc[taps["instance"] == 1], first.iloc[10:]])
    scattered = tmp_path / "scattered.parquet"
    pq.write_table(pa.Table.from_pandas(apart, preserve_index=False), scattered, row_group_size=10)
    with pytest.raises(ValueError, match=r"scattered\.parquet: the rows of chain .* not together"):
        list(phi_trace.read_chains(scattered, phi_trace.COLUMNS))


def test_trace_draws_from_the_file_through_the_cli(tables, tmp_path):
    taps, steps = tmp_path / "taps.parquet", tmp_path / "steps.parquet"
    tables["taps"].to_parquet(taps, index=False)
    tables["steps"].to_parquet(steps, index=False)
    out = tmp_path / "trace"
    args = ["figure", "phi_trace", "--steps", str(steps), "--out", str(out)]
    options = [f"taps_table={taps}", f"taps_averaged={TAPS_AVERAGED}", "instances=1"]
    assert main(args + [a for o in options for a in ("--option", o)]) == 0
    written = declared_outputs("phi_trace", out)
    assert sorted(tmp_path.glob("trace*")) == sorted(written)
    assert written[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert written[1].read_bytes()[:5] == b"%PDF-"
    assert all(p.stat().st_size > 10_000 for p in written)  # axes, traces and text, not blank


def test_trace_without_taps_or_with_a_bad_window_says_which(tmp_path):
    with pytest.raises(ValueError, match="taps_table"):
        phi_trace.draw(out=tmp_path / "x", taps_averaged=4)
    with pytest.raises(ValueError, match="taps_averaged=0"):
        phi_trace.draw(out=tmp_path / "x", taps_averaged=0)
    with pytest.raises(ValueError, match=r"nowhere\.parquet: no such table"):
        draw_figure(
            "phi_trace",
            out=tmp_path / "x",
            options={"taps_averaged": "4", "taps_table": str(tmp_path / "nowhere.parquet")},
        )


def test_cost_per_gamma_is_the_group_mean_of_the_timings(tables):
    taps, timings = tables["taps"], tables["timings"]
    costs = cost_per_gamma.cost_table(timings, taps)
    # the nominal Gamma of each tap by position (timings rows are the taps rows, in order)
    nominal = taps["gamma_nominal"].to_numpy()
    cpu = timings["cpu_seconds"].to_numpy()
    scenes = taps["scene"].to_numpy()
    assert len(costs) == taps.groupby(["scene", "gamma_nominal"]).ngroups
    for row in costs.itertuples():
        sel = (scenes == row.scene) & (nominal == row.gamma_nominal)
        assert row.n == sel.sum()
        assert abs(row.cpu_mean - cpu[sel].mean()) < 1e-12
        assert abs(row.cpu_std - cpu[sel].std(ddof=1)) < 1e-12
    assert costs["n"].sum() == len(timings)  # every tap counted once, jittered ones included

    fig = cost_per_gamma.cost_figure(costs)
    (ax,) = fig.axes
    assert {c.get_label() for c in ax.containers} == set(costs["scene"])
    for container in ax.containers:
        at = costs.loc[costs["scene"] == container.get_label()]
        x, y = (np.asarray(v, dtype=float) for v in container.lines[0].get_data())
        np.testing.assert_allclose(x, at["gamma_nominal"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(y, at["cpu_mean"], rtol=0, atol=1e-12)
    plt.close(fig)


def test_cost_per_gamma_draws_from_the_files_through_the_cli(tables, tmp_path):
    taps, timings = tmp_path / "taps.parquet", tmp_path / "timings.parquet"
    tables["taps"].to_parquet(taps, index=False)
    tables["timings"].to_parquet(timings, index=False)
    read = cost_per_gamma.read_columns(timings, cost_per_gamma.TIMING_COLUMNS)
    assert list(read.columns) == list(cost_per_gamma.TIMING_COLUMNS)  # no gamma, no steps
    out = tmp_path / "cost"
    rc = main(
        [
            "figure",
            "cost_per_gamma",
            "--out",
            str(out),
            "--option",
            f"timings={timings}",
            "--option",
            f"taps_table={taps}",
        ]
    )
    assert rc == 0
    written = declared_outputs("cost_per_gamma", out)
    assert sorted(tmp_path.glob("cost*")) == sorted(written)
    assert all(p.stat().st_size > 10_000 for p in written)


def test_cost_per_gamma_names_a_timings_row_without_its_tap(tables, tmp_path):
    taps = tables["taps"].iloc[1:]  # the first tap's row is gone
    first = tables["timings"].iloc[0]
    with pytest.raises(ValueError, match=f"{first['scene']} ramp i0 tap {first['tap']} has no"):
        cost_per_gamma.cost_table(tables["timings"], taps)
    with pytest.raises(ValueError, match=r"timings\.parquet: no such table"):
        cost_per_gamma.draw(taps=taps, out=tmp_path / "c", timings=tmp_path / "timings.parquet")
