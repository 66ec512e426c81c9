"""Per-tap geometry of a settled column: gaps, volume V, packing fraction phi, gap classes.

Positions in sigma (disk diameter 1), y measured up from the base. Volume convention (shared with
analysis.bowles_ashwin): V = H (1 + sum of vertical centre-to-centre gaps), the column height from
the bottom of the lowest disk to the top of the highest times the width; phi = N (pi/4) / V.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

ZIGZAG, STACKED, OTHER = "z", "s", "x"
GAP_TOLERANCE = 1e-3  # sigma: a gap within this of a model value is that model value

H_MAX: float = 1.0 + math.sqrt(0.75)
"""Widest channel (sigma) in which only nearest neighbours touch: beyond it disks could pass."""


def check_width(h: float) -> float:
    """H as a float if 1 < H < H_MAX (the single-file channel), else ValueError naming H."""
    h = float(h)
    if not 1.0 < h < H_MAX:
        raise ValueError(f"channel width H={h} outside the model's range 1 < H < {H_MAX:.6f}")
    return h


def zigzag_gap(h: float) -> float:
    """Vertical centre gap (sigma) of touching disks on opposite walls, sqrt((2 - H) H)."""
    h = check_width(h)
    return math.sqrt((2.0 - h) * h)


def vertical_gaps(y: NDArray[np.float64]) -> NDArray[np.float64]:
    """Centre-to-centre vertical distances of consecutive disks, bottom to top (N - 1 values)."""
    return np.diff(np.sort(np.asarray(y, dtype=np.float64)))


def column_volume(y: NDArray[np.float64], h: float) -> float:
    """V = H (1 + y_top - y_bottom) for disk centres y."""
    y = np.asarray(y, dtype=np.float64)
    return float(h * (1.0 + y.max() - y.min()))


def packing_fraction(n: int, volume: float) -> float:
    return n * math.pi / 4.0 / volume


def classify_gaps(gaps: NDArray[np.float64], h: float, tol: float = GAP_TOLERANCE) -> str:
    """One letter per gap: z (zigzag, sqrt((2-H)H)), s (stacked, 1) or x (neither, within tol)."""
    z = zigzag_gap(h)
    gaps = np.asarray(gaps, dtype=np.float64)
    codes = np.full(gaps.shape, OTHER, dtype="<U1")
    codes[np.abs(gaps - z) <= tol] = ZIGZAG
    codes[np.abs(gaps - 1.0) <= tol] = STACKED
    return "".join(codes.tolist())


def nearest_class_counts(gaps: NDArray[np.float64], h: float) -> int:
    """Number of stacked gaps when each gap is assigned to the nearer model value."""
    z = zigzag_gap(h)
    gaps = np.asarray(gaps, dtype=np.float64)
    return int(np.count_nonzero(np.abs(gaps - 1.0) < np.abs(gaps - z)))


def wall_overlap(x: NDArray[np.float64], y: NDArray[np.float64], h: float) -> float:
    """Largest penetration of a disk (radius 1/2) into a side wall or the base (sigma)."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    pen = np.concatenate([0.5 - x, x - (h - 0.5), 0.5 - y])
    return float(max(pen.max(), 0.0))


def pair_overlap(x: NDArray[np.float64], y: NDArray[np.float64]) -> float:
    """Largest overlap 1 - |r_i - r_j| of vertically consecutive disks.

    Near H = 1 + sqrt(3/4) next-nearest disks touch too; the runner's invariant checks all pairs.
    """
    order = np.argsort(y)
    xs, ys = np.asarray(x)[order], np.asarray(y)[order]
    dist = np.hypot(np.diff(xs), np.diff(ys))
    return float(max((1.0 - dist).max(initial=0.0), 0.0))


def rigid_gaps(x: NDArray[np.float64], y: NDArray[np.float64], h: float) -> NDArray[np.float64]:
    """Vertical gaps of the same packing with the soft-contact overlaps removed geometrically.

    Disks pressed into a wall are put back on it (x clamped to [1/2, H - 1/2]); each pair closer
    than touching is moved apart along y to exactly touch, sqrt(1 - dx^2); pairs not in contact
    keep their gap. A frictionless packing maps onto exact model gaps (zigzag or stacked).
    """
    order = np.argsort(y)
    xs = np.clip(np.asarray(x, dtype=np.float64)[order], 0.5, h - 0.5)
    gaps = np.diff(np.asarray(y, dtype=np.float64)[order])
    dx = np.abs(np.diff(xs))
    touching = np.hypot(dx, gaps) < 1.0
    return np.where(touching, np.sqrt(np.clip(1.0 - dx**2, 0.0, None)), gaps)


def rigid_volume(x: NDArray[np.float64], y: NDArray[np.float64], h: float) -> float:
    """V = H (1 + sum of the overlap-free gaps), the rigid-limit volume of a settled packing."""
    return float(h * (1.0 + rigid_gaps(x, y, h).sum()))


def order_preserved(ids: NDArray[np.int64], y: NDArray[np.float64]) -> bool:
    """Disks keep their initial bottom-to-top order (ids were assigned bottom to top)."""
    return bool(np.all(np.diff(np.asarray(ids)[np.argsort(y, kind="stable")]) > 0))
