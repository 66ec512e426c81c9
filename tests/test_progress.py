"""`tapcolumn status`: taps done, rate and ETA read from a run's files, on a synthetic results tree
(exact numbers) and on a real smoke run read while Snakemake runs it."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from tapcolumn import config as cfg
from tapcolumn import layout, progress
from tapcolumn.cli import main
from tapcolumn.resources import SegmentCosts

REPO = Path(__file__).resolve().parent.parent
SMOKE = REPO / "config" / "smoke.yaml"
RAMP_MU05 = "H1.846_N24_mu0.5"
TAP_LINE = "TAPCOLUMN_TAP 1 5 100 3 1e-9 12.0 0\n"


def synthetic_run(root: Path, now: float) -> dict:
    """smoke.yaml's run: ramp seg0 of H1.846 mu 0.5 finished in 100 s, seg1 running for 60 s with
    4 of 8 taps on its screen (and half a line being written), everything else not started."""
    raw = cfg.read_yaml(SMOKE)
    root.mkdir(parents=True)
    layout.run_config(root).write_text(cfg.dump(cfg.snapshot(raw, source=str(SMOKE))))
    seg0 = layout.segment_dir(root, RAMP_MU05, "ramp", 0, 0)
    seg0.mkdir(parents=True)
    (seg0 / layout.SEGMENT_TAPS).write_bytes(b"")
    log = layout.segment_log(root, RAMP_MU05, "ramp", 0, 0)
    log.parent.mkdir(parents=True)
    log.write_text("progress 5/10 taps\nramp segment 0: 10 taps done in 100.0 s, mean phi 0.7\n")
    scratch = layout.segment_dir(root, RAMP_MU05, "ramp", 0, 1) / ".segment-x1"
    scratch.mkdir(parents=True)
    (scratch / "in.tap").write_text("deck")
    os.utime(scratch / "in.tap", (now - 60, now - 60))
    screen = scratch / "screen.txt"
    screen.write_text("LIGGGHTS\n" + TAP_LINE * 4 + "TAPCOLUMN_TAP 5 5")
    os.utime(screen, (now, now))
    return cfg.load(layout.run_config(root))


def test_synthetic_tree_gives_the_counted_taps_rates_and_etas(tmp_path):
    now = time.time()
    config = synthetic_run(tmp_path / "smoke", now)
    run = progress.Reader(tmp_path / "smoke").read(now)
    chains = {c.name: c for c in run.chains}
    ramp = chains[f"{RAMP_MU05} ramp i0"]
    assert (ramp.done, ramp.total, run.done, run.total) == (14, 18, 14, 50)
    assert ramp.running == [(1, 4, 8)] and run.running == 1
    # 14 taps in 100 s + 60 s
    assert ramp.rate == pytest.approx(3600 * 14 / 160, rel=1e-9)
    costs = SegmentCosts(config)
    cum = costs.cumulative(RAMP_MU05, "ramp")
    speed = 160.0 / cum[14]
    assert ramp.eta == pytest.approx((cum[18] - cum[14]) * speed, rel=1e-9)
    # an unstarted chain gets the run's speed: its whole predicted cost times wall/predicted
    other = chains["H1.846_N24_mu1e-05 ramp i0"]
    assert other.state == "waiting" and other.rate is None
    assert other.eta == pytest.approx(costs.cumulative(other.chain.scene, "ramp")[-1] * speed)
    # one job running: the run's ETA is all the chains' remaining work, one after another
    assert run.eta == pytest.approx(sum(c.eta for c in run.chains), rel=1e-9)


def test_screen_is_read_incrementally_and_a_stale_scratch_is_stalled(tmp_path):
    now = time.time()
    synthetic_run(tmp_path / "smoke", now)
    reader = progress.Reader(tmp_path / "smoke")
    assert reader.read(now).done == 14
    screen = next((tmp_path / "smoke").rglob("screen.txt"))
    with open(screen, "a") as fh:
        fh.write(" 100 3 1e-9 12.0 0\n" + TAP_LINE)  # completes the half line, adds one more
    assert reader.read(now).done == 16
    counter = next(iter(reader.counters.values()))
    assert counter.offset == screen.stat().st_size  # the next read starts at the end
    os.utime(screen, (now - 2 * progress.STALLED_SECONDS,) * 2)
    ramp = reader.read(now).chains[0]
    assert ramp.stalled == [1] and ramp.done == 10 and ramp.state == "stalled seg1"


def test_status_command_prints_the_run_and_a_line_per_chain(tmp_path, capsys):
    synthetic_run(tmp_path / "results" / "smoke", time.time())
    assert main(["status", "smoke", "--results", str(tmp_path / "results")]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("run smoke: 14/50 taps (28.0 %), 1 segments running, 0 failed")
    assert len(out) == 2 + 4  # summary, header, the smoke config's four chains
    assert "running seg1 (4/8)" in out[2]


def test_status_into_a_reader_that_stops_early_exits_quietly(tmp_path):
    """`tapcolumn status RUN | head -1`: the first line reaches the reader, and the closed pipe
    is no traceback and no failure."""
    synthetic_run(tmp_path / "results" / "smoke", time.time())
    cmd = [sys.executable, "-m", "tapcolumn", "status", "smoke", "--results"]
    cmd.append(str(tmp_path / "results"))
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    first = proc.stdout.readline()
    proc.stdout.close()  # the reader stops after one line, before the command has written all
    err = proc.stderr.read()
    assert proc.wait(timeout=60) == 0 and first.startswith("run smoke:")
    assert "Traceback" not in err and "BrokenPipe" not in err, err


def test_status_counts_each_scenes_own_instances(tmp_path, capsys):
    """smoke.yaml with 3 instances of its frictionless scene: 2 + 6 chains of 18 (ramp) and 7
    (steady) taps, 100 taps to do, and a line for each chain."""
    raw = cfg.read_yaml(SMOKE)
    raw["scenes"][1]["instances"] = 3
    root = tmp_path / "results" / "smoke"
    root.mkdir(parents=True)
    layout.run_config(root).write_text(cfg.dump(cfg.snapshot(raw, source=str(SMOKE))))
    run = progress.Reader(root).read(time.time())
    names = [c.name for c in run.chains]
    assert names == [f"{RAMP_MU05} ramp i0", f"{RAMP_MU05} steady-G5 i0"] + [
        f"H1.846_N24_mu1e-05 {kind} i{i}" for kind in ("ramp", "steady-G5") for i in range(3)
    ]
    assert (run.done, run.total) == (0, 1 * (18 + 7) + 3 * (18 + 7))
    assert main(["status", "smoke", "--results", str(tmp_path / "results")]) == 0
    assert len(capsys.readouterr().out.splitlines()) == 2 + 8


def test_status_of_a_missing_run_is_one_line_naming_the_file(tmp_path, capsys):
    assert main(["status", "nothing", "--results", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nothing/config.yaml" in err


@pytest.mark.workflow
def test_status_of_a_real_run_while_snakemake_runs_it(tmp_path):
    """Polled during a smoke run: a segment is seen running with a rate and an ETA, taps done
    never decrease, and at the end every tap is counted with each chain's rate = its taps over
    the wall time its jobs logged."""
    bin_dir = Path(sys.executable).parent
    cmd = [str(bin_dir / "snakemake"), "--snakefile", str(REPO / "Snakefile"), "--directory"]
    cmd += [str(tmp_path), "--configfile", str(SMOKE), "--cores", "2", "results/smoke/taps.parquet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    root = tmp_path / "results" / "smoke"
    seen_running, done = [], []
    deadline = time.time() + 600
    try:
        while proc.poll() is None and time.time() < deadline:
            time.sleep(1.0)
            if layout.run_config(root).is_file():
                run = progress.Reader(root).read()
                done.append(run.done)
                if run.running and run.rate is not None and run.eta is not None:
                    seen_running.append(run)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.wait() == 0, proc.stderr.read()[-2000:]
    assert seen_running, "no poll saw a running segment with a rate and an ETA"
    assert done == sorted(done)
    run = progress.Reader(root).read()
    taps = pd.read_parquet(layout.table(root, "taps"), columns=["tap"])
    assert run.done == run.total == len(taps) and run.eta == 0.0
    for c in run.chains:
        walls = [
            progress.logged_wall(layout.segment_log(root, c.chain.scene, c.chain.kind, 0, s))
            for s in range(c.chain.n_segments)
        ]
        assert c.rate == pytest.approx(3600 * c.total / sum(walls), rel=1e-9)
        assert 0 < sum(walls) < 600
