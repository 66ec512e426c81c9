"""The timeline of one animated tap (analysis.tap_timeline)."""

from __future__ import annotations

import numpy as np
import pytest

from analysis import tap_timeline as tt

LOG = """LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0)
timestep        0.0005
run 1000
timestep        0.002
TAPCOLUMN_START 4000
"""


def test_log_facts_take_the_last_timestep_and_start_record() -> None:
    assert tt.log_facts(LOG) == {"dt": 0.002, "start_step": 4000.0}
    with pytest.raises(ValueError, match="TAPCOLUMN_START"):
        tt.log_facts("timestep 0.001\n")


def test_frame_times_count_from_the_first_step_of_the_tap() -> None:
    np.testing.assert_allclose(tt.frame_times([3900, 4000, 4250], 0.002, 4000.0), [-0.2, 0, 0.5])


@pytest.mark.parametrize(("gamma", "gravity"), [(2.0, 1.0), (5.0, 1.0), (3.0, 9.81)])
def test_flight_ends_when_the_launched_container_is_back_at_its_start(
    gamma: float, gravity: float
) -> None:
    T = tt.flight_time(gamma, gravity)
    assert gamma * T - 0.5 * gravity * T**2 == pytest.approx(0.0, abs=1e-12)  # height at landing
    assert tt.phase(-1e-9, T) == "at rest"
    assert tt.phase(0.0, T) == tt.phase(T, T) == "flight"
    assert tt.phase(T * (1 + 1e-9), T) == "landed, settling"


@pytest.mark.parametrize(("n", "most"), [(250, 120), (240, 120), (10, 120), (121, 120), (1, 5)])
def test_subsample_is_uniform_and_ends_on_the_settled_frame(n: int, most: int) -> None:
    keep = tt.subsample(n, most)
    assert keep[0] == 0 and keep[-1] == n - 1
    assert len(keep) <= most + 1
    assert len(np.unique(np.diff(keep[:-1]))) <= 1  # one stride, the last step excepted
    if n <= most:
        np.testing.assert_array_equal(keep, np.arange(n))
    with pytest.raises(ValueError, match="most=0"):
        tt.subsample(n, 0)


def test_strip_frames_spread_over_the_tap() -> None:
    picks = tt.spread_frames(40, 8)
    assert picks[0] == 0 and picks[-1] == 39 and len(picks) == 8
    assert (np.diff(picks) >= 5).all() and (np.diff(picks) <= 6).all()
    np.testing.assert_array_equal(tt.spread_frames(3, 8), [0, 1, 2])
