"""Config validation: every bad input is refused with one line naming the field and its range."""

from __future__ import annotations

import copy
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from tapcolumn import chain, layout, protocol
from tapcolumn import config as cfg
from tapcolumn.errors import TapcolumnError

REPO = Path(__file__).resolve().parent.parent
GOOD = {"scenes": [{"H": 1.5, "mu": 0.5}]}


def run_check(tmp_path: Path, content: dict | str) -> subprocess.CompletedProcess[str]:
    path = tmp_path / "bad.yaml"
    path.write_text(content if isinstance(content, str) else yaml.safe_dump(content))
    return subprocess.run(
        [sys.executable, "-m", "tapcolumn.cli", "check-config", str(path)],
        capture_output=True,
        text=True,
        cwd=REPO,
    )


@pytest.mark.parametrize(
    ("content", "field", "allowed"),
    [
        ({"scenes": [{"H": 1.5, "mu": 0.5}], "protocl": {}}, "'protocl'", "allowed:"),
        ({"scenes": [{"H": 1.9, "mu": 0.5}]}, "scenes[0].H = 1.9", "< 1.86603"),
        ({"scenes": [{"H": 1.0, "mu": 0.5}]}, "scenes[0].H = 1.0", "> 1"),
        ({"scenes": [{"H": 1.5, "mu": 0.5, "N": 0}]}, "scenes[0].N = 0", ">= 2"),
        ({**GOOD, "protocol": {"gamma_max": -1}}, "protocol.gamma_max = -1", ">= 0"),
        ({**GOOD, "steady": {"gammas": [-1.0]}}, "steady.gammas[0] = -1.0", ">= 0"),
        ({"scenes": [{"H": "wide", "mu": 0.5}]}, "scenes[0].H = 'wide'", "number"),
        ({"scenes": [{"H": 1.5, "mu": -0.1}]}, "scenes[0].mu = -0.1", ">= 0"),
        ({"scenes": [{"H": 1.5, "mu": 0.5, "restitution": 0}]}, "scenes[0].restitution = 0", "> 0"),
        ({**GOOD, "material": {"restitution": 1.5}}, "material.restitution = 1.5", "<= 1"),
        ({**GOOD, "preset": "nosuch"}, "preset = 'nosuch'", "known:"),
        ({**GOOD, "protocol": {"taps_per_step": 5, "taps_averaged": 6}}, "taps_averaged", "<="),
        (
            {
                **GOOD,
                "protocol": {"taps_per_step": 3, "taps_averaged": 1},
                "analysis": {"taps_averaged": 4},
            },
            "analysis.taps_averaged = 4",
            "<= protocol.taps_per_step = 3",
        ),
    ],
)
def test_bad_config_gives_one_line_naming_the_field(tmp_path, content, field, allowed):
    result = run_check(tmp_path, content)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert field in lines[0] and allowed in lines[0], lines[0]
    assert "bad.yaml" in lines[0]


def test_malformed_yaml_names_the_file_and_line(tmp_path):
    result = run_check(tmp_path, "scenes: [{H: 1.5, mu: 0.5}\nprotocol: {")
    assert result.returncode == 2
    assert "bad.yaml: not valid YAML at line" in result.stderr.strip()


def test_shipped_configs_are_valid():
    for name in (
        "config.yaml",
        "config/smoke.yaml",
        "config/paper.yaml",
        "config/reproduction.yaml",
    ):
        study = cfg.load(REPO / name)
        assert study["scenes"], name


def test_equal_height_column_sizes_match_the_paper():
    # the paper uses 17 <= N <= 24 for H = 1.28 ... 1.846 (24 disks at H = 1.846, Fig. 5)
    sizes = [cfg.equal_height_n(h) for h in (1.28, 1.48, 1.78, 1.846)]
    assert sizes == [17, 18, 22, 24]


def test_density_gives_equal_total_mass():
    study = cfg.load(REPO / "config.yaml")
    masses = {round(s["N"] * s["density"] * 3.141592653589793 / 4, 9) for s in study["scenes"]}
    assert masses == {study["material"]["total_mass"]}


