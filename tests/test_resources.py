"""Resources of an engine segment from its predicted cost: the engine-speed table it is built on,
its interpolation, and what the paper's protocol asks of a cluster."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tapcolumn import config as cfg
from tapcolumn import layout, resources
from tapcolumn.resources import SegmentCosts, tap_seconds

REPO = Path(__file__).resolve().parent.parent
ROW_RE = re.compile(r"^\| (fast|standard|accurate)[^|]*\| (0\.5|1e-5) \|(.*)\|\s*$")


def test_speed_table_is_the_documented_engine_speed_table():
    text = (REPO / "docs" / "accuracy.md").read_text().split("## Engine speed")[1]
    rows = {}
    for line in text.split("##")[0].splitlines():
        if m := ROW_RE.match(line):
            costs = tuple(float(c.split(" s")[0]) for c in m.group(3).split("|"))
            rows[(m.group(1), m.group(2) == "0.5")] = costs
    assert len(rows) == 6
    for frictional, table in resources.SPEED_TABLE.items():
        for name, costs in zip(("fast", "standard", "accurate"), table, strict=True):
            assert rows[(name, frictional)] == costs


@pytest.mark.parametrize("frictional", [True, False])
def test_tap_cost_is_the_table_at_its_points_and_between_them_in_between(frictional):
    for youngs, row in zip(resources.SPEED_YOUNGS, resources.SPEED_TABLE[frictional], strict=True):
        got = tap_seconds(
            np.array(resources.SPEED_GAMMAS), youngs_modulus=youngs, frictional=frictional
        )
        np.testing.assert_allclose(got, row, rtol=1e-12)
    # Gamma = 12.5 halfway between 5 and 20 at fast: the mean of the two
    fast = resources.SPEED_TABLE[frictional][0]
    mid = tap_seconds(12.5, youngs_modulus=1e7, frictional=frictional)
    assert float(mid) == pytest.approx((fast[1] + fast[2]) / 2, rel=1e-12)
    # twice the disks, half the time step: (2^exponent) x 2 the cost
    double = tap_seconds(
        5.0, youngs_modulus=1e7, frictional=frictional, n_disks=48, dt_fraction=0.025
    )
    assert float(double) == pytest.approx(fast[1] * 2 ** resources.SIZE_EXPONENT[frictional] * 2)


def test_paper_segments_ask_for_more_than_their_measured_cost_and_scale_with_attempt():
    config = cfg.load(REPO / "config" / "paper.yaml")
    costs = SegmentCosts(config)
    # the first ramp segment: 1040 taps at Gamma 20 -> 17.7, frictional, accurate: 4.01 s per tap
    # at Gamma 20, so >= 60 min of engine time (issue 18: such segments took 60-70 min)
    seconds = costs.seconds("H1.846_N24_mu0.5", "ramp", 0)
    assert 3600 < seconds < 1040 * 4.01
    minutes = costs.runtime_minutes("H1.846_N24_mu0.5", "ramp", 0)
    assert minutes >= 1.5 * seconds / 60 >= 90
    assert costs.runtime_minutes("H1.846_N24_mu0.5", "ramp", 0, attempt=2) == 2 * minutes
    # the bottom of the ramp (Gamma <= 1) costs several times less than the top
    chain = next(c for c in layout.chains(config) if c.scene == "H1.846_N24_mu0.5")
    bottom = chain.n_segments // 6  # a cycle's turning point at Gamma = 1/3
    assert costs.seconds(chain.scene, "ramp", bottom) < seconds / 3
    mem = costs.mem_mb("H1.846_N24_mu0.5", "ramp", 0)
    assert 400 < mem < 500
    assert abs(costs.mem_mb("H1.846_N24_mu0.5", "ramp", 0, attempt=3) - 2 * mem) <= 1
    # a steady chain's last segment is short: 1100 taps = 1040 + 60
    assert costs.n_taps("H1.846_N24_mu0.5", "steady-G5.1", 1) == 60


@pytest.mark.workflow
def test_dry_run_asks_each_segment_for_its_predicted_resources(tmp_path):
    smoke = REPO / "config" / "smoke.yaml"
    snakemake = Path(sys.executable).parent / "snakemake"
    # --configfile takes several values: the target goes before it
    cmd = [str(snakemake), "results/smoke/taps.parquet", "-n", "--snakefile"]
    cmd += [str(REPO / "Snakefile"), "--directory", str(tmp_path), "--configfile", str(smoke)]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True, timeout=300).stdout
    jobs = re.findall(
        r"rule simulate_segment:.*?wildcards: scene=(\S+), kind=(\S+), instance=\d+, "
        r"segment=(\d+).*?resources: .*?runtime=(\d+), mem_mb=(\d+)",
        out,
        re.S,
    )
    assert len(jobs) == 6
    costs = SegmentCosts(cfg.load(smoke))
    for scene, kind, seg, runtime, mem in jobs:
        assert int(runtime) == costs.runtime_minutes(scene, kind, int(seg))
        assert int(mem) == costs.mem_mb(scene, kind, int(seg))
