"""Tables and figures at the paper's size and beyond, without an engine: peak memory and time.

Synthetic segment tables (tests/synthetic.py `segment_table`: every column of a real segment's
taps.parquet, list columns of N entries) for config/paper.yaml (8 scenes x 20 instances, 46 800
taps per ramp chain, 1 100 per steady chain: 7.6 M taps) and for variants with k times its
instances; then, each in a child process of its own, `tapcolumn tables` and every table figure
of the workflow, measuring the child's peak RSS and CPU time (os.wait4) and its wall time. The
dry-run DAG time of `snakemake -n --quiet rules` on each config is measured the same way.

    PYTHONPATH=$PWD .venv/bin/python benchmarks/scale.py --scales 1 2 10 --work /tmp/scale

Writes results/benchmarks/scale.csv and scale.md (one row per scale and stage; rows of a scale
already measured are kept, so scales can run one at a time). The segment tables of a scale are
generated once into --work and reused. CPU time and peak RSS are the primary numbers: wall time
grows when the machine's cores are shared.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shlex
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "tests"))

import synthetic  # noqa: E402

from tapcolumn import config as cfg  # noqa: E402
from tapcolumn import layout  # noqa: E402

PAPER = REPO / "config" / "paper.yaml"
OUT = REPO / "results" / "benchmarks"
# the workflow's table figures, their tables (workflow/rules/common.smk FIGURE_READS) and options
FIGURES = {
    "fig1_columns": (["taps", "taps_lists"], []),
    "fig3_phi_gamma": (["steps"], []),
    "fig4_scaled": (["steps"], []),
    "fig5_histograms": (["taps"], ["transient=100", "H=1.846"]),
    "fig6_fluctuations": (["steps"], []),
    "flat_measure": (["taps"], ["transient=100"]),
}
FLAGS = {"taps": "--taps", "taps_lists": "--lists", "steps": "--steps"}


def scaled_config(scale: int, work: Path) -> Path:
    """config/paper.yaml with `scale` times its instances, under its own run name."""
    text = PAPER.read_text()
    base = cfg.read_yaml(PAPER)
    n = base["protocol"]["instances"] * scale
    text = text.replace(f"instances: {base['protocol']['instances']}", f"instances: {n}")
    text = text.replace(f"run: {base['run']}", f"run: {base['run']}x{scale}")
    path = work / f"paper_x{scale}.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    if cfg.load(path)["protocol"]["instances"] != n:
        raise SystemExit(f"{path}: instances not scaled (config/paper.yaml changed its layout?)")
    return path


def measure(argv: list[str], cwd: Path, log: Path) -> dict[str, float]:
    """Run argv as a child; its wall time, CPU time (user + system) and peak RSS."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    started = time.monotonic()
    with log.open("w") as err:
        proc = subprocess.Popen(argv, cwd=cwd, env=env, stdout=err, stderr=subprocess.STDOUT)
        _, status, usage = os.wait4(proc.pid, 0)
    wall = time.monotonic() - started
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        tail = log.read_text()[-2000:]
        raise SystemExit(f"{shlex.join(argv)} failed ({proc.returncode}):\n{tail}")
    return {
        "wall_s": round(wall, 1),
        "cpu_s": round(usage.ru_utime + usage.ru_stime, 1),
        "peak_rss_mb": round(usage.ru_maxrss / 1024, 0),  # Linux: kilobytes
    }


def generate(config_path: Path, work: Path) -> tuple[Path, dict]:
    """The segment tables of a config under work/ (once; a marker file records them)."""
    config = cfg.load(config_path)
    results = layout.run_dir(config["run"], work / "results")
    marker = results / "generated.json"
    if marker.exists():
        return results, json.loads(marker.read_text())
    started = time.monotonic()
    taps = synthetic.write_segment_tables(config, results)
    files = sum(c.n_segments for c in layout.chains(config))
    size = sum(p.stat().st_size for p in (results / "chains").rglob("*.parquet"))
    facts = {
        "taps": taps,
        "chains": sum(1 for _ in layout.chains(config)),
        "segments": files,
        "segment_mb": round(size / 2**20),
        "generate_s": round(time.monotonic() - started),
    }
    marker.write_text(json.dumps(facts))
    return results, facts


