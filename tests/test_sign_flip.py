"""The sign-flip test of the largest |z| over Gamma (analysis.sign_flip): its level under a null
with Gammas correlated within a chain, its power on one Gamma's offset, and its edge cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from analysis.sign_flip import MAX_ENUMERATED, sign_flip_max_z


def correlated_null(rng: np.random.Generator, units: int, gammas: int = 16) -> np.ndarray:
    """Differences with no mean at any Gamma, strongly correlated over Gamma within a unit (a
    unit's own offset plus an AR(1) walk): the case where per-Gamma z-scores mislead."""
    offset = 0.002 * rng.standard_normal((units, 1))
    walk = np.zeros((units, gammas))
    for g in range(gammas):
        prev = walk[:, g - 1] if g else 0.0
        walk[:, g] = 0.8 * prev + 0.001 * rng.standard_normal(units)
    return offset + walk


@pytest.mark.parametrize("units", [10, 30])
def test_the_level_is_the_nominal_one_with_gammas_correlated(units):
    """300 null scenes: the share with p < 0.05 is 0.05 within three binomial s.e. (0.038),
    for enumerated (10 units) and drawn (30) sign patterns."""
    rng = np.random.default_rng(units)
    p = np.array([sign_flip_max_z(correlated_null(rng, units), seed=k).p_value for k in range(300)])
    rejected = float(np.mean(p < 0.05))
    assert abs(rejected - 0.05) <= 3.0 * math.sqrt(0.05 * 0.95 / 300), rejected
    # and the test is not one with no power: p spreads over (0, 1] under the null
    assert 0.3 < float(np.median(p)) < 0.7


def test_one_gammas_offset_is_found_where_it_is():
    rng = np.random.default_rng(3)
    d = correlated_null(rng, 20)
    d[:, 5] += 0.004  # about 5 s.e. of the column's mean
    test = sign_flip_max_z(d, seed=1)
    assert test.at == 5 and test.p_value < 0.01 and test.max_z > test.critical


def test_the_smallest_p_is_set_by_the_units():
    rng = np.random.default_rng(4)
    d = correlated_null(rng, 4) + 1.0  # every unit far above zero at every Gamma
    test = sign_flip_max_z(d)
    # of 16 sign patterns only all-plus and all-minus reach the observed |z|
    assert test.smallest_p == test.p_value == pytest.approx(2 / 16)
    many = sign_flip_max_z(correlated_null(rng, MAX_ENUMERATED + 8), seed=2)
    assert many.smallest_p == pytest.approx(1 / 4097)


def test_locked_chains_and_identical_units_are_edge_cases_not_errors():
    zero = sign_flip_max_z(np.zeros((8, 16)))
    assert (zero.max_z, zero.p_value) == (0.0, 1.0)
    same = np.zeros((8, 16))
    same[:, 3] = 0.0046  # every chain the same packing change at one Gamma
    test = sign_flip_max_z(same)
    assert test.max_z == math.inf and test.at == 3 and test.p_value == pytest.approx(2 / 256)


def test_a_unit_missing_a_gamma_counts_at_the_others():
    rng = np.random.default_rng(6)
    d = correlated_null(rng, 9)
    d[0, 2] = np.nan
    column = d[1:, 2]
    expected = abs(column.mean()) / (column.std(ddof=1) / math.sqrt(len(column)))
    full = np.abs(np.nanmean(d, axis=0)) / (
        np.nanstd(d, axis=0, ddof=1) / np.sqrt((~np.isnan(d)).sum(axis=0))
    )
    test = sign_flip_max_z(d)
    assert full[2] == pytest.approx(expected, rel=1e-12)
    assert test.max_z == pytest.approx(full.max(), rel=1e-9)
