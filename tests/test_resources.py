"""Resources of an engine segment from its predicted cost: the engine-speed table it is built on,
its interpolation, and what the paper's protocol asks of a cluster."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from tapcolumn import config as cfg
from tapcolumn import layout, protocol, resources
from tapcolumn.chain import segment as chain_segment
from tapcolumn.resources import SegmentCosts, tap_seconds
from tapcolumn.scene import deck_physics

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


def segment_gammas(config: dict, kind: str) -> list[np.ndarray]:
    """The nominal Gamma values of each segment of a chain of `kind`, in segment order."""
    n = protocol.n_segments(kind, config)
    return [protocol.segment_slice(kind, config, k).gamma_nominal.to_numpy() for k in range(n)]


@pytest.mark.parametrize("path", ["config.yaml", "config/paper.yaml"])
def test_ceiling_time_step_asks_for_the_table_cost_at_the_ceiling_dt(path):
    """The default `time_step: ceiling`: every segment's predicted engine time is the sum of the
    speed table's cost of its taps, as before `time_step` existed (no dt factor), and an
    explicit `ceiling` asks for exactly the same time and memory."""
    config = cfg.load(REPO / path)
    assert config["time_step"] == "ceiling"
    preset = config["presets"][config["preset"]]
    costs = SegmentCosts(config)
    explicit = SegmentCosts(config | {"time_step": "ceiling"})
    checked = 0
    for sc in config["scenes"]:
        for kind in protocol.chain_kinds(config, sc):
            for k, gammas in enumerate(segment_gammas(config, kind)):
                table = tap_seconds(
                    gammas,
                    youngs_modulus=preset["youngs_modulus"],
                    frictional=sc["frictional"],
                    n_disks=sc["N"],
                    dt_fraction=preset["dt_fraction"],
                ).sum()
                assert costs.seconds(sc["name"], kind, k) == pytest.approx(table, rel=1e-9)
                asked = (
                    costs.runtime_minutes(sc["name"], kind, k),
                    costs.mem_mb(sc["name"], kind, k),
                )
                assert asked == (
                    explicit.runtime_minutes(sc["name"], kind, k),
                    explicit.mem_mb(sc["name"], kind, k),
                )
                checked += 1
    assert checked >= 6


def test_segment_time_step_asks_for_the_steps_of_the_segments_own_dt():
    """`time_step: segment` on the paper's protocol: a segment's predicted engine time is the
    ceiling's times dt_ceiling / dt_segment = ((2 G + 2) / (2 x 20 + 2))^(1/5) (the Hertz
    collision time ~ v^(-1/5) at the largest impact speed 2 Gamma + 2, G its largest Gamma):
    the top of the ramp asks for the same, the segment at its bottom (Gamma <= 4/3) for 0.644; the
    memory (rows, not steps) is unchanged and no segment asks for less than the start-up floor."""
    config = cfg.load(REPO / "config" / "paper.yaml")
    ceiling, segment = SegmentCosts(config), SegmentCosts(config | {"time_step": "segment"})
    floor = math.ceil(resources.STARTUP_SECONDS / 60.0)
    for sc in config["scenes"][::3]:
        name = sc["name"]
        for k, gammas in enumerate(segment_gammas(config, "ramp")):
            factor = ((2.0 * gammas.max() + 2.0) / 42.0) ** 0.2
            assert segment.seconds(name, "ramp", k) == pytest.approx(
                factor * ceiling.seconds(name, "ramp", k), rel=1e-9
            )
            assert floor <= segment.runtime_minutes(name, "ramp", k)
            assert segment.runtime_minutes(name, "ramp", k) <= ceiling.runtime_minutes(
                name, "ramp", k
            )
            assert segment.mem_mb(name, "ramp", k) == ceiling.mem_mb(name, "ramp", k)
    name = "H1.846_N24_mu0.5"
    assert segment.seconds(name, "ramp", 0) == ceiling.seconds(name, "ramp", 0)  # Gamma 20
    chain = next(c for c in layout.chains(config) if c.scene == name)
    bottom = chain.n_segments // 6  # a cycle's turning point at Gamma = 1/3
    # its largest Gamma is 4/3: (14 / 3 / 42)^(1/5) = 0.644 of the ceiling's steps
    assert segment.seconds(name, "ramp", bottom) < 0.645 * ceiling.seconds(name, "ramp", bottom)
    assert segment.runtime_minutes(name, "ramp", bottom) < ceiling.runtime_minutes(
        name, "ramp", bottom
    )
    # a steady chain at Gamma = 5.1 throughout: (12.2 / 42)^(1/5) = 0.78 of the ceiling's
    for k in range(protocol.n_segments("steady-G5.1", config)):
        assert segment.seconds(name, "steady-G5.1", k) == pytest.approx(
            (12.2 / 42.0) ** 0.2 * ceiling.seconds(name, "steady-G5.1", k), rel=1e-9
        )
    # the progress ETAs read the same per-tap costs
    assert segment.cumulative(name, "ramp")[-1] == pytest.approx(
        sum(segment.seconds(name, "ramp", k) for k in range(chain.n_segments)), rel=1e-9
    )
    # box2d steps at its own dt whatever time_step says
    box2d = config | {"engine": "box2d"}
    assert SegmentCosts(box2d | {"time_step": "segment"}).seconds(name, "ramp", bottom) == (
        SegmentCosts(box2d).seconds(name, "ramp", bottom)
    )


def test_segment_time_step_prediction_covers_the_dt_of_every_jittered_instance(tmp_path):
    """With jittered taps a segment's dt is chosen for its largest drawn Gamma, instance by
    instance: the predicted steps (dt_ceiling over the predicted dt) are at least those of the
    dt tapcolumn.chain.segment really gives each of 12 instances, and within 5 % of the
    largest of them (the bound is the nominal Gamma x (1 + 5 eps))."""
    raw = cfg.read_yaml(REPO / "config" / "paper.yaml")
    raw |= {"time_step": "segment", "scenes": [{"H": 1.846, "mu": 0.5, "gamma_jitter": 0.2}]}
    raw["protocol"] = raw["protocol"] | {"instances": 12}
    path = tmp_path / "jitter.yaml"
    path.write_text(yaml.safe_dump(raw))
    config = cfg.load(path)
    sc = config["scenes"][0]
    dt_ceiling = deck_physics(sc, config | {"time_step": "ceiling"}).dt
    costs = SegmentCosts(config)
    factors = costs.time_step_factors(
        sc,
        config["presets"][config["preset"]],
        protocol.schedule("ramp", config).gamma_nominal.to_numpy(),
    )
    per_job = config["protocol"]["taps_per_job"]
    n = protocol.n_segments("ramp", config)
    for k in (0, n // 6, n // 12):  # Gamma 20, the turning point at 1/3, midway
        real = [
            dt_ceiling / chain_segment(path, sc["name"], "ramp", i, k).physics.dt for i in range(12)
        ]
        assert max(real) <= factors[k * per_job] <= 1.05 * max(real), (k, real)