def test_exponents_without_sign_read_as_numbers(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text(
        "scenes: [{H: 1.5, mu: 1e-5}]\npresets: {mine: {youngs_modulus: 2e7, "
        "dt_fraction: 0.05, settle_ke: 1e-8, settle_check_steps: 100, settle_budget: 10}}\n"
    )
    study = cfg.load(path)
    assert study["scenes"][0]["mu"] == pytest.approx(1e-5)
    assert study["presets"]["mine"]["youngs_modulus"] == pytest.approx(2e7)
    assert {"fast", "standard", "accurate", "mine"} <= set(study["presets"])


# --- instances per scene ------------------------------------------------------------------------

SCENES_2 = [{"H": 1.846, "mu": 0.5, "N": 8}, {"H": 1.28, "mu": 0.5, "N": 6}]
SMALL_PROTOCOL = {
    "gamma_max": 5.0,
    "gamma_min": 1.0,
    "gamma_step": 2.0,
    "taps_per_step": 2,
    "taps_averaged": 1,
    "cycles": 1,
    "taps_per_job": 4,
    "instances": 3,
}


@pytest.mark.parametrize(
    ("scenes", "field", "allowed"),
    [
        ([{"H": 1.5, "mu": 0.5, "instances": 0}], "scenes[0].instances = 0", ">= 1"),
        ([{"H": 1.5, "mu": 0.5, "instances": -2}], "scenes[0].instances = -2", ">= 1"),
        ([{"H": 1.5, "mu": 0.5, "instances": 2.5}], "scenes[0].instances = 2.5", "integer"),
        ([{"H": 1.5, "mu": 0.5, "instances": "25"}], "scenes[0].instances = '25'", "integer"),
        ([{"H": 1.5, "mu": 0.5, "instances": True}], "scenes[0].instances = True", "integer"),
        (
            [{"H": 1.5, "mu": 0.5}, {"H": 1.28, "mu": 0.5, "instances": 0}],
            "scenes[1].instances",
            ">=",
        ),
    ],
)
def test_bad_scene_instances_give_one_line_naming_the_scene(tmp_path, scenes, field, allowed):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({"scenes": scenes}))
    with pytest.raises(cfg.ConfigError) as info:
        cfg.load(path)
    line = str(info.value)
    assert "\n" not in line and line.startswith(f"{path}: "), line
    assert field in line and allowed in line, line


def test_bad_scene_instances_from_check_config_exit_2_with_one_line(tmp_path):
    result = run_check(tmp_path, {"scenes": [{"H": 1.5, "mu": 0.5, "instances": 0}]})
    assert result.returncode == 2
    assert result.stderr.strip().endswith(
        f"{tmp_path / 'bad.yaml'}: scenes[0].instances = 0 is out of range: must be >= 1"
    )
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr


def test_scene_instances_override_the_protocols_for_that_scene_only():
    """Scene 0 sets 5 instances, scene 1 keeps protocol.instances = 3; the steady chains of the
    steady width follow their scene's count too."""
    study = cfg.validate(
        {
            "scenes": [{**SCENES_2[0], "instances": 5}, SCENES_2[1]],
            "protocol": SMALL_PROTOCOL,
            "steady": {"widths": [1.846], "gammas": [2.0], "taps": 3, "transient": 1},
        }
    )
    wide, narrow = (s["name"] for s in study["scenes"])
    got = [(c.scene, c.kind, c.instance, c.n_segments) for c in layout.chains(study)]
    # ramp 5 -> 1 -> 5 in steps of 2: 3 values per branch, 6 steps x 2 taps = 12 taps, 3 segments
    want = [(wide, "ramp", i, 3) for i in range(5)] + [(wide, "steady-G2", i, 1) for i in range(5)]
    want += [(narrow, "ramp", i, 3) for i in range(3)]
    assert got == want
    paths = layout.segment_tables(study, Path("results/x"))
    assert len(paths) == 5 * 3 + 5 * 1 + 3 * 3
    assert Path(f"results/x/chains/{wide}/ramp/i4/seg2/taps.parquet") in paths
    assert Path(f"results/x/chains/{narrow}/ramp/i3/seg0/taps.parquet") not in paths
    # the schema's integer admits 2.0: two chains named i0 and i1, as for 2
    study = cfg.validate(
        {"scenes": [{**SCENES_2[0], "instances": 2.0}], "protocol": SMALL_PROTOCOL}
    )
    assert [
        str(layout.chain_dir(Path(), c.scene, c.kind, c.instance)) for c in layout.chains(study)
    ] == [
        f"chains/{wide}/ramp/i0",
        f"chains/{wide}/ramp/i1",
    ]


