"""The Pareto front of an accuracy-cost study: the settings no other beats on both counts."""

from __future__ import annotations

import numpy as np


def pareto_front(cost: np.ndarray, error: np.ndarray) -> np.ndarray:
    """True where no other point is at most as costly and at most as wrong, and better in one."""
    cost, error = np.asarray(cost, dtype=float), np.asarray(error, dtype=float)
    no_worse = (cost[None, :] <= cost[:, None]) & (error[None, :] <= error[:, None])
    better = (cost[None, :] < cost[:, None]) | (error[None, :] < error[:, None])
    return ~(no_worse & better).any(axis=1)
