"""Fig. 5 from independent pours (study fig5_pours): every kept tap's volume in the pour record,
the canonical fit with its jackknife error over pours, the histograms on the model's lattice and
the summary's files. Engine-free on synthetic runs drawn from the canonical law
(analysis.bowles_ashwin.sample_volumes); end to end (marker `workflow`) the study at N = 8 under
Snakemake, both engines, in seconds."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from test_studies import REPO, fake_taps, snakemake, tiny_fig5_pours

from analysis import bowles_ashwin as ba
from analysis import ensemble_tests as et
from analysis import pour_canonical, pour_stats
from tapcolumn.studies import cache, spec, summarise

H, N = 1.846, 24
LAM = 0.45  # sigma^2, the law the synthetic taps are drawn from


def runs_of(
    volumes: list[np.ndarray],
    mu: float = 1e-5,
    gamma: float = 5.1,
    setting: str = "box2d",
    record: bool = True,
) -> pd.DataFrame:
    """A runs table of one (setting, mu, Gamma) cell: pour k kept the taps volumes[k]; record
    False: the records of before V_rigid_taps (the column absent)."""
    rows = []
    for k, v in enumerate(volumes):
        row = {
            "study": "fig5_pours",
            "setting": setting,
            "engine": "box2d" if setting == "box2d" else "liggghts",
            "H": H,
            "N": N,
            "mu": mu,
            "gamma": gamma,
            "seed": 1001 + k,
            "failure": "",
            "kept": len(v),
            "V_rigid_mean": float(np.mean(v)),
            "cpu_per_tap": 0.2,
            "wall_seconds": 3.0,
        }
        if record:
            row["V_rigid_taps"] = pour_stats.format_volumes(v)
        rows.append(row)
    return pd.DataFrame(rows)


def canonical_pours(pours: int, taps: int, seed: int, lam: float = LAM) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [ba.sample_volumes(N, H, lam, taps, rng) for _ in range(pours)]


def test_pour_record_keeps_every_kept_taps_volume_bit_for_bit(tmp_path):
    taps = fake_taps(np.random.default_rng(8), 7)
    taps["V_rigid"] = ba.exact_volume(N, np.array([0, 3, 1, 4, 4, 2, 5]), H)
    rec = pour_stats.pour_record(taps, transient=2)
    assert rec["kept"] == 5
    back = pour_stats.tap_volumes(rec)
    assert back.tolist() == taps.V_rigid.iloc[2:].tolist()  # exact, not to a tolerance
    # through the cache's CSV and back: still the lattice volumes, bit for bit
    c = spec.validate(
        {
            "studies": {
                "s": {
                    "taps": 7,
                    "transient": 2,
                    "settings": {"box2d": {"engine": "box2d"}},
                    "cells": [{"H": H, "mu": 1e-5, "gamma": 5.1}],
                    "pours": {"count": 1},
                }
            }
        }
    )["s"].cells[0]
    key = {"study": "s", "setting": c.setting, "cell": c.cell, "fingerprint": c.fingerprint()}
    cache.append_row(tmp_path / "c.csv", key | {"seed": 1} | rec)
    row = cache.read_rows(tmp_path / "c.csv", c).iloc[0]
    assert pour_stats.tap_volumes(row).tolist() == taps.V_rigid.iloc[2:].tolist()
    assert (et.state_index(pour_stats.tap_volumes(row), N, H) == [1, 4, 4, 2, 5]).all()


def test_records_before_tap_volumes_give_their_taps_only_when_one_was_kept():
    assert pour_stats.tap_volumes({"kept": 1, "V_rigid_mean": 25.5}).tolist() == [25.5]
    empty = {"kept": 1, "V_rigid_mean": 25.5, "V_rigid_taps": ""}
    assert pour_stats.tap_volumes(empty).tolist() == [25.5]
    assert pour_stats.tap_volumes({"kept": 3, "V_rigid_mean": 25.5}) is None
    with pytest.raises(ValueError, match="V_rigid_taps: 2 volumes for kept = 3"):
        pour_stats.tap_volumes({"kept": 3, "V_rigid_taps": "25.5 26.0"})


def test_canonical_taps_give_back_their_lam_chi_and_the_jackknife_agrees_with_fisher():
    """Taps drawn independently from the canonical law at lam_chi = 0.45: the fit is within 3
    s.e. of it, the G-tests do not reject the law, and with no correlation inside a pour the
    jackknife over pours and the Fisher error agree (within 25 %, the jackknife's own scatter
    at 200 pours is ~5 %)."""
    runs = runs_of(canonical_pours(200, 5, seed=3))
    row = pour_canonical.steady_state_table(runs).iloc[0]
    assert row.pours == 200 and row.taps == 1000 and row.pours_without_taps == 0
    assert abs(row.lam_chi - LAM) < 3 * row.lam_chi_se
    assert 0.75 < row.lam_chi_se / row.lam_chi_se_fisher < 1.25
    assert row.p > 0.001 and row.p_one_per_pour > 0.001
    assert row.paper_lam_chi == 0.58  # the paper's Fig. 5 value at Gamma = 5.1


def test_taps_locked_in_their_pour_have_a_jackknife_error_sqrt_taps_larger():
    """Each pour keeps one packing through its 5 taps (the deterministic chains' case): 200
    independent samples, not 1000, so the honest error is sqrt(5) times the Fisher one
    (within 20 %), and the fit is still within 3 of those errors."""
    locked = [np.repeat(v[:1], 5) for v in canonical_pours(200, 1, seed=4)]
    row = pour_canonical.steady_state_table(runs_of(locked, gamma=1.9)).iloc[0]
    assert row.taps == 1000
    assert row.lam_chi_se / row.lam_chi_se_fisher == pytest.approx(math.sqrt(5), rel=0.2)
    assert abs(row.lam_chi - LAM) < 3 * row.lam_chi_se
    assert row.paper_lam_chi == 0.52  # the paper's Fig. 5 value at Gamma = 1.9


def test_histograms_are_the_state_frequencies_and_the_fitted_pmf():
    pours = canonical_pours(60, 5, seed=5)
    frictional = [v + np.random.default_rng(6).uniform(0.05, 0.3, v.size) for v in pours]
    runs = pd.concat(
        [runs_of(pours), runs_of(frictional, mu=0.5), runs_of(pours, setting="accurate")],
        ignore_index=True,
    )
    taps, skipped = pour_canonical.kept_taps(runs)
    assert len(taps) == 3 * 300 and skipped.empty
    table = pour_canonical.steady_state_table(runs)
    hist = pour_canonical.steady_histograms(taps, table)
    keys = list(pour_canonical.STEADY_KEYS)
    sums = hist.groupby(keys).fraction.sum()
    np.testing.assert_allclose(sums, 1.0, atol=1e-12)  # every tap lies within the edges
    v = np.concatenate(pours)
    freq = np.bincount(et.state_index(v, N, H), minlength=len(ba.allowed_states(N, H)))
    smooth = hist[(hist.mu < 1e-3) & (hist.setting == "box2d")]
    at_states = smooth[smooth.M >= 0].sort_values("M")
    np.testing.assert_allclose(at_states.fraction, freq / v.size, atol=1e-12)
    assert smooth[smooth.M < 0].fraction.max() == 0.0  # frictionless taps only on the lattice
    lam = table[(table.mu < 1e-3) & (table.setting == "box2d")].lam_chi.iloc[0]
    np.testing.assert_allclose(at_states.canonical, ba.canonical_pmf(N, H, lam), atol=1e-12)
    assert hist[hist.mu > 1e-3].canonical.isna().all()
    # frictional taps off the lattice: some fall between the states' bins
    assert hist[(hist.mu > 1e-3) & (hist.M < 0)].fraction.sum() > 0.5
    # the densest share is the share of taps in M = 0
    row = table[(table.mu < 1e-3) & (table.setting == "box2d")].iloc[0]
    assert row.densest_share == freq[0] / v.size and row.states == np.count_nonzero(freq)


def test_summary_skips_old_pours_with_several_taps_and_says_so(tmp_path):
    record = spec.study_record(spec.load()["fig5_pours"])
    pours = canonical_pours(30, 5, seed=7)
    old_multi = runs_of(canonical_pours(4, 5, seed=8), record=False).assign(seed=range(1, 5))
    old_single = runs_of(canonical_pours(6, 1, seed=9), record=False).assign(seed=range(5, 11))
    failed = runs_of(canonical_pours(1, 5, seed=10)).assign(seed=99, failure="not settled")
    runs = pd.concat([runs_of(pours), old_multi, old_single, failed], ignore_index=True)
    summarise.fig5_pours(runs, record, tmp_path)
    for name in summarise.OUTPUTS["fig5_pours"]:
        assert (tmp_path / name).stat().st_size > 0, name
    row = pd.read_csv(tmp_path / "fig5_pours.csv").iloc[0]
    # 30 pours of 5 taps and 6 old pours of one tap used; 4 old pours of 5 left out; 1 failed
    assert (row.pours, row.taps, row.pours_without_taps, row.failed_pours) == (36, 156, 4, 1)
    text = (tmp_path / "fig5_pours.md").read_text()
    assert "4 pours were recorded before" in text
    assert f"{row.lam_chi:.3f} ± {row.lam_chi_se:.3f}" in text


@pytest.mark.workflow
@pytest.mark.engine
def test_fig5_pours_target_runs_at_tiny_size_and_stores(tmp_path):
    """The study at N = 8 (LIGGGHTS accurate and Box2D, 2 pours of 2 kept taps per cell):
    every kept tap's rigid volume is in the runs, a frictionless one on the model's lattice of
    N = 8, and the summary's taps are exactly those; store copies the tables."""
    config = tmp_path / "studies_tiny.yaml"
    config.write_text(yaml.safe_dump({"studies": {"fig5_pours": tiny_fig5_pours()}}))
    snakemake(tmp_path, config=config, target="fig5_pours")
    out = tmp_path / "results" / "studies" / "fig5_pours"
    runs = cache.read_table(out / "runs.csv")
    assert len(runs) == 8 and (runs.failure == "").all() and (runs.kept == 2).all()
    lattice = ba.allowed_states(8, H).V.to_numpy()
    for r in runs.itertuples():
        v = np.array([float(x) for x in r.V_rigid_taps.split()])
        assert len(v) == 2 and v.mean() == pytest.approx(r.V_rigid_mean, abs=1e-12)
        if r.mu < 1e-3:
            assert np.abs(v[:, None] - lattice[None, :]).min(axis=1).max() < 1e-9
    table = pd.read_csv(out / "fig5_pours.csv")
    assert sorted(table.setting) == ["accurate", "accurate", "box2d", "box2d"]
    assert (table.taps == 4).all() and (table.pours == 2).all()
    assert table[table.mu < 1e-3].lam_chi.notna().all()
    subprocess.run(
        [
            sys.executable,
            "-m",
            "tapcolumn.studies",
            "store",
            "fig5_pours",
            "--results",
            str(tmp_path / "results" / "studies"),
            "--data",
            str(tmp_path / "data"),
        ],
        check=True,
        cwd=REPO,
    )
    assert sorted(p.name for p in (tmp_path / "data").iterdir()) == sorted(
        ["fig5_pours.csv", "fig5_pours_histograms.csv", "fig5_pours.md", "fig5_pours_runs.csv"]
    )
    assert Path(out / "fig5_pours.png").stat().st_size > 1000
