"""The Snakemake workflow end to end on the smoke config: tables, resume after a kill, bad dumps,
and figures rebuilt from stored tables without any engine."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
import yaml

from tapcolumn import config as cfg
from tapcolumn import layout, tables

REPO = Path(__file__).resolve().parent.parent
BIN = Path(sys.executable).parent
SMOKE = REPO / "config" / "smoke.yaml"
RESULTS = "results/smoke"
LISTS = f"{RESULTS}/taps_lists.parquet"
LIST_COLUMNS = ["heights", "xs"]
pytestmark = pytest.mark.workflow


def snakemake_cmd(workdir: Path, *args: str, config: Path = SMOKE) -> list[str]:
    return [
        str(BIN / "snakemake"),
        "--snakefile",
        str(REPO / "Snakefile"),
        "--directory",
        str(workdir),
        "--configfile",
        str(config),
        "--cores",
        "2",
        "--rerun-incomplete",
        *args,
    ]


def env_with(path_first: Path | None = None) -> dict[str, str]:
    env = dict(os.environ)
    parts = ([str(path_first)] if path_first else []) + [str(BIN), env.get("PATH", "")]
    env["PATH"] = os.pathsep.join(parts)
    return env


def snakemake(workdir: Path, *args: str, config: Path = SMOKE, env=None, check=True):
    proc = subprocess.run(
        snakemake_cmd(workdir, *args, config=config),
        capture_output=True,
        text=True,
        env=env or env_with(),
        timeout=900,
    )
    if check and proc.returncode != 0:
        raise AssertionError(f"snakemake failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return proc


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory) -> Path:
    """One uninterrupted run of the smoke config (all tables and figures)."""
    workdir = tmp_path_factory.mktemp("smoke")
    snakemake(workdir)
    return workdir


@pytest.mark.parametrize(
    "config",
    ["config.yaml", "config/smoke.yaml", "config/paper.yaml", "config/reproduction.yaml"],
)
def test_dry_run_resolves_the_dag(tmp_path, config):
    proc = snakemake(tmp_path, "-n", "--quiet", "rules", config=REPO / config)
    assert "simulate_segment" in proc.stdout + proc.stderr


def test_smoke_tables_have_the_protocol(smoke_run):
    taps = tables.read_taps(smoke_run / RESULTS / "taps.parquet")
    steps = pd.read_parquet(smoke_run / RESULTS / "steps.parquet")
    ramp = taps[taps.protocol == "ramp"]
    # 10 -> 6 -> 2 and back: 6 steps x 3 taps, for each of the 2 scenes
    assert len(ramp) == 2 * 6 * 3
    for _, chain in ramp.groupby("scene"):
        per_step = chain.groupby("step").gamma_nominal.first().tolist()
        assert per_step == [10.0, 6.0, 2.0, 2.0, 6.0, 10.0]
        assert chain.tap.tolist() == list(range(18))
    steady = taps[taps.protocol == "steady"]
    assert len(steady) == 2 * (1 + 6)
    assert len(steps) == 2 * 6
    assert set(steps.n) == {2}
    assert taps.phi.between(0.5, 0.85).all()
    assert (taps.order_ok).all()
    assert "cpu_seconds" not in taps.columns  # engine time lives in timings.parquet


def test_kill_and_resume_gives_the_uninterrupted_tables(smoke_run, tmp_path):
    target = f"{RESULTS}/taps.parquet"
    second = tmp_path / "chains"
    proc = subprocess.Popen(
        snakemake_cmd(tmp_path, target),
        env=env_with(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    first_segment = tmp_path / RESULTS / "chains/H1.846_N24_mu0.5/ramp/i0/seg0/taps.parquet"
    deadline = time.monotonic() + 300
    while not first_segment.exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)
    assert first_segment.exists(), "first segment never finished"
    os.killpg(proc.pid, signal.SIGKILL)  # like a lost node: no cleanup at all
    proc.wait()
    assert not (tmp_path / target).exists(), "run finished before the kill; nothing was tested"
    del second
    # a SIGKILLed Snakemake leaves its lock behind; the user's one extra step is --unlock
    snakemake(tmp_path, "--unlock", target)
    snakemake(tmp_path, target)
    resumed = tables.read_taps(tmp_path / target, lists=tmp_path / LISTS)
    reference = tables.read_taps(smoke_run / target, lists=smoke_run / LISTS)
    pd.testing.assert_frame_equal(
        resumed.drop(columns=LIST_COLUMNS), reference.drop(columns=LIST_COLUMNS)
    )
    for col in LIST_COLUMNS:
        assert all((a == b).all() for a, b in zip(resumed[col], reference[col], strict=True))


def dataset_bytes(path: Path) -> dict[str, bytes]:
    """Every file of a table dataset by its path in it: equal dicts, byte-identical datasets."""
    return {str(f.relative_to(path)): f.read_bytes() for f in tables.table_files(path)}


def test_same_config_and_seed_give_byte_identical_taps(smoke_run, tmp_path):
    snakemake(tmp_path, f"{RESULTS}/taps.parquet")
    for name in ("taps.parquet", "taps_lists.parquet"):
        first = dataset_bytes(smoke_run / RESULTS / name)
        assert len(first) == 4  # 2 scenes x (ramp, steady-G5): one file per partition
        assert dataset_bytes(tmp_path / RESULTS / name) == first


def test_damaged_segment_table_fails_the_tables_rule_and_loses_no_segment(smoke_run, tmp_path):
    """Rows are computed once, by the job that ran the segment. A segment table damaged later
    stops the tables rule with one line naming it; every other segment and the figures stay,
    and re-running only the damaged segment gives the original tables back, byte for byte."""
    work = tmp_path / "w"
    shutil.copytree(smoke_run, work, symlinks=True)
    taps_before = dataset_bytes(work / RESULTS / "taps.parquet")
    chains = work / RESULTS / "chains"
    others = {p: p.read_bytes() for p in chains.rglob("*") if p.is_file() and "seg1" not in str(p)}
    seg = chains / "H1.846_N24_mu1e-05/ramp/i0/seg1/taps.parquet"
    data = seg.read_bytes()
    seg.write_bytes(data[: len(data) // 2])  # truncated, newer than the tables
    proc = snakemake(work, f"{RESULTS}/taps.parquet", check=False)
    assert proc.returncode != 0
    log = (work / RESULTS / "logs/tables.log").read_text().strip().splitlines()
    assert "seg1/taps.parquet: not a readable parquet table" in log[-1], log
    assert all(p.read_bytes() == b for p, b in others.items())
    assert (work / RESULTS / "figures" / "fig3_phi_gamma.png").exists()
    seg.unlink()  # the one damaged result is run again, nothing else
    assert planned_segments(work, SMOKE) == [
        "scene=H1.846_N24_mu1e-05, kind=ramp, instance=0, segment=1"
    ]
    snakemake(work, f"{RESULTS}/taps.parquet")
    assert dataset_bytes(work / RESULTS / "taps.parquet") == taps_before


def planned_segments(workdir: Path, config: Path, *args: str) -> list[str]:
    """The (scene, kind, instance, segment) of every simulate job a dry run plans."""
    proc = snakemake(workdir, "-n", *args, config=config)
    jobs, current = [], None
    for line in proc.stdout.splitlines():
        line = line.strip()
        if line.startswith("rule "):
            current = line.removeprefix("rule ").rstrip(":")
        elif line.startswith("wildcards:") and current == "simulate_segment":
            jobs.append(line.removeprefix("wildcards:").strip())
    return jobs


def test_a_piece_of_the_reproduction_plans_only_its_widths_segments(tmp_path):
    """only_widths=1.28 plans the H = 1.28 chains of config/reproduction.yaml, every segment of
    them and nothing else: its 2 scenes' instances x 16 segments; only_mu narrows it further."""
    reproduction = REPO / "config" / "reproduction.yaml"
    instances = {
        (s["H"], s["mu"]): s["instances"]
        for s in yaml.safe_load(reproduction.read_text())["scenes"]
    }
    jobs = planned_segments(tmp_path, reproduction, "tables", "--config", "only_widths=1.28")
    assert len(jobs) == (instances[1.28, 0.5] + instances[1.28, 1e-5]) * 16, len(jobs)
    assert all("scene=H1.28_N17_mu" in j for j in jobs), jobs
    bad = snakemake(tmp_path, "-n", "--config", "only_widths=1.5", config=reproduction, check=False)
    assert bad.returncode != 0
    assert "only_widths=1.5: no scene of the config has that H" in bad.stdout + bad.stderr
    # one friction of one width: that scene's chains (instances) only, as the whole study's
    jobs = planned_segments(
        tmp_path, reproduction, "tables", "--config", "only_widths=1.78", "only_mu=0.5"
    )
    assert len(jobs) == instances[1.78, 0.5] * 16, len(jobs)
    assert all("scene=H1.78_N22_mu0.5," in j for j in jobs), jobs[:3]
    # a piece of its instances (a session's share of a long scene): those chains only
    jobs = planned_segments(
        tmp_path,
        reproduction,
        "tables",
        "--config",
        "only_widths=1.78",
        "only_mu=0.5",
        "only_instances=3-5",
    )
    assert len(jobs) == 3 * 16, len(jobs)
    assert {j.split("instance=")[1].split(",")[0] for j in jobs} == {"3", "4", "5"}, jobs[:3]
    bad = snakemake(
        tmp_path, "-n", "--config", "only_instances=99", config=reproduction, check=False
    )
    assert "only_instances=[99]: no chain of the config has those instances" in (
        bad.stdout + bad.stderr
    )


