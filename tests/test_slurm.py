"""Cluster submission through a real single-node SLURM (issue 9).

Workflows run through ``--executor slurm`` with the project's SLURM profile
(workflow/profiles/slurm) against the harness in tests/slurm_cluster.py: first a tiny
Snakefile (the plumbing), then the project workflow on config/smoke.yaml (engine segments
and tables as SLURM jobs), each compared with a local run of the same workflow; last, a segment
whose engine crashes on its first attempt only, retried by the profile with attempt-scaled
resources, giving the rows of a run without the fault.
"""

from __future__ import annotations

import re
import shutil
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pandas as pd
import pytest
import yaml
from slurm_cluster import SlurmCluster, run_snakemake

from tapcolumn import config as cfg
from tapcolumn import tables
from tapcolumn.resources import SegmentCosts

REPO = Path(__file__).resolve().parents[1]
SLURM_PROFILE = REPO / "workflow" / "profiles" / "slurm"
# Test-only overrides on top of the profile: poll every few seconds instead of the
# plugin's 40 s, and keep the SLURM logs of successful jobs as evidence.
SLURM_TEST_ARGS = (
    "--slurm-init-seconds-before-status-checks",
    "2",
    "--slurm-keep-successful-logs",
)
# seconds per snakemake invocation; a hang fails the test (the unsettled segment's three
# attempts took just over 300 s on a loaded machine)
RUN_TIMEOUT = 600.0

SNAKEFILE = """\
NAMES = ["alpha", "beta"]

localrules: all


rule all:
    input:
        "out/summary.txt",


rule greet:
    output:
        "out/{name}.txt",
    shell:
        "echo hello {wildcards.name} > {output}"


rule summary:
    input:
        expand("out/{name}.txt", name=NAMES),
    output:
        "out/summary.txt",
    shell:
        "cat {input} > {output} && echo done >> {output}"


rule boom:
    output:
        "out/boom.txt",
    shell:
        "echo about to fail > {output}; exit 3"
"""


def snakemake_slurm(cluster: SlurmCluster, workdir: Path, *args: str, timeout=RUN_TIMEOUT):
    """snakemake --profile workflow/profiles/slurm in workdir, against ``cluster``."""
    return run_snakemake(
        cluster,
        workdir,
        ["--profile", str(SLURM_PROFILE), *SLURM_TEST_ARGS, *args],
        timeout=timeout,
    )


def snakemake_local(workdir: Path, *args: str, cores: int = 1, timeout=RUN_TIMEOUT):
    """The same workflow run locally, for comparison."""
    return run_snakemake(None, workdir, ["--cores", str(cores), *args], timeout=timeout)


def completed_slurm_jobs(cluster: SlurmCluster, workdir: Path, stdout: str) -> list[dict]:
    """Jobs of one successful snakemake run in ``workdir``, checked to have gone through
    SLURM: the job ids the plugin reported from sbatch are exactly the jobs slurmctld
    knows from that directory, all COMPLETED in partition debug under one run id."""
    reported = set(re.findall(r"SLURM jobid (\d+)", stdout))
    assert reported, "snakemake reported no SLURM job ids:\n" + stdout[-4000:]
    jobs = [j for j in cluster.jobs(workdir=workdir) if j["JobId"] in reported]
    assert {j["JobId"] for j in jobs} == reported, (reported, cluster.jobs(workdir=workdir))
    assert {j["JobState"] for j in jobs} == {"COMPLETED"}, jobs
    assert {j["Partition"] for j in jobs} == {cluster.partition}, jobs
    assert len({j["JobName"] for j in jobs}) == 1, jobs  # the plugin's run id
    return jobs


def tree(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): p.read_text() for p in sorted(root.rglob("*")) if p.is_file()}


def _workflow_dir(base: Path) -> Path:
    base.mkdir(parents=True)
    (base / "Snakefile").write_text(SNAKEFILE)
    return base


