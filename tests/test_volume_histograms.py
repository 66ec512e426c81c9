"""Volume histograms on the model's lattice (analysis.volume_histograms)."""

from __future__ import annotations

import numpy as np
import pytest
import synthetic as syn

from analysis import bowles_ashwin as ba
from analysis import ensemble_tests as et
from analysis import volume_histograms as vh

H, N = 1.846, syn.N_OF_H[1.846]


def test_allowed_volumes_sit_at_bin_centres_and_the_range_covers_the_data() -> None:
    lattice = ba.allowed_states(N, H)["V"].to_numpy(float)
    spacing = lattice[1] - lattice[0]
    data = np.array([lattice[0] - 0.3 * spacing, lattice[-1] + 0.7 * spacing])
    edges = vh.lattice_edges(lattice, data, bins_per_state=4)
    np.testing.assert_allclose(np.diff(edges), spacing / 4, rtol=1e-9)
    centres = (edges[:-1] + edges[1:]) / 2
    nearest = np.abs(centres[None, :] - lattice[:, None]).min(axis=1)
    assert nearest.max() < 1e-9 * lattice.max()  # every V_M is a bin centre
    assert edges[0] <= data.min() - spacing / 2 and edges[-1] >= data.max() + spacing / 2
    with pytest.raises(ValueError, match="bins_per_state=0"):
        vh.lattice_edges(lattice, data, bins_per_state=0)


def test_a_frictionless_bar_is_the_frequency_of_its_state() -> None:
    taps = syn.synthetic_taps(seed=4, widths=(H,), taps_per_step=2, steady_taps=120)
    steady = taps[taps["protocol"] == "steady"]
    lattice = ba.allowed_states(N, H)["V"].to_numpy(float)
    edges = vh.lattice_edges(lattice, steady["V"])
    table = vh.histogram_table(steady, edges)
    sums = table.groupby(["gamma_nominal", "frictional"])["fraction"].sum()
    np.testing.assert_allclose(sums, 1.0, atol=1e-12)  # every volume lies within the edges
    for g in syn.STEADY_GAMMAS:
        rows = steady[(steady["gamma_nominal"] == g) & ~steady["frictional"]]
        m = et.state_index(rows["V"], N, H)
        freq = np.bincount(m, minlength=len(lattice)) / len(m)
        bars = table[(table["gamma_nominal"] == g) & ~table["frictional"]]
        at_state = np.searchsorted(edges, lattice) - 1  # bin holding each V_M
        fraction = bars["fraction"].to_numpy()
        np.testing.assert_allclose(fraction[at_state], freq, atol=1e-12)
        assert np.delete(fraction, at_state).max() == 0.0  # nothing between the states
