"""Checks of the exact Bowles-Ashwin model (analysis.bowles_ashwin); pure numbers, no engine."""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest

from analysis import bowles_ashwin as ba

WIDTHS = (1.28, 1.48, 1.78, 1.846)


def test_omega_equals_brute_force_count_of_stable_gap_sequences() -> None:
    # every N <= 16 and every M, including M where both counts must be 0
    for n in range(2, 17):
        counts = [0] * n
        for gaps in itertools.product((0, 1), repeat=n - 1):
            if ba.is_stable(gaps):
                counts[sum(gaps)] += 1
        assert counts == [ba.omega(n, m) for m in range(n)], f"N={n}"


def test_stability_rules_on_hand_checked_columns() -> None:
    assert ba.is_stable([0, 1, 0, 1, 0])
    assert not ba.is_stable([0, 1, 1, 0])  # interior disk between two stacked gaps buckles
    assert not ba.is_stable([0, 0, 1])  # top disk balanced on a same-wall disk rolls off
    assert not ba.is_stable([1, 0, 0])  # bottom disk between base and a stacked disk squeezes out
    assert ba.omega(24, 11) == 1 and ba.omega(24, 12) == 0 and ba.omega(24, -1) == 0


@pytest.mark.parametrize("theta", [0.2, ba.THETA_SMAX])
def test_log_omega_per_disk_tends_to_large_n_entropy(theta: float) -> None:
    def gap(n: int) -> float:
        m = round(theta * n)
        return abs(math.log(ba.omega(n, m)) / n - ba.entropy_per_disk(m / n))

    # measured: 2.17e-3 (theta=0.2) and 2.40e-3 (theta_Smax) at N=2000, the ~ln(N)/2N Stirling term
    assert gap(2000) < 3e-3
    assert gap(2000) < 0.5 * gap(200)  # and it shrinks with N


def _entropy_of_volume(v: np.ndarray, H: float) -> np.ndarray:
    # S/(lambda N) as a function of V/N, inverting V/N = H [z (1 - theta) + theta]
    z = ba.zigzag_gap(H)
    return np.asarray(ba.entropy_per_disk((v / H - z) / (1.0 - z)))


@pytest.mark.parametrize("H", WIDTHS)
@pytest.mark.parametrize("theta", [0.05, 0.15, 0.25, 0.32, 0.45])
def test_compactivity_and_variance_are_derivatives_of_entropy(theta: float, H: float) -> None:
    v = ba.volume_per_disk(theta, H)
    h = 1e-4 * H * (1.0 - ba.zigzag_gap(H))  # step in V/N (sigma^2): theta moves by 1e-4
    s_minus, s0, s_plus = _entropy_of_volume(np.array([v - h, v, v + h]), H)
    slope = (s_plus - s_minus) / (2 * h)  # = 1 / (lambda chi)
    curvature = (s_plus - 2 * s0 + s_minus) / h**2  # = -1 / (sigma_V^2 / N)
    assert ba.compactivity(theta, H) == pytest.approx(1.0 / slope, rel=1e-5)
    assert ba.volume_variance_per_disk(theta, H) == pytest.approx(-1.0 / curvature, rel=1e-5)


def test_sigma_max_is_a_width_independent_maximum_above_phi_smax() -> None:
    t = ba.theta_sigma_max(1.5)
    assert t == pytest.approx(0.5 - math.sqrt(3) / 6, abs=1e-12)  # closed form of the root
    for H in WIDTHS:
        assert ba.theta_sigma_max(H) == t
        grid = np.linspace(1e-4, 0.5 - 1e-4, 20001)
        best = grid[np.argmax(ba.volume_variance_per_disk(grid, H))]
        assert best == pytest.approx(t, abs=5e-5)  # grid spacing 2.5e-5
        lim = ba.phi_limits(H)
        assert lim["phi_min"] < lim["phi_smax"] < lim["phi_sigma_max"] < lim["phi_max"]


def test_entropy_maximum_and_compactivity_sign() -> None:
    assert ba.entropy_per_disk(0.0) == 0.0 and ba.entropy_per_disk(0.5) == 0.0
    grid = np.linspace(0.0, 0.5, 50001)
    assert grid[np.nanargmax(ba.entropy_per_disk(grid))] == pytest.approx(ba.THETA_SMAX, abs=1e-5)
    assert ba.compactivity(ba.THETA_SMAX - 0.01, 1.5) > 0.0  # chi > 0 on the dense side
    assert ba.compactivity(ba.THETA_SMAX + 0.01, 1.5) < 0.0  # inverted population beyond


