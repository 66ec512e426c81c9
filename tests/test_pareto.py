"""The Pareto front of the accuracy-cost studies (analysis/pareto.py)."""

from __future__ import annotations

import numpy as np

from analysis.pareto import pareto_front


def test_front_keeps_exactly_the_undominated_settings():
    cost = np.array([0.2, 0.5, 0.6, 1.0, 1.5, 1.5])
    error = np.array([0.020, 0.025, 0.007, 0.006, 0.006, 0.001])
    # 0.5 is beaten by 0.2 on both; 1.5/0.006 by 1.0/0.006 (as wrong, cheaper)
    assert pareto_front(cost, error).tolist() == [True, False, True, True, False, True]


def test_ties_on_both_counts_are_both_on_the_front():
    assert pareto_front(np.array([1.0, 1.0]), np.array([0.01, 0.01])).all()
