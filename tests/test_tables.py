"""Out-of-core tables equal the in-memory ones: `tapcolumn tables` reads one chain at a time and
streams the taps into partitioned datasets; the rows, the steps and the timings are those of
`tables.assemble`, byte-identical on a rerun, and each figure read through `tapcolumn figure`
(only its columns and rows) draws the same file as from the whole in-memory table."""

from __future__ import annotations

import shutil
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import synthetic as syn
import yaml

from analysis import steps as steps_analysis
from analysis.figures import figure_reads
from tapcolumn import cli, layout, tables
from tapcolumn import config as cfg
from tapcolumn.errors import TapcolumnError

REPO = Path(__file__).resolve().parent.parent
STUDY = {
    "run": "oocore",
    "engine": "liggghts",
    "preset": "fast",
    "scenes": [{"H": 1.48, "mu": 0.5}, {"H": 1.48, "mu": 1.0e-5}]
    + [{"H": 1.846, "mu": 0.5}, {"H": 1.846, "mu": 1.0e-5}],
    "protocol": {
        "gamma_max": 14.0,
        "gamma_min": 2.0,
        "gamma_step": 4.0,
        "taps_per_step": 9,
        "taps_averaged": 4,
        "cycles": 2,
        "instances": 3,
        "seed": 1,
        "taps_per_job": 25,  # segments that start and end inside Gamma steps
    },
    # steady-G2 and steady-G2.5: a kind that is a prefix of another, ordered as pandas orders it
    "steady": {"widths": [1.846], "gammas": [2.0, 2.5, 14.4], "taps": 60, "transient": 5},
}


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> dict:
    work = tmp_path_factory.mktemp("tables")
    path = work / "config.yaml"
    path.write_text(yaml.safe_dump(STUDY))
    config = cfg.load(path)
    results = work / "results" / "oocore"
    n = syn.write_segment_tables(config, results)
    out = {name: layout.table(results, name) for name in layout.TABLES}
    argv = ["tables", "--config", str(path), "--results", str(results)]
    argv += ["--taps", str(out["taps"]), "--lists", str(out["taps_lists"])]
    argv += ["--steps", str(out["steps"]), "--timings", str(out["timings"])]
    assert cli.main(argv) == 0
    memory = tables.assemble(config, layout.segment_tables(config, results))
    return {
        "config": config,
        "path": path,
        "results": results,
        "out": out,
        "n": n,
        "argv": argv,
        "memory": dict(zip(("taps", "steps", "timings"), memory, strict=True)),
    }


def test_datasets_hold_the_in_memory_taps(study):
    taps = study["memory"]["taps"]
    assert len(taps) == study["n"] > 0
    both = tables.read_taps(study["out"]["taps"], lists=study["out"]["taps_lists"])
    assert sorted(both.columns) == sorted(taps.columns)
    # the same rows in the same order, column types included (arrow equality is exact)
    ours = pa.Table.from_pandas(both[list(taps.columns)], preserve_index=False)
    assert ours.equals(pa.Table.from_pandas(taps, preserve_index=False))
    scalars = tables.table_schema(study["out"]["taps"])
    assert not any(tables.is_list_type(f.type) for f in scalars)
    lists = tables.table_schema(study["out"]["taps_lists"])
    assert [f.name for f in lists if tables.is_list_type(f.type)] == ["heights", "xs"]


def test_steps_and_timings_equal_the_in_memory_ones(study):
    steps = pd.read_parquet(study["out"]["steps"])
    pd.testing.assert_frame_equal(steps, study["memory"]["steps"], check_exact=True)
    # Gamma 14, 10, 6, 2 down and up, 2 cycles: 16 steps per chain, 4 scenes x 3 instances
    assert len(steps) == 16 * 4 * 3
    assert (steps["n"] == STUDY["protocol"]["taps_averaged"]).all()
    timings = pd.read_parquet(study["out"]["timings"])
    pd.testing.assert_frame_equal(timings, study["memory"]["timings"].reset_index(drop=True))


def test_one_file_per_partition_one_row_group_per_chain(study):
    root = study["out"]["taps"]
    files = tables.table_files(root)
    parts = [f.relative_to(root).parts[:-1] for f in files]
    chains = tables.chain_tables(study["config"], study["results"])
    assert parts == list(dict.fromkeys((c.protocol, c.scene, c.kind) for c in chains))
    kinds = [p[2] for p in parts if p[0] == "steady"][:3]
    assert kinds == ["steady-G14.4", "steady-G2", "steady-G2.5"]  # pandas' string order
    for f in files:
        assert pq.ParquetFile(f).num_row_groups == STUDY["protocol"]["instances"]
    fields = pq.read_schema(files[0])
    assert fields.field("phi").metadata[b"description"].startswith(b"Packing fraction")


