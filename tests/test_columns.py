"""The data dictionary (tapcolumn/columns.py) describes every column the workflow writes, its
descriptions hold on real engine output, and the generated pages (docs/data.md, config/README.md)
are current."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import yaml
from synthetic import synthetic_taps

from analysis import steps as step_stats
from tapcolumn import cli, columns, schema_doc
from tapcolumn import tables as tc_tables

REPO = Path(__file__).resolve().parent.parent
SCENE = "H1.846_N24_mu0.5"
# one frictional chain: Gamma = 5 down and up, two taps per step, one engine segment
CONFIG = {
    "run": "columns",
    "preset": "fast",
    "scenes": [{"H": 1.846, "mu": 0.5}],
    "protocol": {
        "gamma_max": 5.0,
        "gamma_min": 5.0,
        "gamma_step": 1.0,
        "taps_per_step": 2,
        "taps_averaged": 2,
        "cycles": 1,
        "instances": 1,
        "seed": 1,
        "taps_per_job": 10,
    },
}


@pytest.fixture(scope="module")
def tables(tmp_path_factory) -> dict[str, Path]:
    """taps(_lists)/steps/timings.parquet of a real one-chain study, through the workflow's
    commands (the taps two datasets: scalar and list columns)."""
    work = tmp_path_factory.mktemp("columns")
    config = work / "config.yaml"
    config.write_text(yaml.safe_dump(CONFIG))
    results = work / "results" / "columns"
    seg = results / "chains" / SCENE / "ramp" / "i0" / "seg0"
    chain = ["--config", str(config), "--scene", SCENE, "--kind", "ramp"]
    chain += ["--instance", "0", "--segment", "0"]
    assert cli.main(["segment", *chain, "--out", str(seg)]) == 0
    out = {name: results / f"{name}.parquet" for name in ("taps", "taps_lists", "steps", "timings")}
    args = ["tables", "--config", str(config), "--results", str(results)]
    flags = {"taps_lists": "--lists"}
    args += [x for name, path in out.items() for x in (flags.get(name, f"--{name}"), str(path))]
    assert cli.main(args) == 0
    return out


@pytest.mark.engine
def test_every_column_of_the_workflow_tables_is_documented(tables):
    for name in ("taps", "steps", "timings"):
        written = tc_tables.table_schema(tables[name]).names
        if name == "taps":  # the list columns live in their own dataset
            written += [
                c for c in tc_tables.table_schema(tables["taps_lists"]).names if c not in written
            ]
        documented = list(columns.table_columns(name))
        assert columns.undocumented(written, name) == [], f"{name}: document them"
        assert sorted(documented) == sorted(written), f"{name}: dictionary lists absent columns"


@pytest.mark.engine
def test_every_column_of_tapcolumn_tap_is_documented(tmp_path):
    out = tmp_path / "tap"
    argv = ["tap", "--H", "1.846", "--N", "24", "--mu", "0.5", "--gamma", "5", "--taps", "1"]
    assert cli.main([*argv, "--out", str(out)]) == 0
    written = pq.read_schema(out / "taps.parquet").names
    # a segment's rows before `tapcolumn tables` splits off the engine time
    assert [c for c in written if c not in columns.TAPS and c not in columns.TIMINGS] == []


@pytest.mark.engine
def test_the_descriptions_hold_on_engine_output(tables):
    taps = tc_tables.read_taps(tables["taps"], lists=tables["taps_lists"])
    assert len(taps) == 4  # Gamma = 5 down and up, two taps each
    # phi = N (pi/4) / V, rigid by default, for both volumes
    for suffix in ("", "_measured", "_rigid"):
        phi = taps.N * math.pi / 4 / taps[f"V{suffix}"]
        np.testing.assert_allclose(taps[f"phi{suffix}"], phi, rtol=1e-12)
    np.testing.assert_array_equal(taps.V, taps.V_rigid)
    # V_measured = H (1 + y_top - y_bottom); overlaps make it smaller than V_rigid
    top_minus_bottom = taps.heights.map(lambda y: max(y) - min(y))
    np.testing.assert_allclose(taps.V_measured, taps.H * (1 + top_minus_bottom), rtol=1e-12)
    assert (taps.V_measured < taps.V_rigid).all()
    assert (taps.gap_code.str.len() == taps.N - 1).all()
    assert (taps.on_model == ~taps.gap_code.str.contains("x")).all()
    assert (taps.heights.map(len) == taps.N).all() and (taps["xs"].map(len) == taps.N).all()
    # disk centres lie inside the channel: 1/2 from each wall up to the settled overlap
    for xs, h, ov in zip(taps["xs"], taps.H, taps.wall_overlap, strict=True):
        assert 0.5 - ov - 1e-9 <= min(xs) and max(xs) <= h - 0.5 + ov + 1e-9
    assert ((taps.cycle == 0) & (taps.segment == 0) & (taps.protocol == "ramp")).all()
    assert taps.direction.tolist() == ["down", "down", "up", "up"]
    assert (taps.gamma == taps.gamma_nominal).all()  # no jitter configured
    assert taps.max_overlap.isna().all()  # no overlap monitor in the workflow
    assert (taps.settle_time > 0).all() and (taps.steps > 0).all()
    steps = pd.read_parquet(tables["steps"])
    assert steps.n.tolist() == [2, 2]
    np.testing.assert_allclose(steps.V_var, taps.groupby("step").V.var(ddof=1), rtol=1e-12)
    timings = pd.read_parquet(tables["timings"])
    assert (timings.cpu_seconds > 0).all()
    assert timings.steps.tolist() == taps.steps.tolist()


@pytest.mark.engine
def test_field_metadata_of_real_tables_round_trips_through_parquet(tables, tmp_path):
    for key, path in tables.items():
        name = "taps" if key == "taps_lists" else key
        table = columns.with_field_metadata(pq.read_table(path), name)
        pq.write_table(table, tmp_path / f"{name}.parquet")
        back = pq.read_table(tmp_path / f"{name}.parquet")
        assert back.equals(table)
        for field in back.schema:
            col = columns.table_columns(name)[field.name]
            assert field.metadata[b"unit"].decode() == col.unit
            assert field.metadata[b"description"].decode() == col.description


def test_aggregate_steps_columns_are_the_dictionary():
    taps = synthetic_taps(widths=(1.846,), instances=1, cycles=1, taps_per_step=4)
    steps = step_stats.aggregate_steps(taps, taps_averaged=3)
    assert list(steps.columns) == list(columns.STEPS)


def test_field_metadata_round_trips_through_parquet(tmp_path):
    taps = synthetic_taps(widths=(1.846,), instances=1, cycles=1, taps_per_step=4)
    steps = step_stats.aggregate_steps(taps, taps_averaged=3)
    table = columns.with_field_metadata(pa.Table.from_pandas(steps, preserve_index=False), "steps")
    pq.write_table(table, tmp_path / "steps.parquet")
    schema = pq.read_schema(tmp_path / "steps.parquet")
    assert schema.field("V_var").metadata[b"unit"] == b"sigma^4"
    assert schema.field("phi_mean").metadata[b"unit"] == b""
    assert schema.field("n_distinct").metadata[b"description"].startswith(b"Distinct packings")
    # the pandas metadata survives, so the table reads back as the same frame
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "steps.parquet"), steps)


def test_an_undocumented_column_is_refused_by_name():
    table = pa.table({"tap": [0], "gamma": [5.0], "mystery": [1.0]})
    with pytest.raises(ValueError, match="timings.parquet: column.s. 'mystery' missing"):
        columns.with_field_metadata(table, "timings.parquet")
    with pytest.raises(ValueError, match="table 'tapz' is not documented"):
        columns.table_columns("tapz")


def test_units_follow_the_reduced_units():
    every = {**columns.TAPS, **columns.STEPS, **columns.TIMINGS}
    assert {c.unit for c in every.values()} <= {
        "",
        "sigma",
        "sigma^2",
        "sigma^4",
        "sqrt(sigma/g)",
        "M g sigma",
        "CPU s",
    }
    for name, col in every.items():
        if name.startswith("V_var"):
            assert col.unit == "sigma^4"
        elif name.startswith("V"):
            assert col.unit == "sigma^2", name
        elif name.startswith("phi"):
            assert col.unit == "", name


def test_data_page_is_generated_from_the_dictionary():
    assert (REPO / "docs" / "data.md").read_text() == columns.page(), (
        "regenerate: python -m tapcolumn.columns > docs/data.md"
    )


def test_config_readme_is_generated_from_the_schema():
    assert (REPO / "config" / "README.md").read_text() == schema_doc.markdown(), (
        "regenerate: python -m tapcolumn.schema_doc > config/README.md"
    )


def test_config_readme_lists_every_schema_key():
    text = (REPO / "config" / "README.md").read_text()
    schema = yaml.safe_load((REPO / "workflow" / "schemas" / "config.schema.yaml").read_text())
    for section, node in schema["properties"].items():
        assert f"| `{section}` |" in text
        for key in node.get("properties", {}):
            assert f"| `{section}.{key}` |" in text
    for key in schema["$defs"]["scene"]["properties"]:
        assert f"| `scenes[].{key}` |" in text
    for key in schema["$defs"]["preset"]["properties"]:
        assert f"| `presets.<name>.{key}` |" in text
