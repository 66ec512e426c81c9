"""The exact Bowles-Ashwin Edwards-ensemble model of a narrow 2D column of frictionless disks.

Units: lengths in disk diameters (sigma = 1), "volumes" are 2D areas in sigma^2, entropies in units
of lambda (the Edwards analogue of Boltzmann's constant, set to 1), so ``compactivity`` returns
lambda*chi in sigma^2 and the canonical weights are ``exp(-V / (lambda*chi))``.

Geometry
--------
Disks sit in a channel of width ``1 < H < 1 + sqrt(3/4)``: every disk touches exactly one wall and
its neighbour below and above.  Consecutive disks form one of two pairs:

* zigzag (gap 0): touching disks on opposite walls, vertical centre gap ``z(H) = sqrt((2 - H) H)``;
* stacked (gap 1): disks on the same wall, vertical centre gap 1.

Large-N ensemble (paper section 2, eqs 1-3)
-------------------------------------------
With ``theta = M/N`` the fraction of stacked gaps, ``V/N = H [z (1 - theta) + theta]``,
``phi = (pi/4) N / V`` (the paper's ``phi = 4 pi N / V`` is a typo for this), the entropy per disk
``S/(lambda N) = (1-theta)ln(1-theta) - (1-2theta)ln(1-2theta) - theta ln theta`` (maximal at
``theta = 1/2 - sqrt(5)/10``), the compactivity ``chi = dV/dS`` (eq. 2) and the volume variance
``sigma_V^2 = lambda chi^2 dV/dchi`` (eq. 3), which is maximal at ``theta = 1/2 - sqrt(3)/6`` for
every H (the H-dependence is the prefactor ``H^2 (1 - z)^2`` only).

Finite-N open column on a flat base: which gap sequences are mechanically stable
------------------------------------------------------------------------------------
N disks, gaps ``g_1 .. g_{N-1}`` counted from the bottom, each 0 (zigzag) or 1 (stacked).  A
frictionless disk is held by three normal forces: its wall (horizontal) and one support from below
and one load from above.  It is stable only if at least one of the two vertical-ish forces is
*oblique*, i.e. comes from a zigzag neighbour: that force presses the disk into its wall, so moving
the disk away from the wall compresses a contact and costs energy.  If both are *along the wall*
(vertical), pushing the disk sideways by ``d`` lets everything above it drop by ``~d^2/2``, which
lowers the potential energy: the disk buckles out (negative stiffness, no friction to stop it).

* Interior disk i: its two forces come from gaps ``g_{i-1}`` and ``g_i``, so no two consecutive
  stacked gaps (Bowles-Ashwin's rule).
* Top disk: its load is gravity, which is vertical - the same as a stacked neighbour above.  A top
  disk balanced on a disk at its own wall rolls off into the groove, so ``g_{N-1} = 0``.
* Bottom disk: its support is the flat base, whose normal is vertical - the base acts like a mirror
  image disk straight below, i.e. a stacked neighbour.  If ``g_1`` were stacked, the bottom disk
  would carry the column's weight between two vertical forces; a sideways nudge along the
  frictionless base squeezes it out toward the other wall while the disk above slides down its
  wall, so ``g_1 = 0`` as well.  (The first specification of this module allowed any first gap,
  giving ``C(N-1-M, M)``; the force argument says the base acts like a stacked neighbour exactly
  as gravity does at the top, and the module follows the argument.)

Hence a stable column is a string of N-1 gaps that starts and ends with a zigzag and has no two
adjacent stacked gaps; the N-3 interior gaps hold M non-adjacent ones:
``Omega(N, M) = C(N - 2 - M, M)`` for ``0 <= M <= (N - 2) // 2``.  ``is_stable`` checks the rules
disk by disk and the tests compare it with ``omega`` by brute force.  Mirror images (which wall the
bottom disk touches) are a global factor 2 and are not counted.

Volume convention of the simulations: ``V = H (1 + sum of vertical gaps)``, the channel width times
the rigid column height from the bottom of the lowest disk to the top of the highest, so
``V_M = H (1 + (N - 1 - M) z + M)``, linear in M with slope ``H (1 - z)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray

from analysis.geometry import check_width, zigzag_gap

# scipy is imported in the functions that use it: every engine job imports this module (through
# tapcolumn.config, for THETA_SMAX) and would spend half a second loading it for nothing

THETA_SMAX: float = 0.5 - math.sqrt(5.0) / 10.0
"""Fraction of stacked gaps where S/(lambda N) is maximal (root of 5 theta^2 - 5 theta + 1)."""

FloatOrArray = float | NDArray[np.float64]


def _check_n(N: int) -> int:
    if int(N) != N or N < 2:
        raise ValueError(f"number of disks N={N} must be an integer >= 2")
    return int(N)


def _scalar_or_array(x: NDArray[np.float64]) -> FloatOrArray:
    # scalar in, float out: keeps JSON and f-strings free of 0-d arrays
    return float(x) if np.ndim(x) == 0 else x


def _stack_cost(H: float) -> float:
    # volume (sigma^2) added per stacked gap: one zigzag gap z replaced by a stacked gap 1
    return H * (1.0 - zigzag_gap(H))


def volume_per_disk(theta: ArrayLike, H: float) -> FloatOrArray:
    """Large-N volume per disk V/N (sigma^2) at stacked fraction theta in [0, 1/2]."""
    z = zigzag_gap(H)
    t = np.asarray(theta, dtype=float)
    return _scalar_or_array(H * (z * (1.0 - t) + t))


def phi_of_theta(theta: ArrayLike, H: float) -> FloatOrArray:
    """Large-N packing fraction (pi/4) N / V (dimensionless) at stacked fraction theta."""
    return _scalar_or_array((math.pi / 4.0) / np.asarray(volume_per_disk(theta, H)))


def theta_of_phi(phi: ArrayLike, H: float) -> FloatOrArray:
    """Large-N stacked fraction at packing fraction phi, the inverse of ``phi_of_theta``.

    Outside [0, 1/2] (phi beyond the large-N limits) it is returned as computed, not clipped.
    """
    z = zigzag_gap(H)
    volume = (math.pi / 4.0) / np.asarray(phi, dtype=float)
    return _scalar_or_array((volume / H - z) / (1.0 - z))


def entropy_per_disk(theta: ArrayLike) -> FloatOrArray:
    """S/(lambda N) (dimensionless), paper eq. 1; 0 at theta = 0 and 1/2, NaN outside [0, 1/2]."""
    from scipy.special import xlogy

    t = np.asarray(theta, dtype=float)
    # xlogy makes 0 ln 0 = 0 at the end points, where the count is a single state
    s = xlogy(1.0 - t, 1.0 - t) - xlogy(1.0 - 2.0 * t, 1.0 - 2.0 * t) - xlogy(t, t)
    s = np.where((t >= 0.0) & (t <= 0.5), s, np.nan)
    return _scalar_or_array(s)


def _entropy_slope(t: NDArray[np.float64]) -> NDArray[np.float64]:
    # d(S/lambda N)/d theta; +inf at theta=0, -inf at theta=1/2, 0 at THETA_SMAX
    with np.errstate(divide="ignore", invalid="ignore"):
        return 2.0 * np.log(1.0 - 2.0 * t) - np.log(1.0 - t) - np.log(t)


def _minus_entropy_curvature(t: NDArray[np.float64]) -> NDArray[np.float64]:
    # -d^2(S/lambda N)/d theta^2 > 0 on (0, 1/2): the denominator of eq. 3
    with np.errstate(divide="ignore"):
        return 4.0 / (1.0 - 2.0 * t) - 1.0 / (1.0 - t) + 1.0 / t


def compactivity(theta: ArrayLike, H: float) -> FloatOrArray:
    """lambda*chi (sigma^2), paper eq. 2 with lambda = 1.

    Positive for theta < THETA_SMAX, negative above (inverted population), +-inf at THETA_SMAX,
    -> 0+ as theta -> 0 and 0- as theta -> 1/2.
    """
    t = np.asarray(theta, dtype=float)
    with np.errstate(divide="ignore"):
        return _scalar_or_array(_stack_cost(H) / _entropy_slope(t))


def volume_variance_per_disk(theta: ArrayLike, H: float) -> FloatOrArray:
    """Canonical volume variance per disk sigma_V^2/N (sigma^4), paper eq. 3 with lambda = 1."""
    t = np.asarray(theta, dtype=float)
    with np.errstate(divide="ignore"):
        return _scalar_or_array(_stack_cost(H) ** 2 / _minus_entropy_curvature(t))


@lru_cache(maxsize=1)
def _theta_sigma_max() -> float:
    from scipy.optimize import brentq

    # sigma_V^2/N = H^2 (1-z)^2 / g(theta): the maximum is the root of g'(theta), free of H
    def g_slope(t: float) -> float:
        return 8.0 / (1.0 - 2.0 * t) ** 2 - 1.0 / (1.0 - t) ** 2 - 1.0 / t**2

    return float(brentq(g_slope, 1e-9, 0.5 - 1e-9, xtol=1e-15, rtol=1e-15))


def theta_sigma_max(H: float) -> float:
    """Stacked fraction where sigma_V^2/N is maximal (dimensionless).

    Independent of H (the width only scales eq. 3 by H^2 (1 - z)^2); the numerical root equals
    1/2 - sqrt(3)/6 = 0.2113..., below THETA_SMAX, i.e. at a denser packing than phi_Smax.
    """
    check_width(H)
    return _theta_sigma_max()


def phi_limits(H: float) -> dict[str, float]:
    """Large-N packing fractions phi_min (theta=1/2), phi_max (theta=0), phi_smax, phi_sigma_max."""
    return {
        "phi_min": float(phi_of_theta(0.5, H)),
        "phi_max": float(phi_of_theta(0.0, H)),
        "phi_smax": float(phi_of_theta(THETA_SMAX, H)),
        "phi_sigma_max": float(phi_of_theta(theta_sigma_max(H), H)),
    }


def is_stable(gaps: Sequence[int]) -> bool:
    """Whether a gap sequence g_1..g_{N-1} (bottom to top; 0 zigzag, 1 stacked) is a stable column.

    Checked disk by disk from the rule in the module docstring, independently of ``omega``: a disk
    buckles when its support from below and its load from above are both vertical.  The base
    counts as a vertical support and gravity as a vertical load.
    """
    if len(gaps) < 1:
        raise ValueError("a column needs at least one gap (N >= 2 disks)")
    if any(g not in (0, 1) for g in gaps):
        raise ValueError(f"gaps must be 0 (zigzag) or 1 (stacked), got {list(gaps)}")
    vertical = [True, *(g == 1 for g in gaps), True]  # base, g_1 .. g_{N-1}, gravity
    return not any(
        below and above for below, above in zip(vertical[:-1], vertical[1:], strict=True)
    )


def omega(N: int, M: int) -> int:
    """Exact number of stable columns of N disks with M stacked gaps: C(N - 2 - M, M), else 0."""
    N = _check_n(N)
    if M < 0 or 2 * M > N - 2:
        return 0
    return math.comb(N - 2 - M, M)


def exact_volume(N: int, M: ArrayLike, H: float) -> FloatOrArray:
    """Volume V_M = H (1 + (N-1-M) z + M) (sigma^2) of a column of N disks with M stacked gaps."""
    N = _check_n(N)
    m = np.asarray(M, dtype=float)
    return _scalar_or_array(H * (1.0 + (N - 1 - m) * zigzag_gap(H) + m))


def _states(N: int, H: float) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
    # M, V_M and ln Omega for every M with Omega > 0, in increasing M (and V)
    N = _check_n(N)
    check_width(H)
    m = np.arange((N - 2) // 2 + 1, dtype=np.int64)
    # exact integers, then log: math.log takes arbitrarily large ints without overflow
    log_omega = np.array([math.log(omega(N, int(k))) for k in m])
    return m, np.asarray(exact_volume(N, m, H), dtype=float), log_omega


def allowed_states(N: int, H: float) -> pd.DataFrame:
    """One row per M with Omega > 0: M, V (sigma^2), phi, omega, log_omega, ordered by M and V.

    ``omega`` is int64 while the counts fit (N up to about 90), else exact Python ints (object
    dtype); ``log_omega`` is always float.
    """
    m, v, log_omega = _states(N, H)
    counts = [omega(N, int(k)) for k in m]
    big = max(counts) > np.iinfo(np.int64).max
    return pd.DataFrame(
        {
            "M": m,
            "V": v,
            "phi": N * (math.pi / 4.0) / v,
            "omega": pd.Series(counts, dtype=object if big else np.int64),
            "log_omega": log_omega,
        }
    )


def _log_pmf(log_omega: NDArray[np.float64], m: NDArray[np.int64], t: float) -> NDArray[np.float64]:
    # ln p_M for weights Omega_M exp(-t M), t = stack_cost / lambda*chi; the M-independent part
    # of V_M cancels in the normalisation, and log-sum-exp keeps huge Omega and |t| finite
    from scipy.special import logsumexp

    log_w = log_omega - t * m
    return log_w - logsumexp(log_w)


def _reduced_beta(lam_chi: float, H: float) -> float:
    if lam_chi == 0.0 or math.isnan(lam_chi):
        raise ValueError(f"lam_chi={lam_chi}: the canonical ensemble needs a nonzero compactivity")
    return 0.0 if math.isinf(lam_chi) else _stack_cost(H) / lam_chi


def canonical_pmf(N: int, H: float, lam_chi: float) -> NDArray[np.float64]:
    """Probabilities Omega exp(-V/lam_chi) / Z over the rows of ``allowed_states(N, H)``.

    lam_chi (sigma^2) may be negative (inverted population, favours loose columns) or +-inf (all
    stable columns equally likely).
    """
    m, _, log_omega = _states(N, H)
    return np.exp(_log_pmf(log_omega, m, _reduced_beta(lam_chi, H)))


def _mean_var_m(
    log_omega: NDArray[np.float64], m: NDArray[np.int64], t: float
) -> tuple[float, float]:
    p = np.exp(_log_pmf(log_omega, m, t))
    mean = float(p @ m)
    return mean, float(p @ (m - mean) ** 2)


def fit_lambda_chi(volumes: ArrayLike, N: int, H: float) -> tuple[float, float]:
    """Maximum-likelihood lam_chi (sigma^2) of the canonical ensemble and its standard error.

    The canonical law is an exponential family in beta = 1/lam_chi with sufficient statistic V,
    so the MLE over all real beta solves E_beta[V] = mean(volumes); observed volumes need not lie on
    the V_M lattice.  Fisher information n Var_beta(V) gives se(beta); the delta method gives
    se(lam_chi) = se(beta) / beta^2.  If mean(volumes) is at or beyond the densest (loosest) state
    the MLE is beta = +inf (-inf): returns (0.0, nan) ((-0.0, nan)).  With a single stable state
    (N < 4) lam_chi is unidentifiable: (nan, nan).
    """
    from scipy.optimize import brentq

    v = np.asarray(volumes, dtype=float).ravel()
    if v.size == 0:
        raise ValueError("fit_lambda_chi needs at least one volume")
    m, _, log_omega = _states(N, H)
    if m.size == 1:
        return math.nan, math.nan
    cost = _stack_cost(H)
    # V is affine in M, so matching mean V is matching the mean number of stacked gaps
    m_obs = (float(v.mean()) - float(exact_volume(N, 0, H))) / cost
    if m_obs <= 0.0:
        return 0.0, math.nan
    if m_obs >= m[-1]:
        return -0.0, math.nan

    def excess(t: float) -> float:
        return _mean_var_m(log_omega, m, t)[0] - m_obs

    # E_t[M] falls monotonically with t; widen a bracket until it straddles the observed mean
    lo, hi = -1.0, 1.0
    while excess(lo) < 0.0 and lo > -1e6:
        lo *= 2.0
    while excess(hi) > 0.0 and hi < 1e6:
        hi *= 2.0
    t = float(brentq(excess, lo, hi, xtol=1e-13, rtol=1e-15))
    var_m = _mean_var_m(log_omega, m, t)[1]
    beta = t / cost
    se_beta = 1.0 / math.sqrt(v.size * var_m * cost**2)
    if beta == 0.0:
        return math.inf, math.inf
    return 1.0 / beta, se_beta / beta**2


def sample_volumes(
    N: int,
    H: float,
    lam_chi: float,
    size: int,
    rng: np.random.Generator | int | None = None,
) -> NDArray[np.float64]:
    """``size`` volumes (sigma^2) drawn independently from ``canonical_pmf(N, H, lam_chi)``."""
    _, v, _ = _states(N, H)
    return np.random.default_rng(rng).choice(v, size=size, p=canonical_pmf(N, H, lam_chi))


def summary(H: float, N: int) -> dict[str, object]:
    """JSON-ready numbers of the model for one column (what ``tapcolumn analytic`` prints).

    phi_min, phi_max, phi_smax, phi_sigma_max, theta_smax and theta_sigma_max are large-N values;
    phi_min_exact and phi_max_exact are the extremes of this N; volumes (sigma^2), omega and
    phi_exact are per allowed M, in increasing M (so increasing V, decreasing phi).
    """
    states = allowed_states(N, H)
    limits = phi_limits(H)
    phi_exact = [float(p) for p in states["phi"]]
    return {
        "H": float(H),
        "N": int(N),
        "phi_min": limits["phi_min"],
        "phi_max": limits["phi_max"],
        "phi_smax": limits["phi_smax"],
        "theta_smax": THETA_SMAX,
        "theta_sigma_max": theta_sigma_max(H),
        "phi_sigma_max": limits["phi_sigma_max"],
        "phi_min_exact": min(phi_exact),
        "phi_max_exact": max(phi_exact),
        "volumes": [float(x) for x in states["V"]],
        "omega": [int(x) for x in states["omega"]],
        "phi_exact": phi_exact,
    }