def test_rerun_gives_byte_identical_files(study, tmp_path):
    out = {name: tmp_path / f"{name}.parquet" for name in layout.TABLES}
    argv = list(study["argv"])
    for name, flag in (("taps", "--taps"), ("taps_lists", "--lists")):
        argv[argv.index(flag) + 1] = str(out[name])
    argv[argv.index("--steps") + 1] = str(out["steps"])
    argv[argv.index("--timings") + 1] = str(out["timings"])
    assert cli.main(argv) == 0
    for name in ("taps", "taps_lists", "steps"):
        first, second = study["out"][name], out[name]
        assert tables.data_digest(first) == tables.data_digest(second)
        files = tables.table_files(first)
        again = tables.table_files(second)
        rel = [f.relative_to(first) if first.is_dir() else f.name for f in files]
        assert rel == [f.relative_to(second) if second.is_dir() else f.name for f in again]
        assert [f.read_bytes() for f in files] == [f.read_bytes() for f in again]
    assert cli.main(["compare-tables", str(study["out"]["taps"]), str(out["taps"])]) == 0
    # a changed value is a different digest
    steps = pd.read_parquet(out["steps"])
    steps.loc[0, "phi_mean"] += 1e-12
    tables.write_table_atomic(steps, out["steps"], "steps")
    assert cli.main(["compare-tables", str(study["out"]["steps"]), str(out["steps"])]) != 0


def test_readers_open_only_the_partitions_that_can_match(study, tmp_path):
    copy = tmp_path / "taps.parquet"
    shutil.copytree(study["out"]["taps"], copy)
    for f in (copy / "ramp").rglob("*.parquet"):
        f.write_bytes(b"not parquet")  # opened, it would fail
    steady = tables.read_taps(copy, ["scene", "kind", "tap", "V"], {"protocol": "steady"})
    taps = study["memory"]["taps"]
    want = taps.loc[taps.protocol == "steady", ["scene", "kind", "tap", "V"]]
    pd.testing.assert_frame_equal(steady, want.reset_index(drop=True))
    with pytest.raises(TapcolumnError, match="not a readable parquet table"):
        tables.read_taps(copy, ["tap"], {"protocol": "ramp"})
    with pytest.raises(TapcolumnError, match="no column 'nope'"):
        tables.read_taps(study["out"]["taps"], ["nope"])


