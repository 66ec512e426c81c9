"""config `time_step`: a segment's dt from its own Gamma (issue 17, faster taps, lever 1).

`ceiling` (the default) keeps every deck, segment and scene share as before the key existed;
`segment` chooses each segment's dt for the largest Gamma it applies, jitter included. Most
tests are engine-free (deck physics, rendered decks, a trap `liggghts` that only leaves a
marker); one tiny LIGGGHTS chain checks that a segment continuing from a restart written at
another dt really steps at its own.
"""

from __future__ import annotations

import copy
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from tapcolumn import commands, contact, protocol, render, scene
from tapcolumn import config as cfg
from tapcolumn.chain import segment
from tapcolumn.cli import main
from tapcolumn.deck import DeckFiles
from tapcolumn.engine_log import flight_steps
from tapcolumn.errors import TapcolumnError
from tapcolumn.restitution import restitution_spread

REPO = Path(__file__).resolve().parent.parent
SCENE = {"H": 1.846, "mu": 0.5, "N": 24}
NAME = "H1.846_N24_mu0.5"
# a ramp 20, 15, ..., 1 of 2 taps per step, one step per segment; a steady chain at Gamma = 1
CONFIG = {
    "preset": "accurate",
    "material": {"restitution": 0.058, "poisson_ratio": 0.3, "total_mass": 24.0},
    "scenes": [SCENE],
    "protocol": {
        "gamma_max": 20.0,
        "gamma_min": 1.0,
        "gamma_step": 4.75,
        "taps_per_step": 2,
        "taps_averaged": 1,
        "cycles": 1,
        "taps_per_job": 2,
    },
    "steady": {"widths": [1.846], "gammas": [1.0], "taps": 2, "transient": 0},
}
# 6-digit dt in the deck: rounding moves it by at most 5e-6 relative
DT_ROUNDING = 1e-5