def test_exact_canonical_variance_tends_to_large_n_formula() -> None:
    H, N, theta = 1.846, 4000, 0.2
    lam_chi = ba.compactivity(theta, H)
    states = ba.allowed_states(N, H)
    p = ba.canonical_pmf(N, H, lam_chi)
    mean = p @ states["V"].to_numpy()
    var = p @ (states["V"].to_numpy() - mean) ** 2
    assert p.sum() == pytest.approx(1.0, abs=1e-12)
    # measured relative deficit 5.5e-4 at N=4000 (about 2.2/N)
    assert var / N == pytest.approx(ba.volume_variance_per_disk(theta, H), rel=1e-3)
    assert p @ states["M"].to_numpy() / N == pytest.approx(theta, abs=1e-3)  # measured 1.3e-4 off


def test_canonical_pmf_limits() -> None:
    H, N = 1.48, 18
    omegas = ba.allowed_states(N, H)["omega"].to_numpy(dtype=float)
    np.testing.assert_allclose(ba.canonical_pmf(N, H, math.inf), omegas / omegas.sum(), rtol=1e-12)
    np.testing.assert_allclose(ba.canonical_pmf(N, H, -math.inf), omegas / omegas.sum(), rtol=1e-12)
    assert ba.canonical_pmf(N, H, 1e-4)[0] == pytest.approx(1.0)  # tiny chi>0: densest column
    assert ba.canonical_pmf(N, H, -1e-4)[-1] == pytest.approx(1.0)  # tiny chi<0: loosest column
    assert np.all(np.isfinite(ba.canonical_pmf(4000, H, 1e-6)))  # log-sum-exp, no overflow


@pytest.mark.parametrize(("theta", "seed"), [(0.15, 11), (0.35, 12)])
def test_fit_recovers_lambda_chi_within_three_standard_errors(theta: float, seed: int) -> None:
    H, N = 1.846, 24
    true = ba.compactivity(theta, H)  # +0.640 at theta=0.15, -0.929 at theta=0.35
    volumes = ba.sample_volumes(N, H, true, 1000, np.random.default_rng(seed))
    fit, stderr = ba.fit_lambda_chi(volumes, N, H)
    assert 0.0 < stderr < 0.1 * abs(true)
    assert abs(fit - true) < 3.0 * stderr, (fit, stderr, true)


def test_fit_accepts_off_lattice_volumes_and_boundaries() -> None:
    H, N = 1.846, 24
    v = ba.allowed_states(N, H)["V"].to_numpy()
    # a mean between two lattice volumes still has an MLE, and the model then reproduces it
    target = 0.5 * (v[3] + v[4])
    lam_chi, _ = ba.fit_lambda_chi([target - 0.1, target + 0.1], N, H)
    assert ba.canonical_pmf(N, H, lam_chi) @ v == pytest.approx(target, rel=1e-10)
    assert ba.fit_lambda_chi([v[0]] * 30, N, H)[0] == 0.0  # all densest: beta = +inf
    assert math.copysign(1.0, ba.fit_lambda_chi([v[-1]] * 30, N, H)[0]) < 0  # all loosest: 0-


def test_summary_for_the_widest_column_is_consistent() -> None:
    info = ba.summary(1.846, 24)
    keys = {"H", "N", "phi_min", "phi_max", "phi_smax", "theta_smax", "theta_sigma_max"}
    keys |= {"phi_sigma_max", "volumes", "omega", "phi_exact"}
    assert keys <= info.keys()
    json.dumps(info)  # JSON-serialisable as the CLI prints it
    assert info["phi_min"] < info["phi_smax"] < info["phi_max"]
    assert len(info["volumes"]) == len(info["omega"]) == len(info["phi_exact"]) == 12
    assert all(isinstance(w, int) for w in info["omega"])
    assert np.all(np.diff(info["volumes"]) > 0)  # row k is M = k stacked gaps
    assert info["omega"] == [ba.omega(24, m) for m in range(12)]
    for m, vol in enumerate(info["volumes"]):
        assert vol == pytest.approx(ba.exact_volume(24, m, 1.846), rel=1e-14)


def test_model_rejects_out_of_range_inputs() -> None:
    with pytest.raises(ValueError, match="H="):
        ba.zigzag_gap(1.9)
    with pytest.raises(ValueError, match="N="):
        ba.omega(1, 0)
    with pytest.raises(ValueError, match="lam_chi"):
        ba.canonical_pmf(10, 1.5, 0.0)


def test_fig2_writes_png_and_pdf(tmp_path: Path) -> None:
    from analysis.figures import fig2_analytic

    written = fig2_analytic.draw(tmp_path / "fig2")
    assert [p.suffix for p in written] == [".png", ".pdf"]
    assert all(p.stat().st_size > 10_000 for p in written)  # a drawn figure, not an empty canvas