@pytest.mark.slurm
def test_workflow_runs_through_slurm(slurm_cluster: SlurmCluster, tmp_path: Path) -> None:
    remote, local, failing = (_workflow_dir(tmp_path / d) for d in ("on_slurm", "local", "failing"))

    # the three runs at once: a SLURM run mostly waits for its next status check
    with ThreadPoolExecutor(max_workers=3) as pool:
        on_slurm = pool.submit(snakemake_slurm, slurm_cluster, remote)
        reference = pool.submit(snakemake_local, local)
        failure = pool.submit(snakemake_slurm, slurm_cluster, failing, "out/boom.txt")
        res, res_local, res_fail = on_slurm.result(), reference.result(), failure.result()
    assert res.returncode == 0, res.stdout[-6000:] + slurm_cluster.log_tails()

    # (a) each non-local job was a SLURM job: slurmctld knows it, by rule, as COMPLETED,
    # and the plugin reported the job ids it got from sbatch
    jobs = completed_slurm_jobs(slurm_cluster, remote, res.stdout)
    assert {j["Comment"] for j in jobs} == {
        "rule_greet_wildcards_alpha",
        "rule_greet_wildcards_beta",
        "rule_summary",
    }, jobs
    logs = sorted((remote / ".snakemake" / "slurm_logs").rglob("*.log"))
    assert {p.stem for p in logs} == {j["JobId"] for j in jobs}

    # (b) same outputs as a local run
    assert res_local.returncode == 0, res_local.stdout[-6000:]
    assert tree(remote / "out") == tree(local / "out")
    assert tree(local / "out")["summary.txt"] == "hello alpha\nhello beta\ndone\n"

    # (c) a failing rule: snakemake exits non-zero, names the rule, SLURM saw it fail
    assert res_fail.returncode != 0, res_fail.stdout[-6000:]
    assert "Error in rule boom" in res_fail.stdout, res_fail.stdout[-6000:]
    boom = [j for j in slurm_cluster.jobs(workdir=failing) if j.get("Comment") == "rule_boom"]
    # submitted once and resubmitted `retries` times (the profile's), failing each time
    retries = yaml.safe_load((SLURM_PROFILE / "config.yaml").read_text())["retries"]
    assert len(boom) == 1 + retries and {j["JobState"] for j in boom} == {"FAILED"}, boom
    assert all(j["ExitCode"] != "0:0" for j in boom), boom
    assert f"SLURM-job '{boom[0]['JobId']}' failed" in res_fail.stdout, res_fail.stdout[-6000:]
    # the rule really ran (and failed) inside the SLURM job; its log is kept on failure
    boom_log = failing / ".snakemake" / "slurm_logs" / "rule_boom" / f"{boom[0]['JobId']}.log"
    assert "Error in rule boom" in boom_log.read_text()
    assert not (failing / "out" / "boom.txt").exists()  # incomplete output removed


# --- the project workflow (Snakefile + config/smoke.yaml) through SLURM ------------------

SMOKE = REPO / "config" / "smoke.yaml"
SMOKE_TAPS = "results/smoke/taps.parquet"
# (scene, kind, instance, segment) of every engine segment of config/smoke.yaml: two
# scenes, each a two-segment ramp and a one-segment steady state at Gamma = 5
SMOKE_SEGMENTS = [
    (scene, kind, 0, segment)
    for scene in ("H1.846_N24_mu0.5", "H1.846_N24_mu1e-05")
    for kind, segment in (("ramp", 0), ("ramp", 1), ("steady-G5", 0))
]
# the plugin's sbatch --comment: rule_<rule>_wildcards_<wildcard values joined by "_">
SMOKE_SLURM_COMMENTS = sorted(
    [
        f"rule_{rule}_wildcards_{scene}_{kind}_{instance}_{segment}"
        for rule in ("simulate_segment",)
        for scene, kind, instance, segment in SMOKE_SEGMENTS
    ]
    + ["rule_tables"]
)
FAILING_SEGMENT = "results/smoke/chains/H1.846_N24_mu0.5/ramp/i0/seg0"
PROJECT_TARGETS = (SMOKE_TAPS,)