def write(tmp_path: Path, content: dict, name: str = "study.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(content))
    return path


def with_mode(mode: str | None, **changes) -> dict:
    content = copy.deepcopy(CONFIG) | changes
    if mode is not None:
        content["time_step"] = mode
    return content


def hertz_dt(config: dict, gamma: float) -> float:
    """dt_fraction x the shortest Hertz collision time at Gamma's impact-speed bound."""
    preset = config["presets"][config["preset"]]
    sc = config["scenes"][0]
    speed = contact.largest_impact_speed(gamma, config["material"]["gravity"])
    mass = sc["density"] * 3.141592653589793 * 0.25
    t_c = contact.shortest_collision_time(
        mass, preset["youngs_modulus"], config["material"]["poisson_ratio"], speed
    )
    return preset["dt_fraction"] * t_c


# --- ceiling: nothing changes -------------------------------------------------------------------


def test_default_is_ceiling_and_every_segment_has_the_ceiling_physics(tmp_path):
    """Without the key (and with `ceiling` given) every segment's physics is what
    deck_physics gave before the key existed: the config's Gamma ceiling for every segment."""
    implicit = write(tmp_path, with_mode(None), "implicit.yaml")
    explicit = write(tmp_path, with_mode("ceiling"), "explicit.yaml")
    config = cfg.load(implicit)
    assert config["time_step"] == "ceiling"
    sc = config["scenes"][0]
    for kind in protocol.chain_kinds(config, sc):
        for index in range(protocol.n_segments(kind, config)):
            seed = protocol.chain_seed(config["protocol"]["seed"], NAME, 0, kind)
            before = scene.deck_physics(sc, config, seed=seed)  # the former chain.segment
            for path in (implicit, explicit):
                assert segment(path, NAME, kind, 0, index).physics == before, (kind, index)
    assert before.impact_speed == pytest.approx(contact.largest_impact_speed(20.0), rel=1e-12)


def test_default_decks_and_scene_shares_are_byte_identical(tmp_path):
    """The committed decks render as before (tests/test_decks.py compares them with decks/),
    an explicit `ceiling` renders the same bytes, and no scene share gains the key, so no
    finished segment of an existing run is rerun."""
    raw = cfg.read_yaml(REPO / "config.yaml")
    default = commands.render_all(cfg.validate(copy.deepcopy(raw)), REPO / "decks")
    explicit = commands.render_all(
        cfg.validate(copy.deepcopy(raw) | {"time_step": "ceiling"}), REPO / "decks"
    )
    assert default == explicit
    for path, text in default.items():
        assert path.read_text() == text, f"{path}: stale (run `tapcolumn render`)"
    filled = cfg.snapshot(raw)
    for sc in cfg.validate(copy.deepcopy(raw))["scenes"]:
        share = cfg.scene_share(filled, sc["name"])
        assert "time_step" not in share
        segment_share = cfg.scene_share(cfg.snapshot(raw | {"time_step": "segment"}), sc["name"])
        assert segment_share == share | {"time_step": "segment"}


# --- segment: dt from the segment's own Gamma ---------------------------------------------------


def test_segment_mode_takes_dt_from_the_segments_own_gamma(tmp_path):
    """Each ramp segment's dt is dt_fraction x t_c at its own Gamma's impact speed: 1.600 x
    the ceiling's at Gamma = 1 ((42 / 4)^(1/5), t_c ~ v^(-1/5)), equal to it at Gamma = 20."""
    path = write(tmp_path, with_mode("segment"))
    config = cfg.load(path)
    ceiling = segment(write(tmp_path, with_mode(None), "c.yaml"), NAME, "ramp", 0, 0).physics
    dts = {}
    for index in range(protocol.n_segments("ramp", config)):
        seg = segment(path, NAME, "ramp", 0, index)
        gamma = float(seg.schedule.gamma_applied.max())
        assert seg.physics.impact_speed == contact.largest_impact_speed(gamma)
        assert seg.physics.dt == pytest.approx(hertz_dt(config, gamma), rel=DT_ROUNDING)
        dts[gamma] = seg.physics.dt
    assert dts[20.0] == ceiling.dt
    assert dts[1.0] / ceiling.dt == pytest.approx((42.0 / 4.0) ** 0.2, rel=2 * DT_ROUNDING)
    ordered = [dts[g] for g in sorted(dts)]
    assert ordered == sorted(ordered, reverse=True), dts  # softer taps, longer steps
    steady = segment(path, NAME, "steady-G1", 0, 0).physics
    assert steady.dt == dts[1.0]


def test_segment_mode_follows_the_jittered_taps_and_passes_the_bound(tmp_path):
    """With jitter the dt is chosen for the largest applied Gamma, so the runner's check of
    the segment's taps against the deck's dt passes (ceiling mode refuses taps above 20)."""
    content = with_mode("segment", scenes=[{**SCENE, "gamma_jitter": 0.3}])
    seg = segment(write(tmp_path, content), NAME, "ramp", 0, 0)
    applied = seg.schedule.gamma_applied
    assert applied.max() > 20.0, "no jittered Gamma above 20: pick another seed"
    assert seg.physics.impact_speed == contact.largest_impact_speed(float(applied.max()))
    scene.check_segment_time_step(seg.physics, applied.tolist())  # raises when too coarse


def test_restitution_input_and_check_counts_follow_the_segments_dt(tmp_path):
    """The engine restitution input is recentred for each dt (the ceiling's input at the
    Gamma = 1 dt would be off by > 1e-4 in e_eff), and the settle and sleep check counts cover
    the same times (settle_budget, sleep_after, sleep_time) at either dt."""
    ceil = segment(write(tmp_path, with_mode(None), "c.yaml"), NAME, "steady-G1", 0, 0).physics
    own = segment(write(tmp_path, with_mode("segment")), NAME, "steady-G1", 0, 0).physics
    assert own.dt > 1.5 * ceil.dt
    assert own.restitution_input > ceil.restitution_input
    speeds = (0.1, 1.0, own.impact_speed)  # the impacts the Gamma = 1 dt is chosen for

    def centre(physics, e_input):
        values = restitution_spread(e_input, physics, speeds)
        return 0.5 * (min(values) + max(values))

    # rounded to 6 decimals: the centre is within ~1e-6 of the target
    assert centre(own, own.restitution_input) == pytest.approx(0.058, abs=2e-6)
    assert abs(centre(own, ceil.restitution_input) - 0.058) > 1e-4
    for p in (ceil, own):
        check = p.settle_check_steps * p.dt
        for count, span in (
            (p.settle_max_checks, p.settle_budget),
            (p.sleep_after_checks, 50.0),
            (p.sleep_calm_checks, 1.0),
        ):
            assert span <= count * check < span + check * (1 + 1e-9), (p.dt, count, span)
    assert own.settle_max_checks < ceil.settle_max_checks


def test_segment_decks_write_their_own_dt_and_restitution(tmp_path):
    """A restart segment's deck reads the restart before it sets `timestep`, so the dt of the
    segment (not the restart's) is the one the engine steps at."""
    path = write(tmp_path, with_mode("segment"))
    last = protocol.n_segments("ramp", cfg.load(path)) - 1
    seg = segment(path, NAME, "ramp", 0, last)  # Gamma = 20 again, after the ramp's Gamma = 1
    files = DeckFiles(restart_in="previous.restart")
    text = render.render_deck(seg.physics, files=files)
    assert text.index("read_restart") < text.index(f"timestep        {seg.physics.dt}\n")
    assert f"coefficientRestitution peratomtypepair 2 {seg.physics.restitution_input} " in text


def test_tap_in_segment_mode_steps_at_its_own_gamma(tmp_path, monkeypatch, capsys):
    """`tapcolumn tap --gamma 1` renders the dt of a Gamma = 1 segment under time_step
    segment, the ceiling's otherwise (the deck is kept in failed/: a trap engine that only
    exits 1 stands in for liggghts, no physics is claimed from it)."""
    bindir = tmp_path / "trap"
    bindir.mkdir()
    (bindir / "liggghts").write_text("#!/bin/sh\nexit 1\n")
    (bindir / "liggghts").chmod(0o755)
    monkeypatch.setenv("PATH", os.pathsep.join([str(bindir), os.environ["PATH"]]))
    dts = {}
    for mode in ("ceiling", "segment"):
        path = write(tmp_path, with_mode(mode), f"{mode}.yaml")
        out = tmp_path / mode
        args = ["tap", "--config", str(path), "--H", "1.846", "--N", "24", "--mu", "0.5"]
        assert main([*args, "--gamma", "1", "--taps", "1", "--out", str(out)]) == 2
        capsys.readouterr()
        deck = (out / "failed" / "in.tap").read_text()
        dts[mode] = float(deck.split("\ntimestep")[1].split()[0])
    config = cfg.load(tmp_path / "segment.yaml")
    assert dts["segment"] == pytest.approx(hertz_dt(config, 1.0), rel=DT_ROUNDING)
    assert dts["segment"] == segment(tmp_path / "segment.yaml", NAME, "steady-G1", 0, 0).physics.dt
    assert dts["ceiling"] == segment(tmp_path / "ceiling.yaml", NAME, "ramp", 0, 0).physics.dt


@pytest.mark.parametrize("value", ["fast", "Segment", 1, None])
def test_bad_time_step_is_one_line_naming_the_key(tmp_path, value):
    with pytest.raises(cfg.ConfigError) as info:
        cfg.load(write(tmp_path, with_mode(None) | {"time_step": value}))
    message = str(info.value)
    assert "\n" not in message and "time_step = " in message, message
    assert message.startswith(str(tmp_path)), message


def test_bad_time_step_on_the_command_line_starts_no_engine(tmp_path, capsys):
    path = write(tmp_path, with_mode(None) | {"time_step": "auto"})
    code = main(["check-config", str(path)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1
    assert "time_step = 'auto' is not one of ceiling, segment" in err, err


def test_time_step_gamma_refuses_an_empty_segment():
    with pytest.raises(TapcolumnError, match="time_step = segment"):
        scene.time_step_gamma({"time_step": "segment"}, [])


# --- the engine: a restart written at another dt ------------------------------------------------

ENGINE_CONFIG = {
    "preset": "fast",
    "time_step": "segment",
    "scenes": [{"H": 1.846, "mu": 0.5, "N": 6}],
    # ramp 5, 1, 1, 5: one tap per segment
    "protocol": {
        "gamma_max": 5.0,
        "gamma_min": 1.0,
        "gamma_step": 4.0,
        "taps_per_step": 1,
        "taps_averaged": 1,
        "taps_per_job": 1,
    },
    "outputs": {"engine_logs": "keep"},
}


@pytest.mark.engine
def test_restart_segment_steps_at_its_own_dt(tmp_path):
    """Segment 1 (Gamma = 1) continues from segment 0's restart, written at the Gamma = 5 dt:
    its flight takes round(2 Gamma / dt) steps of its own, larger dt (the engine's count, so
    the deck's `timestep` after `read_restart` is what the engine uses), and segment 2 from
    segment 1's restart steps at the Gamma = 1 dt too."""
    config = write(tmp_path, ENGINE_CONFIG)
    name = "H1.846_N6_mu0.5"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    restart = None
    for index in range(3):
        out = tmp_path / f"seg{index}"
        cmd = [sys.executable, "-m", "tapcolumn", "segment", "--config", str(config)]
        cmd += ["--scene", name, "--kind", "ramp", "--instance", "0", "--segment", str(index)]
        cmd += ["--out", str(out)] + (["--restart", str(restart)] if restart else [])
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
        assert proc.returncode == 0, proc.stderr[-3000:]
        seg = segment(config, name, "ramp", 0, index)
        gamma = float(seg.schedule.gamma_applied.iloc[0])
        assert flight_steps(out / "log.liggghts") == [round(2.0 * gamma / seg.physics.dt)]
        restart = out / "final.restart"
    dt5 = segment(config, name, "ramp", 0, 0).physics.dt
    dt1 = segment(config, name, "ramp", 0, 1).physics.dt
    assert dt1 / dt5 == pytest.approx((12.0 / 4.0) ** 0.2, rel=2 * DT_ROUNDING)
    assert round(2.0 / dt1) != round(2.0 / dt5)  # the two dt give distinguishable flights
