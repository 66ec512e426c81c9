"""The rigid-limit fit and the paired bootstrap of the many-pour study (analysis/rigid_limit.py)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from analysis.rigid_limit import paired_bootstrap_means, rigid_limit

YOUNGS = np.array([1e7, 1e8, 4e8, 1.6e9])


def test_fit_over_the_stiffest_three_ignores_a_soft_setting_off_the_asymptote():
    phi_inf, slope = 0.72, 30.0
    means = phi_inf + slope * YOUNGS**-0.4
    means[0] -= 0.02  # the softest setting selects other packings (as fast does at Gamma = 10)
    sems = np.full(4, 0.002)
    assert rigid_limit(means, sems, YOUNGS, points=3) == pytest.approx(phi_inf, abs=1e-12)
    assert abs(rigid_limit(means, sems, YOUNGS, points=None) - phi_inf) > 0.005


def test_one_setting_is_its_own_limit():
    assert rigid_limit(np.array([0.7]), np.array([0.002]), np.array([4e8])) == 0.7


def test_bootstrap_error_of_a_mean_is_the_standard_error():
    rng = np.random.default_rng(1)
    v = pd.Series(rng.normal(0.7, 0.03, 400), index=range(400))
    boot = paired_bootstrap_means({"a": v}, np.random.default_rng(2), 2000)["a"]
    assert boot.std(ddof=1) == pytest.approx(v.std(ddof=1) / math.sqrt(len(v)), rel=0.1)


def test_pairing_is_kept_for_shared_pours():
    rng = np.random.default_rng(3)
    a = pd.Series(rng.normal(0.7, 0.03, 300), index=range(300))
    b = a + rng.normal(0.0, 0.003, 300)  # the same pours, mostly the same packings
    boot = paired_bootstrap_means({"a": a, "b": b}, np.random.default_rng(4), 2000)
    diff = boot["b"] - boot["a"]
    paired = (b - a).std(ddof=1) / math.sqrt(300)  # 0.0002; unpaired it would be 0.0025
    assert diff.std(ddof=1) == pytest.approx(paired, rel=0.15)


def test_a_pour_counts_only_at_the_settings_that_ran_it():
    rng = np.random.default_rng(5)
    a = pd.Series(rng.normal(0.7, 0.03, 300), index=range(300))
    b = pd.Series(rng.normal(0.6, 0.03, 100), index=range(100))  # ran the first 100 pours
    boot = paired_bootstrap_means({"a": a, "b": b}, np.random.default_rng(6), 2000)
    assert boot["b"].mean() == pytest.approx(b.mean(), abs=0.001)
    assert boot["b"].std(ddof=1) == pytest.approx(b.std(ddof=1) / 10, rel=0.15)