def project(workdir: Path, config: Path = SMOKE) -> tuple[str, ...]:
    """Arguments that run the project workflow on ``config`` in ``workdir`` (``--configfile``
    takes several values, so it must not come last: it would swallow the targets)."""
    return (
        "--configfile",
        str(config),
        "--snakefile",
        str(REPO / "Snakefile"),
        "--directory",
        str(workdir),
    )


def slurm_minutes(limit: str) -> int:
    """scontrol's TimeLimit ([D-]HH:MM:SS or MM:SS) in minutes."""
    days, _, clock = limit.rpartition("-")
    parts = [int(x) for x in clock.split(":")]
    while len(parts) < 3:
        parts.insert(0, 0)
    return int(days or 0) * 1440 + parts[0] * 60 + parts[1] + (parts[2] > 0)


def unsettled_config(path: Path) -> Path:
    """config/smoke.yaml under a preset whose settling budget (1000 steps) cannot settle the
    pour: every engine segment stops within seconds with a one-line error (exit 2)."""
    config = yaml.safe_load(SMOKE.read_text())
    fast = {"youngs_modulus": 1.0e7, "dt_fraction": 0.05, "settle_ke": 1.0e-8}
    config["presets"] = {"unsettled": {**fast, "settle_check_steps": 1000, "settle_budget": 1.0e-3}}
    config["preset"] = "unsettled"
    path.write_text(yaml.safe_dump(config, sort_keys=False))
    return path


@pytest.mark.slurm
@pytest.mark.workflow
def test_project_workflow_runs_through_slurm(slurm_cluster: SlurmCluster, tmp_path: Path) -> None:
    if shutil.which("liggghts") is None:
        pytest.fail("liggghts not on PATH: install it with `make engine`", pytrace=False)
    remote, local, failing = (tmp_path / d for d in ("on_slurm", "local", "failing"))
    for d in (remote, local, failing):
        d.mkdir()
    unsettled = unsettled_config(tmp_path / "unsettled.yaml")

    # The three runs at once: a SLURM run spends most of its time waiting for the next
    # status check, which the local reference and the failing run fill.
    with ThreadPoolExecutor(max_workers=3) as pool:
        on_slurm = pool.submit(
            snakemake_slurm, slurm_cluster, remote, *project(remote), *PROJECT_TARGETS
        )
        reference = pool.submit(snakemake_local, local, *project(local), *PROJECT_TARGETS, cores=2)
        failure = pool.submit(
            snakemake_slurm,
            slurm_cluster,
            failing,
            *project(failing, unsettled),
            f"{FAILING_SEGMENT}/taps.parquet",
        )
        res, res_local, res_fail = on_slurm.result(), reference.result(), failure.result()
    assert res.returncode == 0, res.stdout[-6000:] + slurm_cluster.log_tails()
    assert res_local.returncode == 0, res_local.stdout[-6000:]

    # (a) every engine segment, parse and tables job was one COMPLETED SLURM job
    jobs = completed_slurm_jobs(slurm_cluster, remote, res.stdout)
    assert sorted(j["Comment"] for j in jobs) == SMOKE_SLURM_COMMENTS, jobs
    logs = sorted((remote / ".snakemake" / "slurm_logs").rglob("*.log"))
    assert sorted(p.stem for p in logs) == sorted(j["JobId"] for j in jobs)

    # (b) the same taps table as the local run of the same config, to the byte
    taps = pd.read_parquet(remote / SMOKE_TAPS)
    pd.testing.assert_frame_equal(taps, pd.read_parquet(local / SMOKE_TAPS))
    assert len(taps) == 2 * (6 * 3 + 1 + 6)  # per scene: ramp 6 steps x 3 taps, steady 1 + 6
    for name in (SMOKE_TAPS, SMOKE_TAPS.replace("taps", "taps_lists")):  # the two datasets
        assert tables.data_digest(remote / name) == tables.data_digest(local / name), name

    # (c) an engine failure inside a SLURM job: snakemake exits non-zero naming the rule,
    # SLURM records the job FAILED, and the rule's log ends in the engine's one-line error
    assert res_fail.returncode != 0, res_fail.stdout[-6000:]
    assert "Error in rule simulate_segment" in res_fail.stdout, res_fail.stdout[-6000:]
    failed = sorted(slurm_cluster.jobs(workdir=failing), key=lambda j: int(j["JobId"]))
    comment = "rule_simulate_segment_wildcards_H1.846_N24_mu0.5_ramp_0_0"
    # the profile's retries: 1 + 2 attempts, each asking for attempt x the predicted runtime
    retries = yaml.safe_load((SLURM_PROFILE / "config.yaml").read_text())["retries"]
    assert [j["Comment"] for j in failed] == [comment] * (1 + retries), failed
    assert all(j["JobState"] == "FAILED" and j["ExitCode"] != "0:0" for j in failed), failed
    costs = SegmentCosts(cfg.load(unsettled))
    asked = [
        costs.runtime_minutes("H1.846_N24_mu0.5", "ramp", 0, attempt)
        for attempt in range(1, 2 + retries)
    ]
    assert [slurm_minutes(j["TimeLimit"]) for j in failed] == asked, failed
    assert asked == [asked[0] * k for k in range(1, 2 + retries)]
    assert f"SLURM-job '{failed[0]['JobId']}' failed" in res_fail.stdout, res_fail.stdout[-6000:]
    log = failing / "results/smoke/logs/simulate/H1.846_N24_mu0.5/ramp/i0/seg0.log"
    lines = log.read_text().strip().splitlines()
    errors = [line for line in lines if "error" in line]
    assert errors == lines[-1:], lines  # one error line, the last (progress lines may precede)
    assert errors[0].startswith("tapcolumn segment: error:") and "not settled" in errors[0]
    assert not (failing / FAILING_SEGMENT / "taps.parquet").exists()


