"""Cluster submission through a real single-node SLURM (issue 9).

The workflow runs through ``--executor slurm`` with the project's SLURM profile
(workflow/profiles/slurm) against the harness in tests/slurm_cluster.py. To run the
project workflow the same way, add a test that calls ``snakemake_slurm(slurm_cluster,
workdir, "--snakefile", <repo>/Snakefile, "--configfile", <repo>/config/smoke.yaml, ...)``
and compares with ``snakemake_local(...)``.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from slurm_cluster import SlurmCluster, run_snakemake

REPO = Path(__file__).resolve().parents[1]
SLURM_PROFILE = REPO / "workflow" / "profiles" / "slurm"
# Test-only overrides on top of the profile: poll every few seconds instead of the
# plugin's 40 s, and keep the SLURM logs of successful jobs as evidence.
SLURM_TEST_ARGS = (
    "--slurm-init-seconds-before-status-checks",
    "2",
    "--slurm-keep-successful-logs",
)
RUN_TIMEOUT = 300.0  # seconds per snakemake invocation; a hang fails the test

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


def snakemake_local(workdir: Path, *args: str, timeout=RUN_TIMEOUT):
    """The same workflow run locally, one core, for comparison."""
    return run_snakemake(None, workdir, ["--cores", "1", *args], timeout=timeout)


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
    remote = _workflow_dir(tmp_path / "on_slurm")
    local = _workflow_dir(tmp_path / "local")

    res = snakemake_slurm(slurm_cluster, remote)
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
    res_local = snakemake_local(local)
    assert res_local.returncode == 0, res_local.stdout[-6000:]
    assert tree(remote / "out") == tree(local / "out")
    assert tree(local / "out")["summary.txt"] == "hello alpha\nhello beta\ndone\n"

    # (c) a failing rule: snakemake exits non-zero, names the rule, SLURM saw it fail
    res_fail = snakemake_slurm(slurm_cluster, remote, "out/boom.txt")
    assert res_fail.returncode != 0, res_fail.stdout[-6000:]
    assert "Error in rule boom" in res_fail.stdout, res_fail.stdout[-6000:]
    boom = [j for j in slurm_cluster.jobs(workdir=remote) if j.get("Comment") == "rule_boom"]
    assert len(boom) == 1 and boom[0]["JobState"] == "FAILED", boom
    assert boom[0]["ExitCode"] != "0:0", boom
    assert f"SLURM-job '{boom[0]['JobId']}' failed" in res_fail.stdout, res_fail.stdout[-6000:]
    # the rule really ran (and failed) inside the SLURM job; its log is kept on failure
    boom_log = remote / ".snakemake" / "slurm_logs" / "rule_boom" / f"{boom[0]['JobId']}.log"
    assert "Error in rule boom" in boom_log.read_text()
    assert not (remote / "out" / "boom.txt").exists()  # incomplete output removed