def test_engine_instances_set_one_engines_count_and_no_scenes_physics():
    """A scene's engine_instances count for a run of that engine only; its share of the config
    (what its segments depend on) is the same whatever either count, so no segment re-runs."""
    scene = {**SCENES_2[0], "instances": 3, "engine_instances": {"box2d": 5}}
    counts = {}
    shares = {}
    for engine in ("liggghts", "box2d"):
        raw = {"engine": engine, "scenes": [scene], "protocol": SMALL_PROTOCOL}
        study = cfg.validate(copy.deepcopy(raw))
        counts[engine] = [c.instance for c in layout.chains(study)]
        name = study["scenes"][0]["name"]
        bare = {**raw, "scenes": [SCENES_2[0]]}
        shares[engine] = [cfg.scene_share(cfg.snapshot(r), name) for r in (raw, bare)]
    assert counts == {"liggghts": [0, 1, 2], "box2d": [0, 1, 2, 3, 4]}
    for with_counts, without in shares.values():
        assert cfg.dump(with_counts) == cfg.dump(without)


@pytest.mark.parametrize("name", ["config.yaml", "config/paper.yaml", "config/histograms.yaml"])
def test_configs_without_the_scene_key_keep_protocol_instances_chains(name):
    """No scene key: the chains are every scene x kind x range(protocol.instances), each of
    n_segments segments, in that order, and no snapshot or scene share gains the key (a change
    of either would re-run every segment of a finished study)."""
    study = cfg.load(REPO / name)
    n = study["protocol"]["instances"]
    want = [
        (s["name"], kind, i, protocol.n_segments(kind, study))
        for s in study["scenes"]
        for kind in protocol.chain_kinds(study, s)
        for i in range(n)
    ]
    assert [(c.scene, c.kind, c.instance, c.n_segments) for c in layout.chains(study)] == want
    filled = cfg.snapshot(cfg.read_yaml(REPO / name))
    assert all("instances" not in s for s in filled["scenes"])
    for s in study["scenes"]:
        assert "instances" not in cfg.scene_share(filled, s["name"])["scenes"][0]


def test_paper_config_keeps_its_documented_segment_count():
    # docs/cluster.md: 160 ramp chains of 45 segments + 120 steady chains of 2
    study = cfg.load(REPO / "config" / "paper.yaml")
    assert len(layout.segment_tables(study, Path("results/paper"))) == 7440


def test_an_instance_is_the_same_chain_whatever_the_scenes_count(tmp_path):
    """Instance k's seed, pour and jittered Gammas do not depend on the scene's instance count,
    nor does the scene's share (so adding instances re-runs nothing); a negative instance is
    refused with one line."""
    scene = {**SCENES_2[0], "gamma_jitter": 0.1}
    segments = {}
    for count in (2, 25):
        path = tmp_path / f"c{count}.yaml"
        path.write_text(
            yaml.safe_dump({"scenes": [{**scene, "instances": count}], "protocol": SMALL_PROTOCOL})
        )
        name = cfg.load(path)["scenes"][0]["name"]
        segments[count] = [chain.segment(path, name, "ramp", i, 1) for i in range(2)]
    for few, many in zip(segments[2], segments[25], strict=True):
        assert few.physics == many.physics
        assert few.schedule.equals(many.schedule)
    # the comparison can fail: two instances differ in their pour and their jitter
    assert segments[2][0].physics.pour_positions != segments[2][1].physics.pour_positions
    assert not segments[2][0].schedule.gamma_applied.equals(segments[2][1].schedule.gamma_applied)
    # the count is not in the scene's share: growing it re-runs no finished segment
    shares = {
        count: cfg.scene_share(cfg.snapshot(cfg.read_yaml(tmp_path / f"c{count}.yaml")), name)
        for count in (2, 25)
    }
    assert shares[2] == shares[25] and "instances" not in shares[2]["protocol"]
    with pytest.raises(TapcolumnError, match=r"^--instance = -1 is out of range: must be >= 0$"):
        chain.segment(tmp_path / "c2.yaml", name, "ramp", -1, 0)


def test_the_steps_average_analysis_taps_averaged_else_the_protocols():
    from tapcolumn import config as tc_config

    def base() -> dict:
        return {
            "scenes": [{"H": 1.5, "mu": 0.5}],
            "protocol": {"taps_per_step": 3, "taps_averaged": 1},
        }

    assert tc_config.step_taps(tc_config.validate(base())) == 1
    analysed = {**base(), "analysis": {"taps_averaged": 2}}
    assert tc_config.step_taps(tc_config.validate(analysed)) == 2