# --- a segment that fails once and is retried -------------------------------------------------

RETRIED = ("H1.846_N24_mu0.5", "ramp", 0, 1)  # the ramp's second segment: it starts from seg0
RETRIED_SEGMENT = "results/smoke/chains/{}/{}/i{}/seg{}".format(*RETRIED)


def crash_once_engine(bindir: Path, marker: Path) -> Path:
    """A `liggghts` first on PATH that, in RETRIED_SEGMENT's scratch directory and only while
    ``marker`` does not exist, creates it, runs the real engine and crashes it (SIGSEGV) after
    its first tap, as a node fault would; every other call is the real engine, unchanged."""
    real = shutil.which("liggghts")
    assert real, "LIGGGHTS missing: make engine"
    bindir.mkdir()
    wrapper = bindir / "liggghts"
    wrapper.write_text(
        "#!/bin/sh\n"
        f'case "$PWD" in */{RETRIED_SEGMENT}/*)\n'
        # mkdir is atomic: exactly one call, the first attempt, takes the crashing branch
        f'  if mkdir "{marker}" 2>/dev/null; then\n'
        f'    "{real}" "$@" &\n'
        "    pid=$!\n"
        "    until grep -q '^TAPCOLUMN_TAP' log.liggghts 2>/dev/null ||"
        " ! kill -0 $pid 2>/dev/null\n"
        "    do sleep 0.05; done\n"
        "    kill -SEGV $pid\n"
        "    wait $pid\n"
        "    exit $?\n"
        "  fi;;\n"
        "esac\n"
        f'exec "{real}" "$@"\n'
    )
    wrapper.chmod(0o755)
    return bindir


def physics_rows(path: Path) -> pd.DataFrame:
    """A segment's rows without the engine-time column (the only one that varies run to run)."""
    return pd.read_parquet(path).drop(columns=["cpu_seconds"])


