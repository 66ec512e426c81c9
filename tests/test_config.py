"""Config validation: every bad input is refused with one line naming the field and its range."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from tapcolumn import config as cfg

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
    for name in ("config.yaml", "config/smoke.yaml", "config/paper.yaml"):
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
