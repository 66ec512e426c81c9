"""What a ramp step's taps remember (analysis.step_memory): 2-cycles told from locked packings,
and a first tap that remembers the previous Gamma told from later ones that do not."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis import step_memory


def ramp_taps(codes_of_step, phi_of_tap, steps: int = 20, direction: str = "down") -> pd.DataFrame:
    """`steps` steps of three taps each; tap k of a step gets codes_of_step[k], phi_of_tap(k)."""
    rows = []
    for step in range(steps):
        for k in range(3):
            rows.append(
                {
                    "run": "r",
                    "scene": "S",
                    "H": 1.78,
                    "N": 22,
                    "mu": 1e-5,
                    "frictional": False,
                    "instance": 0,
                    "cycle": 0,
                    "step": step,
                    "direction": direction,
                    "gamma_nominal": 20.0 - step,
                    "protocol": "ramp",
                    "tap": 3 * step + k,
                    "phi": phi_of_tap(step, k),
                    "gap_code": codes_of_step[k],
                }
            )
    return pd.DataFrame(rows)


def test_alternating_codes_are_two_cycles_and_equal_ones_one_packing():
    cycle = ramp_taps(["zzs", "zsz", "zzs"], lambda s, k: 0.68 + 0.01 * (k % 2))
    locked = ramp_taps(["zzz"] * 3, lambda s, k: 0.68, direction="up")
    share = step_memory.alternating_share(pd.concat([cycle, locked])).set_index("direction")
    assert share.loc["down", ["steps", "two_cycle", "one_packing"]].tolist() == [20, 1.0, 0.0]
    assert share.loc["up", ["steps", "two_cycle", "one_packing"]].tolist() == [20, 0.0, 1.0]


def test_a_first_tap_looser_by_a_known_amount_is_measured_and_the_second_is_not():
    rng = np.random.default_rng(3)
    noise = rng.normal(0.0, 1e-4, size=(20, 3))
    taps = ramp_taps(["a", "b", "c"], lambda s, k: 0.7 - (0.004 if k == 0 else 0.0) + noise[s, k])
    memory = step_memory.memory_of_previous_gamma(taps).set_index("tap_in_step")
    first, second = memory.loc[0], memory.loc[1]
    assert abs(first["mean"] + 0.004) <= 3 * first["sem"] and first["count"] == 20
    assert abs(second["mean"]) <= 3 * second["sem"]
    assert list(memory.index) == [0, 1]  # the last tap is the reference, not a row


def test_step_memory_command_prints_a_row_per_scene_and_branch(tmp_path):
    repo = Path(__file__).resolve().parent.parent
    out = subprocess.run(
        [sys.executable, "-m", "tapcolumn", "step-memory", str(repo / "data" / "reproduction")],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    lines = out.strip().splitlines()
    assert lines[0].startswith("| scene | branch | steps | 2-cycle steps |")
    assert len(lines) >= 2 + 2 * 7, out
    with pytest.raises(subprocess.CalledProcessError):
        subprocess.run(
            [sys.executable, "-m", "tapcolumn", "step-memory", str(tmp_path)],
            capture_output=True,
            check=True,
        )