def test_a_damaged_segment_names_its_file_and_keeps_the_tables(study, tmp_path):
    results = tmp_path / "results"
    shutil.copytree(study["results"] / "chains", results / "chains")
    seg = next((results / "chains").rglob("seg1/taps.parquet"))
    seg.write_bytes(seg.read_bytes()[:100])
    out = {name: tmp_path / f"{name}.parquet" for name in layout.TABLES}
    shutil.copytree(study["out"]["taps"], out["taps"])
    chains = tables.chain_tables(study["config"], results)
    with pytest.raises(TapcolumnError, match=f"{seg}: not a readable parquet table"):
        tables.write_run_tables(
            study["config"],
            chains,
            taps=out["taps"],
            lists=out["taps_lists"],
            steps=out["steps"],
            timings=out["timings"],
        )
    assert tables.data_digest(out["taps"]) == tables.data_digest(study["out"]["taps"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results", "taps.parquet"]


FIGURES = ("fig1_columns", "fig3_phi_gamma", "fig5_histograms", "fig6_fluctuations", "flat_measure")


@pytest.mark.parametrize("name", FIGURES)
def test_a_figure_from_the_datasets_is_the_figure_from_the_whole_table(study, name, tmp_path):
    options = {"fig5_histograms": ["H=1.846", "transient=5"]}.get(name, [])
    out = study["out"]
    argv = ["figure", name, "--steps", str(out["steps"]), "--taps", str(out["taps"])]
    argv += [x for o in options for x in ("--option", o)]
    assert cli.main([*argv, "--out", str(tmp_path / "lazy")]) == 0
    # the reference: the whole in-memory taps table in one file, lists included
    whole = tmp_path / "whole.parquet"
    study["memory"]["taps"].to_parquet(whole)
    argv = ["figure", name, "--steps", str(out["steps"]), "--taps", str(whole)]
    argv += [x for o in options for x in ("--option", o)]
    assert cli.main([*argv, "--out", str(tmp_path / "whole")]) == 0
    for suffix in (".png", ".csv"):
        lazy, ref = tmp_path / f"lazy{suffix}", tmp_path / f"whole{suffix}"
        assert lazy.exists() == ref.exists()
        if ref.exists():
            assert lazy.read_bytes() == ref.read_bytes(), suffix
    reads = figure_reads(name, dict(o.split("=") for o in options))
    if reads.tables == ("steps",):
        assert reads.columns is None


def test_fig1_reads_the_lists_of_its_chosen_taps_only(study, monkeypatch):
    from analysis.figures import fig1_columns

    calls = []
    real = tables._read_file

    def spy(path, columns=None, filters=None):
        table = real(path, columns, filters)
        if "heights" in (columns or []):
            calls.append(len(table))
        return table

    monkeypatch.setattr(tables, "_read_file", spy)
    reads = figure_reads("fig1_columns", {})
    chosen = tables.read_taps(
        study["out"]["taps"],
        reads.columns,
        reads.rows,
        reads.reduce,
        lists=study["out"]["taps_lists"],
    )
    assert len(chosen) == 2 * 2  # a low and a high column of each width
    assert sum(calls) == len(chosen)  # list columns of those taps alone
    whole = fig1_columns.extreme_columns(study["memory"]["taps"])
    assert chosen["tap"].tolist() == whole["tap"].tolist()
    assert all((a == b).all() for a, b in zip(chosen["heights"], whole["heights"], strict=True))


def test_the_workflow_gives_each_figure_the_tables_it_reads():
    import ast
    import re

    text = (REPO / "workflow" / "rules" / "common.smk").read_text()
    block = re.search(r"^FIGURE_READS = (\{.*?^\})", text, re.S | re.M).group(1)
    inputs = ast.literal_eval(block)
    for name, given in inputs.items():
        reads = figure_reads(name, {})
        lists = reads.columns is not None and {"heights", "xs"} & set(reads.columns)
        want = [*reads.tables, *(["taps_lists"] if lists else [])]
        assert sorted(given) == sorted(want), name


def test_the_default_runs_segments_give_the_in_memory_tables(tmp_path):
    """On real engine rows, when this checkout has run the default study (`make run`)."""
    root = REPO / "results" / "default"
    if not (root / "config.yaml").is_file():
        pytest.skip("no results/default in this checkout (make run)")
    config = cfg.load(root / "config.yaml")
    segments = layout.segment_tables(config, root)
    if not all(p.exists() for p in segments):
        pytest.skip("results/default is not finished")
    taps, steps, timings = tables.assemble(config, segments)
    out = {name: tmp_path / f"{name}.parquet" for name in layout.TABLES}
    tables.write_run_tables(
        config,
        tables.chain_tables(config, root),
        taps=out["taps"],
        lists=out["taps_lists"],
        steps=out["steps"],
        timings=out["timings"],
    )
    both = tables.read_taps(out["taps"], lists=out["taps_lists"])[list(taps.columns)]
    assert pa.Table.from_pandas(both, preserve_index=False).equals(
        pa.Table.from_pandas(taps, preserve_index=False)
    )
    pd.testing.assert_frame_equal(pd.read_parquet(out["steps"]), steps, check_exact=True)
    pd.testing.assert_frame_equal(
        pd.read_parquet(out["timings"]), timings.reset_index(drop=True), check_exact=True
    )


def test_scene_instances_give_each_scene_its_own_chains_in_the_tables(tmp_path):
    """1, 2 and 3 (protocol.instances) instances in three scenes: each partition holds one row
    group per instance of its scene, the steps table that scene's chains' steps, and sigma_V^2
    (Fig. 6) counts that scene's instances, with no spread from a single one."""
    counts = {0: 1, 1: 2}  # scene index -> its own instances; scene 2 keeps protocol's 3
    raw = {**STUDY, "steady": {"widths": []}}
    raw["scenes"] = [
        {**s, "instances": counts[i]} if i in counts else s
        for i, s in enumerate(STUDY["scenes"][:3])
    ]
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(raw))
    config = cfg.load(path)
    want = {s["name"]: counts.get(i, 3) for i, s in enumerate(config["scenes"])}
    results = tmp_path / "results" / "oocore"
    n = syn.write_segment_tables(config, results)
    out = {name: tmp_path / f"{name}.parquet" for name in layout.TABLES}
    written = tables.write_run_tables(
        config,
        tables.chain_tables(config, results),
        taps=out["taps"],
        lists=out["taps_lists"],
        steps=out["steps"],
        timings=out["timings"],
    )
    # 4 Gamma values down and up, 2 cycles, 9 taps per step: 144 taps per chain
    assert written.taps == n == 144 * sum(want.values()) and written.chains == 6
    for f in tables.table_files(out["taps"]):
        scene = f.relative_to(out["taps"]).parts[1]
        assert pq.ParquetFile(f).num_row_groups == want[scene], f
    steps = pd.read_parquet(out["steps"])
    per_scene = steps.groupby("scene", observed=True)["instance"].agg(["nunique", "size"])
    assert per_scene["nunique"].to_dict() == want
    assert per_scene["size"].to_dict() == {k: 16 * v for k, v in want.items()}
    fluct = steps_analysis.fluctuations(steps)
    by_scene = fluct.groupby("scene", observed=True)
    assert by_scene["instances"].unique().map(list).to_dict() == {k: [v] for k, v in want.items()}
    single = fluct.loc[fluct["instances"] == 1, "V_var_std"]
    assert len(single) > 0 and single.isna().all()
    assert fluct.loc[fluct["instances"] > 1, "V_var_std"].notna().all()