def test_make_reproduction_piece_runs_and_stores_group_by_group():
    """`make reproduction-piece INSTANCES=0-4 GROUP=2` tables and stores instances 0-1, 2-3 and
    4 one after the other (a stop loses at most one group); ENGINE=box2d goes to the Box2D run
    and copy; GROUP without a range, or not a whole number, stops before anything runs."""

    def piece(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run(
            ["make", "-s", "reproduction-piece", "SNAKEMAKE=echo", "TAPCOLUMN=echo", *args],
            cwd=REPO,
            capture_output=True,
            text=True,
        )

    done = piece("WIDTH=1.846", "MU=0.5", "INSTANCES=0-4", "GROUP=2")
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert len(lines) == 6, lines
    for k, group in enumerate(["0-1", "2-3", "4-4"]):
        table, store = lines[2 * k], lines[2 * k + 1]
        assert table.startswith("tables ") and table.endswith(
            f"engine=liggghts run=reproduction only_widths=1.846 only_mu=0.5 only_instances={group}"
        ), table
        assert store == "store-tables --results results/reproduction --data data/reproduction"
    box2d = piece("WIDTH=1.28", "ENGINE=box2d").stdout.splitlines()
    assert box2d[0].endswith("engine=box2d run=reproduction_box2d only_widths=1.28"), box2d
    assert box2d[1].endswith("--results results/reproduction_box2d --data data/reproduction_box2d")
    for args, message in [
        (("INSTANCES=3", "GROUP=2"), "GROUP=2 needs INSTANCES=a-b (INSTANCES=3)"),
        (("INSTANCES=0-3", "GROUP=0"), "GROUP=0: not a whole number >= 1"),
    ]:
        bad = piece(*args)
        assert bad.returncode != 0 and message in bad.stderr and not bad.stdout, bad


def test_a_configfile_study_is_that_file_plus_the_defaults(tmp_path):
    """The default config with its `steady` section removed plans no steady chain: keys a
    --configfile omits come from the schema's defaults, never from config.yaml."""
    text = (REPO / "config.yaml").read_text()
    config = tmp_path / "no_steady.yaml"
    config.write_text(text[: text.index("\nsteady:")] + "\n")
    jobs = planned_segments(tmp_path, config)
    study = cfg.load(config)
    assert study["steady"]["widths"] == []
    assert len(jobs) == len(layout.segment_tables(study, Path("results") / "default"))
    assert len(jobs) == len(study["scenes"]) and not any("steady-G" in j for j in jobs), jobs


def test_scene_instances_plan_exactly_that_scenes_chains(tmp_path):
    """The smoke study with 3 instances of its frictionless scene: a dry run plans its ramp
    (2 segments) and steady (1) chains for instances 0-2, and the frictional scene's for
    instance 0 only (protocol.instances = 1), nothing else."""
    config = tmp_path / "smoke_instances.yaml"
    config.write_text(
        SMOKE.read_text().replace(
            "- {H: 1.846, mu: 1.0e-5}", "- {H: 1.846, mu: 1.0e-5, instances: 3}"
        )
    )
    assert config.read_text() != SMOKE.read_text()
    jobs = planned_segments(tmp_path, config)
    want = [
        f"scene={scene}, kind={kind}, instance={i}, segment={s}"
        for scene, instances in (("H1.846_N24_mu0.5", 1), ("H1.846_N24_mu1e-05", 3))
        for kind, segments in (("ramp", 2), ("steady-G5", 1))
        for i in range(instances)
        for s in range(segments)
    ]
    assert sorted(jobs) == sorted(want), jobs
    assert len(want) == 1 * 3 + 3 * 3


def test_editing_a_scene_reruns_only_that_scenes_segments(smoke_run, tmp_path):
    """Under the same run name, a changed scene parameter re-runs that scene's segments (its
    share of the config is their input); the other scene's finished segments stay."""
    work = tmp_path / "w"
    shutil.copytree(smoke_run, work, symlinks=True)
    assert planned_segments(work, SMOKE) == []  # a finished run plans nothing
    edited = tmp_path / "smoke_edited.yaml"
    edited.write_text(
        SMOKE.read_text().replace("- {H: 1.846, mu: 1.0e-5}", "- {H: 1.846, mu: 1.0e-5, N: 23}")
    )
    assert edited.read_text() != SMOKE.read_text()
    jobs = planned_segments(work, edited)
    assert jobs and all("scene=H1.846_N23_mu1e-05" in j for j in jobs), jobs
    edited.write_text(
        SMOKE.read_text().replace(
            "- {H: 1.846, mu: 1.0e-5}", "- {H: 1.846, mu: 1.0e-5, restitution: 0.06}"
        )
    )
    jobs = planned_segments(work, edited)
    frictionless = [j for j in jobs if "scene=H1.846_N24_mu1e-05" in j]
    assert jobs and frictionless == jobs, jobs
    # both of its chains (ramp: 2 segments, steady: 1), from their first segment on
    assert len(jobs) == 3, jobs


@pytest.mark.parametrize("layout_of", ["datasets", "one file", "compact copy"])
def test_figures_from_stored_tables_start_no_engine(smoke_run, tmp_path, layout_of):
    """Stored tables as the tables rule writes them, as one taps file with its list columns
    inside (the format before the datasets), or as the compact copy `tapcolumn store-tables`
    keeps in the data folder (Fig. 1's lists only, read through `from_tables=<dir>` as
    `make paper` does): every figure again, the same bytes, no engine."""
    stored = tmp_path / "stored"
    (stored / RESULTS).mkdir(parents=True)
    from_tables = "from_tables=true"
    if layout_of == "compact copy":
        copy = tmp_path / "data" / "smoke"
        subprocess.run(
            [str(BIN / "tapcolumn"), "store-tables", "--results", str(smoke_run / RESULTS)]
            + ["--data", str(copy)],
            check=True,
            capture_output=True,
        )
        every = tables.read_taps(copy / "taps.parquet", columns=["scene", "tap"])
        lists = tables.read_taps(copy / "taps_lists.parquet")
        # each scene's lowest and highest phi (Fig. 1 draws those of each width among them)
        assert 0 < len(lists) <= 2 * every.scene.nunique() < len(every)
        from_tables = f"from_tables={copy}"
    else:
        # timings too: the figure cost_per_gamma is drawn from it (without it, it is left out)
        for name in ("steps.parquet", "timings.parquet"):
            shutil.copy2(smoke_run / RESULTS / name, stored / RESULTS / name)
    if layout_of == "datasets":
        for name in ("taps.parquet", "taps_lists.parquet"):
            shutil.copytree(smoke_run / RESULTS / name, stored / RESULTS / name)
    elif layout_of == "one file":
        whole = tables.read_taps(smoke_run / RESULTS / "taps.parquet", lists=smoke_run / LISTS)
        whole.to_parquet(stored / RESULTS / "taps.parquet")
    trap = tmp_path / "trap"
    trap.mkdir()
    marker = tmp_path / "engine-started"
    for engine in ("liggghts", "lmp"):
        stub = trap / engine
        stub.write_text(f"#!/bin/sh\ntouch {marker}\nexit 1\n")
        stub.chmod(0o755)
    targets = ["paper"] if layout_of == "compact copy" else ["figures"]  # paper: figures, claims
    snakemake(stored, *targets, "--config", from_tables, env=env_with(trap))
    assert not marker.exists()
    for png in (smoke_run / RESULTS / "figures").glob("*.png"):
        rebuilt = stored / RESULTS / "figures" / png.name
        assert rebuilt.read_bytes() == png.read_bytes(), png.name
    if layout_of == "compact copy":
        # the compact copy answers the paper's claims exactly as the run's own tables do
        own = tmp_path / "own" / "claims"
        subprocess.run(
            [
                str(BIN / "tapcolumn"),
                "claims",
                "--steps",
                str(smoke_run / RESULTS / "steps.parquet"),
            ]
            + ["--taps", str(smoke_run / RESULTS / "taps.parquet"), "--out", str(own)],
            check=True,
            capture_output=True,
        )
        claims = pd.read_csv(stored / RESULTS / "claims.csv")
        pd.testing.assert_frame_equal(claims, pd.read_csv(own.with_suffix(".csv")))
        assert set(claims[claims.claim == "phi_minimum"].scene) == {
            "H1.846_N24_mu0.5",
            "H1.846_N24_mu1e-05",
        }


def test_tables_carry_the_data_dictionary(smoke_run):
    """Every column of the three tables has its unit and description as parquet field
    metadata, and compare-tables sees the same data once that metadata is set aside."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from tapcolumn import columns

    for name in ("taps", "taps_lists", "steps", "timings"):
        path = smoke_run / RESULTS / f"{name}.parquet"
        known = columns.table_columns("taps" if name == "taps_lists" else name)
        for f in tables.table_files(path):
            for field in pq.read_schema(f):
                assert field.metadata[b"unit"].decode() == known[field.name].unit, field.name
                assert field.metadata[b"description"].decode() == known[field.name].description
        bare = tables.data_bytes(path)
        if path.is_file():
            assert bare != path.read_bytes()  # the metadata is in the file
        frame = tables.read_table(path)
        back = pq.read_table(__import__("io").BytesIO(bare))
        assert all(f.metadata is None for f in back.schema)
        assert back.equals(pa.Table.from_pandas(frame, preserve_index=False))
        assert tables.data_digest(path) == tables.data_digest(path)


def test_rules_run_without_the_venv_on_path(tmp_path):
    """.venv/bin/snakemake with a PATH that lacks the venv (no activated environment): the
    rules call this Snakemake's own Python, so a job runs and draws its figure."""
    env = {**os.environ, "PATH": "/usr/bin:/bin"}
    target = f"{RESULTS}/figures/fig2_analytic.png"
    proc = subprocess.run(
        snakemake_cmd(tmp_path, target), capture_output=True, text=True, env=env, timeout=600
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert (tmp_path / target).stat().st_size > 10_000