def run_scale(scale: int, work: Path) -> list[dict]:
    work.mkdir(parents=True, exist_ok=True)
    config_path = scaled_config(scale, work)
    results, facts = generate(config_path, work)
    print(f"x{scale}: {facts}", flush=True)
    logs = results / "bench-logs"
    logs.mkdir(exist_ok=True)
    py = [sys.executable, "-m", "tapcolumn"]
    out = {name: layout.table(results, name) for name in layout.TABLES}
    base = {"scale": scale, **facts}
    rows = []

    def stage(name: str, argv: list[str], cwd: Path = REPO) -> None:
        m = measure(argv, cwd, logs / f"{name}.log")
        jobs = re.search(r"^total\s+(\d+)", (logs / f"{name}.log").read_text(), re.M)
        m["dag_jobs"] = int(jobs.group(1)) if jobs and name == "dry-run DAG" else None
        rows.append({**base, "stage": name, **m})
        print(f"x{scale} {name}: {m}", flush=True)

    dag = work / f"dag_x{scale}"
    dag.mkdir(exist_ok=True)
    snakemake = str(Path(sys.executable).parent / "snakemake")
    stage(
        "dry-run DAG",
        [snakemake, "-n", "--quiet", "rules", "--snakefile", str(REPO / "Snakefile")]
        + ["--directory", str(dag), "--configfile", str(config_path), "--cores", "1"],
    )
    tables_argv = [*py, "tables", "--config", str(config_path), "--results", str(results)]
    tables_argv += ["--taps", str(out["taps"]), "--lists", str(out["taps_lists"])]
    tables_argv += ["--steps", str(out["steps"]), "--timings", str(out["timings"])]
    stage("tables", tables_argv)
    disk = {
        name: round(
            sum(f.stat().st_size for f in ([p] if p.is_file() else p.rglob("*.parquet"))) / 2**20
        )
        for name, p in out.items()
    }
    for row in rows:
        row.update({f"{k}_mb": v for k, v in disk.items()})
    base.update({f"{k}_mb": v for k, v in disk.items()})
    figures = results / "figures"
    figures.mkdir(exist_ok=True)
    for name, (reads, options) in FIGURES.items():
        argv = [*py, "figure", name, "--out", str(figures / name)]
        argv += [x for r in reads for x in (FLAGS[r], str(out[r]))]
        argv += [x for o in options for x in ("--option", o)]
        stage(f"figure {name}", argv)
    return rows


def markdown(table: pd.DataFrame) -> str:
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    note = (
        f"Measured on {os.cpu_count()} cores shared with other work (load average {load} when "
        "written): CPU time and peak RSS are the primary numbers, wall times are inflated.\n\n"
    )
    head = "| scale | taps | chains | stage | peak RSS (MB) | CPU (s) | wall (s) |"
    lines = [head, "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in table.itertuples():
        lines.append(
            f"| {r.scale}x | {r.taps:,} | {r.chains} | {r.stage} | {r.peak_rss_mb:.0f} "
            f"| {r.cpu_s:.1f} | {r.wall_s:.1f} |"
        )
    jobs = table.dropna(subset=["dag_jobs"]) if "dag_jobs" in table else table.iloc[:0]
    dag = "".join(
        f"\nDry-run DAG of {r.scale}x: {int(r.dag_jobs):,} jobs." for r in jobs.itertuples()
    )
    return note + "\n".join(lines) + "\n" + dag + "\n"


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scales", type=int, nargs="+", default=[1], help="instances x paper.yaml's")
    p.add_argument("--work", type=Path, required=True, help="directory for the segment tables")
    p.add_argument("--out", type=Path, default=OUT)
    args = p.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    csv = args.out / "scale.csv"
    for scale in args.scales:
        rows = pd.DataFrame(run_scale(scale, args.work / f"x{scale}"))
        old = pd.read_csv(csv) if csv.exists() else pd.DataFrame()
        if len(old):
            old = old[old["scale"] != scale]
        table = pd.concat([old, rows], ignore_index=True).sort_values("scale", kind="stable")
        table.to_csv(csv, index=False)
        (args.out / "scale.md").write_text(markdown(table))
    print(csv)
    return 0


if __name__ == "__main__":
    sys.exit(main())