@pytest.mark.slurm
@pytest.mark.workflow
def test_segment_failing_once_is_retried_with_twice_the_time_and_gives_the_same_rows(
    slurm_cluster: SlurmCluster, tmp_path: Path
) -> None:
    if shutil.which("liggghts") is None:
        pytest.fail("liggghts not on PATH: install it with `make engine`", pytrace=False)
    retried, local = tmp_path / "retried", tmp_path / "local"
    for d in (retried, local):
        d.mkdir()
    marker = tmp_path / "crashed-once"
    bindir = crash_once_engine(tmp_path / "crash-once-bin", marker)
    target = f"{RETRIED_SEGMENT}/taps.parquet"
    with ThreadPoolExecutor(max_workers=2) as pool:
        on_slurm = pool.submit(
            run_snakemake,
            slurm_cluster,
            retried,
            ["--profile", str(SLURM_PROFILE), *SLURM_TEST_ARGS, *project(retried), target],
            timeout=RUN_TIMEOUT,
            path_first=[bindir],
        )
        reference = pool.submit(snakemake_local, local, *project(local), target)
        res, res_local = on_slurm.result(), reference.result()
    assert res.returncode == 0, res.stdout[-6000:] + slurm_cluster.log_tails()
    assert res_local.returncode == 0, res_local.stdout[-6000:]
    assert marker.is_dir()  # the fault did fire

    # SLURM: the segment's first job FAILED, its resubmission COMPLETED, asking for
    # attempt x the predicted runtime; its predecessor ran once
    jobs = sorted(slurm_cluster.jobs(workdir=retried), key=lambda j: int(j["JobId"]))
    comment = "rule_simulate_segment_wildcards_{}_{}_{}_{}".format(*RETRIED)
    seg = [j for j in jobs if j["Comment"] == comment]
    assert [j["JobState"] for j in seg] == ["FAILED", "COMPLETED"], jobs
    assert seg[0]["ExitCode"] != "0:0", seg
    before = [j for j in jobs if j["Comment"] == comment[: -len("1")] + "0"]
    assert [j["JobState"] for j in before] == ["COMPLETED"], jobs
    costs = SegmentCosts(cfg.load(SMOKE))
    asked = [costs.runtime_minutes(*RETRIED[:2], RETRIED[3], attempt) for attempt in (1, 2)]
    assert [slurm_minutes(j["TimeLimit"]) for j in seg] == asked == [asked[0], 2 * asked[0]]

    # Snakemake's log: the segment's job submitted, failed, "Trying to restart job <id>.", and
    # submitted again asking for attempt 2's resources (twice the runtime, +50 % memory)
    out = res.stdout
    wildcards = "wildcards: scene={}, kind={}, instance={}, segment={}".format(*RETRIED)
    blocks = [
        m
        for m in re.finditer(r"^rule simulate_segment:\n((?:    .*\n)+)", out, re.M)
        if wildcards in m.group(1)
    ]
    assert len(blocks) == 2, out[-6000:]  # one submission per attempt
    ids = {re.search(r"jobid: (\d+)", b.group(1)).group(1) for b in blocks}
    assert len(ids) == 1, ids  # the same job, attempted twice
    restart = out.find(f"Trying to restart job {ids.pop()}.")
    failed_at = out.find(f"SLURM-job '{seg[0]['JobId']}' failed")
    assert blocks[0].end() < failed_at < restart < blocks[1].start(), out[-6000:]
    mems = [costs.mem_mb(*RETRIED[:2], RETRIED[3], attempt) for attempt in (1, 2)]
    for block, minutes, mem in zip(blocks, asked, mems, strict=True):
        resources = re.search(r"resources: (.*)", block.group(1)).group(1).split(", ")
        assert {f"runtime={minutes}", f"mem_mb={mem}"} <= set(resources), resources
    log = sorted((retried / ".snakemake" / "log").glob("*.snakemake.log"))
    assert "Trying to restart job" in log[-1].read_text()

    # determinism: the retried segment's rows are those of the run without the fault
    pd.testing.assert_frame_equal(
        physics_rows(retried / target), physics_rows(local / target), check_exact=True
    )
    assert len(pd.read_parquet(retried / target)) == costs.n_taps(*RETRIED[:2], RETRIED[3])
