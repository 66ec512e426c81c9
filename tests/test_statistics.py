"""Statistics on tap tables: step aggregation, Gamma_min location, canonical fits, flat measure."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pandas as pd
import pytest
import synthetic as syn

from analysis import bowles_ashwin as ba
from analysis import ensemble_tests as et
from analysis import scaling, steps

H, N = 1.846, 24


def _taps(rows: list[dict]) -> pd.DataFrame:
    base = {
        "run": "t",
        "protocol": "ramp",
        "scene": "H1.846_N5_mu1e-05",
        "H": H,
        "N": 5,
        "mu": 1e-5,
        "frictional": False,
        "preset": "p",
        "instance": 0,
        "cycle": 0,
        "step": 0,
        "direction": "down",
        "gamma_nominal": 10.0,
        "gamma": 10.0,
        "n_stacked": 0,
        "gap_code": "zzzz",
        "on_model": True,
    }
    return pd.DataFrame([{**base, **r} for r in rows])


def _hand_table() -> pd.DataFrame:
    rows = [
        # step 0: four taps, the first is dropped with taps_averaged = 3; rows out of tap order
        {"tap": 2, "phi": 0.4, "V": 10.0, "gap_code": "zszz"},
        {"tap": 0, "phi": 0.1, "V": 99.0, "gap_code": "zzsz"},
        {"tap": 1, "phi": 0.2, "V": 12.0, "gap_code": "zzzz"},
        {"tap": 3, "phi": 0.3, "V": 11.0, "gap_code": "zszz"},
        # step 1 (Gamma 5): frictional, one off-model; distinct packings by V to 1e-3
        *[
            {
                "tap": 4 + i,
                "step": 1,
                "gamma_nominal": 5.0,
                "gamma": 5.0 + 0.1 * i,
                "frictional": True,
                "mu": 0.5,
                "phi": p,
                "V": v,
                "gap_code": c,
                "on_model": "x" not in c,
            }
            for i, (p, v, c) in enumerate(
                [(0.5, 20.0, "zzzz"), (0.6, 20.0004, "zxzz"), (0.5, 21.0, "zzzz")]
            )
        ],
        # a steady row: never part of a ramp step
        {"tap": 0, "protocol": "steady", "cycle": -1, "direction": "steady", "phi": 9.0, "V": 1.0},
    ]
    return _taps(rows)


def test_aggregate_steps_gives_hand_computed_statistics() -> None:
    out = steps.aggregate_steps(_hand_table(), taps_averaged=3)
    assert list(out["step"]) == [0, 1]
    s0, s1 = out.iloc[0], out.iloc[1]
    # step 0, last three taps by tap: phi 0.2, 0.4, 0.3; V 12, 10, 11
    assert s0["n"] == 3
    assert s0["phi_mean"] == pytest.approx(0.3, abs=1e-12)
    assert s0["phi_sem"] == pytest.approx(0.1 / math.sqrt(3), abs=1e-12)
    assert s0["V_mean"] == pytest.approx(11.0, abs=1e-12)
    assert s0["V_var"] == pytest.approx(1.0, abs=1e-12)
    assert s0["n_distinct"] == 2  # zzzz, zszz (zzsz was tap 0, dropped)
    # lag-1: deviations -0.1, 0.1, 0 -> (-0.01 + 0) / 0.02
    assert s0["phi_autocorr1"] == pytest.approx(-0.5, abs=1e-12)
    # step 1: V 20.0 and 20.0004 round to the same 1e-3, 21.0 differs
    assert s1["n_distinct"] == 2
    assert s1["gamma"] == pytest.approx(5.1, abs=1e-12)
    assert s1["V_var"] == pytest.approx(np.var([20.0, 20.0004, 21.0], ddof=1), rel=1e-12)
    assert out["n"].dtype == np.int64 and out["n_distinct"].dtype == np.int64
    assert out["phi_mean"].dtype == np.float64


def test_aggregate_steps_single_tap_has_nan_spread() -> None:
    out = steps.aggregate_steps(_hand_table(), taps_averaged=1)
    assert (out["n"] == 1).all()
    assert out[["phi_sem", "V_var", "phi_autocorr1"]].isna().all().all()
    assert out.iloc[0]["phi_mean"] == pytest.approx(0.3)  # the last tap by tap index


def test_steady_summary_drops_the_transient() -> None:
    rows = [
        {
            "tap": t,
            "protocol": "steady",
            "cycle": -1,
            "direction": "steady",
            "gamma_nominal": 1.9,
            "phi": 0.1 * t,
            "V": float(t),
        }
        for t in range(10)
    ]
    out = steps.steady_summary(_taps(rows), transient=4)
    assert len(out) == 1
    assert out["n"].iloc[0] == 6
    assert out["V_mean"].iloc[0] == pytest.approx(np.mean(range(4, 10)), abs=1e-12)
    default = steps.steady_summary(_taps(rows), transient=None)  # min(50, 10 // 2)
    assert default["n"].iloc[0] == 5


def test_pool_cycles_equals_variance_of_the_pooled_taps() -> None:
    rng = np.random.default_rng(3)
    rows = []
    for cycle in range(3):
        for t in range(4 + cycle):
            rows.append(
                {
                    "tap": 100 * cycle + t,
                    "cycle": cycle,
                    "step": 2 * cycle,
                    "phi": rng.random(),
                    "V": rng.normal(20.0 + cycle, 1.0),
                }
            )
    taps = _taps(rows)
    pooled = steps.pool_cycles(steps.aggregate_steps(taps, taps_averaged=10))
    assert len(pooled) == 1
    assert pooled["n"].iloc[0] == len(taps)
    assert pooled["V_var"].iloc[0] == pytest.approx(np.var(taps["V"], ddof=1), rel=1e-10)
    assert pooled["phi_mean"].iloc[0] == pytest.approx(taps["phi"].mean(), rel=1e-12)


def test_pooled_fluctuations_pool_every_tap_and_jackknife_over_instances() -> None:
    """sigma_V^2 of all instances, cycles and branches pooled equals the variance of the raw
    taps (rtol 1e-10), and its s.e. equals the delete-one-instance jackknife done by hand."""
    rng = np.random.default_rng(5)
    raw, rows = [], []
    for instance, cycle, direction in itertools.product(range(4), range(2), ("down", "up")):
        n = 2 + instance  # unequal steps, so the pooling must weight by taps
        v = rng.normal(20.0 + 0.3 * instance, 1.0 + 0.2 * cycle, size=n)
        phi = rng.random(n)
        raw.append(pd.DataFrame({"instance": instance, "V": v, "phi": phi}))
        rows.append(
            {
                "scene": "s",
                "H": 1.78,
                "N": 22,
                "mu": 0.5,
                "frictional": True,
                "direction": direction,
            }
            | {"gamma_nominal": 5.0, "instance": instance, "cycle": cycle, "n": n}
            | {"phi_mean": phi.mean(), "V_mean": v.mean(), "V_var": np.var(v, ddof=1)}
        )
    taps = pd.concat(raw, ignore_index=True)
    out = steps.pooled_fluctuations(pd.DataFrame(rows))
    assert len(out) == 1 and out["direction"].iloc[0] == "both"
    assert out["n"].iloc[0] == len(taps) and out["instances"].iloc[0] == 4
    assert out["V_var"].iloc[0] == pytest.approx(np.var(taps["V"], ddof=1), rel=1e-10)
    assert out["phi_mean"].iloc[0] == pytest.approx(taps["phi"].mean(), rel=1e-12)
    loo = np.array([np.var(taps.V[taps.instance != k], ddof=1) for k in range(4)])
    jackknife = math.sqrt(3 / 4 * ((loo - loo.mean()) ** 2).sum())
    assert out["V_var_std"].iloc[0] == pytest.approx(jackknife, rel=1e-9)


def test_pooled_moments_is_one_pooling_for_tables_and_arrays() -> None:
    """The pooling behind pool_cycles, pooled_fluctuations and the claims' bootstrap: on arrays
    (groups on the last axis) and on a table (groupby) it gives the raw taps' mean and ddof=1
    variance (rtol 1e-10), and exactly 0 for a group of identical taps (a locked chain)."""
    rng = np.random.default_rng(11)
    taps = [rng.normal(20.0, 0.1, size=m) for m in (1, 3, 5)]
    n = np.array([float(len(t)) for t in taps])
    v = np.array([t.mean() for t in taps])
    var = np.array([np.var(t, ddof=1) if len(t) > 1 else np.nan for t in taps])
    phi = rng.random(3)
    locked = (np.full(3, 4.0), np.full(3, 0.7), np.full(3, 23.0 + 1 / 3), np.zeros(3))
    rows = np.stack([(n, phi, v, var), locked])  # (group, column, step)

    def along_steps(x):
        return x.sum(axis=-1, keepdims=True)

    arrays = steps.pooled_moments(*(rows[:, c] for c in range(4)), total=along_steps)
    table = pd.DataFrame(
        {"g": np.repeat([0, 1], 3)}
        | {c: rows[:, i].ravel() for i, c in enumerate(("n", "phi", "V", "var"))}
    )
    tabled = steps.pooled_moments(
        *(table[c] for c in ("n", "phi", "V", "var")),
        total=lambda x: x.groupby(table["g"]).transform("sum"),
    )
    every = np.concatenate(taps)
    for result in (
        [a[:, 0] for a in arrays],
        [t.groupby(table["g"]).first().to_numpy() for t in tabled],
    ):
        total, phi_mean, v_mean, v_var = result
        assert total.tolist() == [9.0, 12.0]
        assert phi_mean[0] == pytest.approx((n * phi).sum() / 9.0, rel=1e-12)
        assert v_mean[0] == pytest.approx(every.mean(), rel=1e-12)
        assert v_var[0] == pytest.approx(np.var(every, ddof=1), rel=1e-10)
        assert v_var[1] == 0.0


def test_locate_minimum_recovers_a_noisy_parabola() -> None:
    rng = np.random.default_rng(7)
    gamma = np.array([1.0, 1.5, 2.2, 3.0, 4.1, 5.0, 6.3, 7.5, 9.0, 12.0, 15.0, 20.0])
    for true in (3.4, 5.6, 8.1):
        phi = 0.7 + 0.002 * (gamma - true) ** 2 + rng.normal(0.0, 2e-4, gamma.size)
        # tolerance 0.25 sqrt(sigma g): noise 2e-4 against a curvature of 2e-3 per unit^2
        assert scaling.locate_minimum(gamma, phi) == pytest.approx(true, abs=0.25)
        # order of the points must not matter
        perm = rng.permutation(gamma.size)
        assert scaling.locate_minimum(gamma[perm], phi[perm]) == pytest.approx(
            scaling.locate_minimum(gamma, phi), abs=1e-12
        )


def test_locate_minimum_falls_back_to_the_lowest_point() -> None:
    gamma = np.arange(1.0, 8.0)
    assert scaling.locate_minimum(gamma, -gamma) == 7.0  # monotone: minimum at the end
    assert scaling.locate_minimum([2.0, 4.0], [0.5, 0.4]) == 4.0  # too few points for a parabola


def test_scale_curves_maps_each_curve_onto_unit_range() -> None:
    g = np.linspace(1.0, 20.0, 12)
    curves = pd.concat(
        [
            pd.DataFrame(
                {
                    "scene": s,
                    "H": h,
                    "frictional": False,
                    "direction": "down",
                    "gamma_nominal": g,
                    "phi_mean": a + b * (g - m) ** 2,
                }
            )
            for s, h, a, b, m in (("A", 1.48, 0.6, 1e-3, 5.0), ("B", 1.846, 0.7, 3e-3, 8.0))
        ]
    )
    out = scaling.scale_curves(curves)
    for scene, m in (("A", 5.0), ("B", 8.0)):
        c = out[out["scene"] == scene]
        assert c["phi_scaled"].min() == pytest.approx(0.0, abs=1e-12)
        assert c["phi_scaled"].max() == pytest.approx(1.0, abs=1e-12)
        assert c["gamma_min"].iloc[0] == pytest.approx(m, abs=1e-6)  # exact parabola


def test_canonical_samples_give_back_lam_chi_and_pass_the_g_test() -> None:
    rng = np.random.default_rng(11)
    for lam in (0.35, 0.7):
        v = ba.sample_volumes(N, H, lam, 3000, rng)
        res = et.canonical_gof(v, N, H)
        assert abs(res["lam_chi"] - lam) < 3.0 * res["lam_chi_err"]
        assert res["p"] > 0.01
        assert res["dof"] >= 2


def test_distorted_histogram_fails_the_g_test() -> None:
    rng = np.random.default_rng(12)
    # an equal mixture of two compactivities is no single canonical law
    p = 0.5 * ba.canonical_pmf(N, H, 0.3) + 0.5 * ba.canonical_pmf(N, H, 0.7)
    v = rng.choice(ba.allowed_states(N, H)["V"].to_numpy(), size=3000, p=p)
    assert et.canonical_gof(v, N, H)["p"] < 1e-3


def test_volume_off_the_stable_range_has_zero_probability() -> None:
    v = np.append(ba.sample_volumes(N, H, 0.5, 200, 1), ba.exact_volume(N, 15, H))
    res = et.canonical_gof(v, N, H)
    assert res["p"] == 0.0 and math.isinf(res["G"])


@pytest.mark.parametrize("n_disks", range(2, 13))
def test_arrangement_counts_match_brute_force_over_all_gap_sequences(n_disks: int) -> None:
    seqs = np.array(list(itertools.product([0, 1], repeat=n_disks - 1)), dtype=bool)
    stable = np.array([ba.is_stable(s.astype(int).tolist()) for s in seqs])
    assert np.array_equal(et.is_stable_arrangement(seqs), stable)
    for M in range(n_disks):
        brute = seqs[stable & (seqs.sum(axis=1) == M)]
        assert et.count_arrangements(n_disks, M) == len(brute) == ba.omega(n_disks, M)
        assert len(et.enumerate_arrangements(n_disks, M)) == len(brute)
        if len(brute):
            assert np.allclose(et.stacked_position_probability(n_disks, M), brute.mean(axis=0))
            joint = brute.T.astype(float) @ brute / len(brute)
            assert np.allclose(et.stacked_pair_probability(n_disks, M), joint)
            counts = np.bincount(et.pattern_counts(brute))
            pmf = et.pattern_count_pmf(n_disks, M)
            assert np.allclose(pmf[: counts.size], counts / len(brute))
            assert pmf[counts.size :].sum() == 0.0


def test_uniform_arrangements_pass_the_flat_measure_test() -> None:
    rng = np.random.default_rng(5)
    codes = [c for M in (2, 3, 4, 5) for c in syn.uniform_codes(N, M, 150, rng)]
    res = et.flat_measure_test(codes)
    assert res["n_tested"] == len(codes) and res["n_unstable"] == 0
    assert res["position_dof"] > 10 and res["pair_dof"] >= 2
    assert res["p"] > 0.01


def test_bottom_biased_arrangements_fail_the_flat_measure_test() -> None:
    rng = np.random.default_rng(6)
    codes = [c for M in (3, 4) for c in syn.bottom_biased_codes(N, M, 150, rng)]
    res = et.flat_measure_test(codes)
    assert res["position_p"] < 1e-3
    assert res["p"] < 1e-3


def test_unstable_arrangements_are_counted_not_tested() -> None:
    unstable = ["s" + "z" * (N - 2), "zss" + "z" * (N - 4)]  # stacked bottom gap; adjacent pair
    codes = [*unstable, *syn.uniform_codes(N, 3, 50, np.random.default_rng(1))]
    res = et.flat_measure_test(codes)
    assert res["n_unstable"] == 2 and res["n_tested"] == 50


def test_exact_fluctuations_approach_the_large_n_formula() -> None:
    n_big = 400
    curve = et.exact_fluctuation_curve(n_big, H, num=801)
    peak = float(ba.volume_variance_per_disk(ba.theta_sigma_max(H), H)) * n_big
    # finite-N corrections are O(1/N): 5% at N = 400
    assert curve["V_var"].max() == pytest.approx(peak, rel=0.05)
    assert (curve["V_var"] >= 0).all()
