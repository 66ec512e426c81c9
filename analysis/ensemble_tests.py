"""Tests of the Edwards ensemble on settled frictionless columns: flat measure and canonical law.

Pure functions on arrays of gap codes and volumes (no I/O).  Units: lengths in sigma, volumes
(2D areas) in sigma^2, lam_chi = lambda*chi in sigma^2 (lambda = 1), as in analysis.bowles_ashwin.

Arrangements
------------
A column of N disks has N-1 gaps g_1..g_{N-1} (bottom to top), each zigzag or stacked; the gap code
of a tap spells them 'z'/'s' ('x' = neither, off the model).  The stable arrangements are those
``analysis.bowles_ashwin.is_stable`` accepts: no two adjacent stacked gaps, and a stacked gap only
where a lone stacked gap is stable (``allowed_positions``; for the flat base and free top of the
model that excludes the bottom and top gaps, so ``Omega(N, M) = C(N - 2 - M, M)``).  The rule is
read from ``is_stable`` rather than restated, so these tests follow the model if it changes.

Flat measure at fixed M (Edwards' postulate)
---------------------------------------------
Every stable arrangement with M stacked gaps is equally likely.  Two consequences are tested,
each exactly (arrangements counted combinatorially, no sampling):

* Position profile: the mean over taps of the stacked indicator of each gap (pooled into
  consecutive bins until each bin expects >= ``min_expected`` stacked gaps) against the exact
  uniform probabilities.  The indicators of one tap are not multinomial draws (stacked gaps
  exclude their neighbours and always number M), so the statistic is the Wald/score form
  ``n (ybar - mu)^T Sigma^+ (ybar - mu)`` with the exact uniform covariance ``Sigma``, chi^2 with
  rank(Sigma) (= bins - 1) degrees of freedom.
* Pair correlation: the number of 's?s' patterns per tap (stacked gaps two apart, i.e. separated
  by a single zigzag) is a per-tap category; Pearson chi^2 of its histogram (sparse tail bins
  pooled) against its exact uniform pmf, dof = bins - 1.

Taps of different M are independent, so each statistic is summed over M (and its dof) into one
chi^2 per (scene, Gamma); M values with a single arrangement carry no information and are skipped.
The two tests use the same taps, so their combination is Bonferroni: ``p = min(1, 2 min(p_pos,
p_pair))``.  Observed arrangements that the model calls unstable have probability 0 under the
ensemble; they are counted (``n_unstable``) and excluded from the chi^2 tests.

Canonical law
-------------
``canonical_gof``: each volume is assigned to the nearest lattice volume V_M, lam_chi is fitted by
maximum likelihood (``fit_lambda_chi``) and the M counts are compared with ``n canonical_pmf`` by
a likelihood-ratio G-test (adjacent sparse bins pooled until each expects >= ``min_expected``),
dof = bins - 1 - 1 (one fitted parameter).  Volumes off the stable range (M < 0 or M > M_max) have
probability 0: G = inf, p = 0.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from functools import lru_cache
from itertools import combinations, pairwise

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray
from scipy import stats

from analysis import bowles_ashwin as ba

STACKED, ZIGZAG = "s", "z"
MIN_EXPECTED = 5.0
"""Smallest expected count per bin of the chi^2 and G tests; sparser adjacent bins are pooled."""


# --- counting stable arrangements -------------------------------------------------------------


@lru_cache(maxsize=64)
def _allowed(N: int) -> tuple[int, ...]:
    n_gaps = N - 1
    allowed = []
    for k in range(n_gaps):
        gaps = [0] * n_gaps
        gaps[k] = 1
        if ba.is_stable(gaps):
            allowed.append(k)
    # stability must be "allowed positions, none adjacent" for the counting below to hold
    if allowed and allowed != list(range(allowed[0], allowed[-1] + 1)):
        raise ValueError(f"positions a stacked gap may take are not contiguous: {allowed}")
    return tuple(allowed)


def allowed_positions(N: int) -> NDArray[np.int64]:
    """0-based gap indices (from the bottom) where a lone stacked gap is stable, N disks."""
    return np.array(_allowed(int(N)), dtype=np.int64)


def _segment_count(length: int, m: int) -> int:
    # ways to put m pairwise non-adjacent stacked gaps in `length` consecutive free positions
    if m < 0 or length < 0:
        return 0
    if m == 0:
        return 1
    return math.comb(length - m + 1, m) if length - m + 1 >= m else 0


def count_arrangements(N: int, M: int, stacked: Iterable[int] = ()) -> int:
    """Exact number of stable arrangements of N disks with M stacked gaps including ``stacked``.

    ``stacked`` are 0-based gap indices forced to be stacked; with none this is Omega(N, M).
    """
    forced = sorted(set(int(k) for k in stacked))
    allowed = _allowed(int(N))
    if not allowed:
        return 1 if M == 0 and not forced else 0
    lo, hi = allowed[0], allowed[-1]
    if any(k < lo or k > hi for k in forced) or any(b - a < 2 for a, b in pairwise(forced)):
        return 0
    free = M - len(forced)
    if free < 0:
        return 0
    # free segments between forced gaps, their neighbours excluded
    edges = [lo - 2, *forced, hi + 2]
    lengths = [max(b - a - 3, 0) for a, b in pairwise(edges)]
    # convolve the segments' counts over how many free stacked gaps each takes
    ways = np.zeros(free + 1, dtype=object)
    ways[0] = 1
    for length in lengths:
        seg = np.array([_segment_count(length, j) for j in range(free + 1)], dtype=object)
        ways = np.array(
            [sum(ways[i] * seg[t - i] for i in range(t + 1)) for t in range(free + 1)],
            dtype=object,
        )
    return int(ways[free])


def enumerate_arrangements(N: int, M: int) -> NDArray[np.bool_]:
    """Every stable arrangement of N disks with M stacked gaps: bool array (Omega, N - 1).

    Brute force over the allowed positions (use for N up to ~30); rows in lexicographic order.
    """
    allowed = _allowed(int(N))
    rows = [c for c in combinations(allowed, M) if all(b - a >= 2 for a, b in pairwise(c))]
    out = np.zeros((len(rows), N - 1), dtype=bool)
    for i, c in enumerate(rows):
        out[i, list(c)] = True
    return out


@lru_cache(maxsize=256)
def _position_moments(N: int, M: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    total = count_arrangements(N, M)
    n_gaps = N - 1
    p = np.zeros(n_gaps)
    joint = np.zeros((n_gaps, n_gaps))
    if total == 0:
        return p, joint
    for k in _allowed(N):
        p[k] = count_arrangements(N, M, [k]) / total
        joint[k, k] = p[k]
    for a, b in combinations(_allowed(N), 2):
        joint[a, b] = joint[b, a] = count_arrangements(N, M, [a, b]) / total
    return p, joint


def stacked_position_probability(N: int, M: int) -> NDArray[np.float64]:
    """P(gap k stacked) for k = 0..N-2 under the uniform measure on arrangements with M stacked."""
    return _position_moments(int(N), int(M))[0].copy()


def stacked_pair_probability(N: int, M: int) -> NDArray[np.float64]:
    """P(gaps k and l both stacked), (N-1, N-1), uniform measure at M; diagonal = P(k stacked)."""
    return _position_moments(int(N), int(M))[1].copy()


@lru_cache(maxsize=256)
def _pattern_counts(N: int, M: int) -> tuple[int, ...]:
    # DP along the gaps: state (last gap stacked, gap before stacked, stacked so far, patterns)
    allowed = set(_allowed(N))
    states: dict[tuple[bool, bool, int, int], int] = {(False, False, 0, 0): 1}
    for k in range(N - 1):
        nxt: dict[tuple[bool, bool, int, int], int] = {}
        for (last, before, m, c), w in states.items():
            key = (False, last, m, c)
            nxt[key] = nxt.get(key, 0) + w
            if k in allowed and not last and m < M:
                key = (True, last, m + 1, c + int(before))
                nxt[key] = nxt.get(key, 0) + w
        states = nxt
    cmax = max(M - 1, 0)
    counts = [0] * (cmax + 1)
    for (_, _, m, c), w in states.items():
        if m == M:
            counts[c] += w
    return tuple(counts)


def pattern_count_pmf(N: int, M: int) -> NDArray[np.float64]:
    """Exact pmf of the number of 's?s' patterns per arrangement, uniform measure at M.

    Index c = 0..max(M-1, 0) counts pairs of stacked gaps exactly two apart.
    """
    counts = np.array(_pattern_counts(int(N), int(M)), dtype=float)
    total = counts.sum()
    return counts / total if total > 0 else counts


# --- gap codes -------------------------------------------------------------------------------


def arrangements_from_codes(codes: Sequence[str]) -> NDArray[np.bool_]:
    """Stacked indicators (n, N - 1) of gap codes made only of 'z' and 's' (all the same length)."""
    codes = list(codes)
    if not codes:
        return np.zeros((0, 0), dtype=bool)
    lengths = {len(c) for c in codes}
    if len(lengths) != 1:
        raise ValueError(f"gap codes of different lengths {sorted(lengths)}")
    chars = np.array([list(c) for c in codes])
    if not np.isin(chars, [STACKED, ZIGZAG]).all():
        raise ValueError("gap codes must be on-model ('z'/'s' only)")
    return chars == STACKED


def is_stable_arrangement(arrangements: ArrayLike) -> NDArray[np.bool_]:
    """Row-wise: stacked gaps only at allowed positions and never adjacent (the model's rule)."""
    a = np.asarray(arrangements, dtype=bool)
    if a.size == 0:
        return np.zeros(a.shape[0], dtype=bool)
    N = a.shape[1] + 1
    ok_pos = np.zeros(N - 1, dtype=bool)
    ok_pos[list(_allowed(N))] = True
    adjacent = (a[:, 1:] & a[:, :-1]).any(axis=1)
    return ~adjacent & ~(a & ~ok_pos).any(axis=1)


def pattern_counts(arrangements: ArrayLike) -> NDArray[np.int64]:
    """Number of 's?s' patterns (stacked gaps k and k+2) in each arrangement row."""
    a = np.asarray(arrangements, dtype=bool)
    return (a[:, 2:] & a[:, :-2]).sum(axis=1).astype(np.int64)


# --- chi^2 machinery -------------------------------------------------------------------------


def pool_sparse(expected: ArrayLike, min_expected: float = MIN_EXPECTED) -> list[list[int]]:
    """Groups of adjacent indices whose summed expectation is >= min_expected (greedy, left to
    right; a short remainder joins the last group).  Indices with zero expectation at the ends are
    kept in the nearest group so observed counts there are not lost."""
    e = np.asarray(expected, dtype=float)
    groups: list[list[int]] = []
    current: list[int] = []
    acc = 0.0
    for i, x in enumerate(e):
        current.append(i)
        acc += x
        if acc >= min_expected:
            groups.append(current)
            current, acc = [], 0.0
    if current:
        if groups:
            groups[-1].extend(current)
        else:
            groups.append(current)
    return groups


def _pooled(values: NDArray[np.float64], groups: list[list[int]]) -> NDArray[np.float64]:
    return np.array([values[g].sum() for g in groups], dtype=float)


def _pooled_counts(
    observed: ArrayLike, probabilities: ArrayLike, fitted: int, min_expected: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], int, float | None]:
    """Observed and expected counts with sparse bins pooled, the dof, and the statistic's value
    when it is degenerate (NaN without a degree of freedom, inf for counts where E = 0)."""
    o = np.asarray(observed, dtype=float)
    e = o.sum() * np.asarray(probabilities, dtype=float)
    groups = pool_sparse(e, min_expected)
    o, e = _pooled(o, groups), _pooled(e, groups)
    dof = len(groups) - 1 - fitted
    if dof < 1:
        return o, e, 0, math.nan
    if np.any((e == 0) & (o > 0)):
        return o, e, dof, math.inf
    return o, e, dof, None


def pearson_test(
    observed: ArrayLike,
    probabilities: ArrayLike,
    fitted: int = 0,
    min_expected: float = MIN_EXPECTED,
) -> tuple[float, int]:
    """Pearson chi^2 of category counts vs probabilities, sparse bins pooled: (stat, dof)."""
    o, e, dof, degenerate = _pooled_counts(observed, probabilities, fitted, min_expected)
    if degenerate is not None:
        return degenerate, dof
    keep = e > 0
    return float((((o - e) ** 2)[keep] / e[keep]).sum()), dof


def g_test(
    observed: ArrayLike,
    probabilities: ArrayLike,
    fitted: int = 0,
    min_expected: float = MIN_EXPECTED,
) -> tuple[float, int]:
    """Likelihood-ratio G = 2 sum O ln(O/E), sparse bins pooled: (stat, dof = bins - 1 - fitted)."""
    o, e, dof, degenerate = _pooled_counts(observed, probabilities, fitted, min_expected)
    if degenerate is not None:
        return degenerate, dof
    keep = o > 0
    return float(2.0 * (o[keep] * np.log(o[keep] / e[keep])).sum()), dof


def _sf(stat: float, dof: int) -> float:
    if dof < 1 or math.isnan(stat):
        return math.nan
    return 0.0 if math.isinf(stat) else float(stats.chi2.sf(stat, dof))


# --- flat measure ----------------------------------------------------------------------------


def position_test(
    arrangements: ArrayLike, M: int, min_expected: float = MIN_EXPECTED
) -> tuple[float, int]:
    """Wald chi^2 of the stacked-position profile of arrangements (all with M stacked) vs uniform.

    Returns (stat, dof); dof 0 and NaN stat when nothing is testable (Omega = 1 or too few taps).
    """
    a = np.asarray(arrangements, dtype=bool)
    n = a.shape[0]
    if n == 0:
        return math.nan, 0
    N = a.shape[1] + 1
    if count_arrangements(N, M) < 2:
        return math.nan, 0
    p, joint = _position_moments(N, M)
    allowed = list(_allowed(N))
    groups = [[allowed[i] for i in g] for g in pool_sparse(n * p[allowed], min_expected)]
    if len(groups) < 2:
        return math.nan, 0
    A = np.zeros((len(groups), N - 1))
    for b, g in enumerate(groups):
        A[b, g] = 1.0
    cov = A @ (joint - np.outer(p, p)) @ A.T
    diff = A @ (a.mean(axis=0) - p)
    w, v = np.linalg.eigh(cov)
    keep = w > 1e-10 * max(w.max(), 1e-300)
    if not keep.any():
        return math.nan, 0
    proj = v[:, keep].T @ diff
    return float(n * np.sum(proj**2 / w[keep])), int(keep.sum())


def pair_test(
    arrangements: ArrayLike, M: int, min_expected: float = MIN_EXPECTED
) -> tuple[float, int]:
    """Pearson chi^2 of the per-tap number of 's?s' patterns vs its uniform pmf: (stat, dof)."""
    a = np.asarray(arrangements, dtype=bool)
    if a.shape[0] == 0:
        return math.nan, 0
    N = a.shape[1] + 1
    pmf = pattern_count_pmf(N, M)
    c = pattern_counts(a)
    if c.max(initial=0) >= pmf.size:  # impossible under the model: cannot be a stable row
        return math.inf, max(pmf.size - 1, 1)
    observed = np.bincount(c, minlength=pmf.size)
    return pearson_test(observed, pmf, min_expected=min_expected)


def flat_measure_test(codes: Sequence[str], min_expected: float = MIN_EXPECTED) -> dict[str, float]:
    """Flat-measure tests on on-model gap codes of one (scene, Gamma), summed over M.

    Returns n, n_unstable, n_tested, position_stat/dof/p, pair_stat/dof/p and p (Bonferroni of the
    two).  See the module docstring.
    """
    a = arrangements_from_codes(codes)
    out: dict[str, float] = {"n": float(len(a))}
    stable = is_stable_arrangement(a) if len(a) else np.zeros(0, dtype=bool)
    a = a[stable]
    out["n_unstable"] = float((~stable).sum())
    totals = {"position": [0.0, 0], "pair": [0.0, 0]}
    tested = 0
    m_of = a.sum(axis=1) if len(a) else np.zeros(0, dtype=int)
    for M in np.unique(m_of):
        rows = a[m_of == M]
        used = False
        for name, test in (("position", position_test), ("pair", pair_test)):
            stat, dof = test(rows, int(M), min_expected)
            if dof > 0 and not math.isnan(stat):
                totals[name][0] += stat
                totals[name][1] += dof
                used = True
        tested += len(rows) if used else 0
    out["n_tested"] = float(tested)
    ps = []
    for name, (stat, dof) in totals.items():
        out[f"{name}_stat"] = stat if dof else math.nan
        out[f"{name}_dof"] = float(dof)
        out[f"{name}_p"] = _sf(stat, int(dof))
        ps.append(out[f"{name}_p"])
    finite = [x for x in ps if not math.isnan(x)]
    out["p"] = min(1.0, len(finite) * min(finite)) if finite else math.nan
    return out


def stacked_profile(codes: Sequence[str]) -> pd.DataFrame:
    """Observed fraction of taps with gap k stacked and its uniform expectation given the taps' M.

    Only stable on-model codes are used.  Columns: position (0-based from the bottom), observed,
    expected (mean over taps of the uniform P(k stacked | that tap's M)).
    """
    a = arrangements_from_codes(codes)
    if len(a) == 0:
        return pd.DataFrame({"position": [], "observed": [], "expected": []})
    a = a[is_stable_arrangement(a)]
    N = a.shape[1] + 1
    m_of = a.sum(axis=1)
    expected = np.zeros(N - 1)
    for M in np.unique(m_of):
        expected += (m_of == M).sum() * stacked_position_probability(N, int(M))
    n = max(len(a), 1)
    return pd.DataFrame(
        {
            "position": np.arange(N - 1, dtype=np.int64),
            "observed": a.mean(axis=0) if len(a) else np.full(N - 1, np.nan),
            "expected": expected / n,
        }
    )


# --- canonical law ---------------------------------------------------------------------------


def state_index(volumes: ArrayLike, N: int, H: float) -> NDArray[np.int64]:
    """Nearest lattice M of each volume: round((V - V_0) / (V_1 - V_0)); may fall outside range."""
    v = np.asarray(volumes, dtype=float)
    v0 = float(ba.exact_volume(N, 0, H))
    step = float(ba.exact_volume(N, 1, H)) - v0
    return np.rint((v - v0) / step).astype(np.int64)


def canonical_gof(
    volumes: ArrayLike, N: int, H: float, min_expected: float = MIN_EXPECTED
) -> dict[str, float]:
    """ML lam_chi (sigma^2) of volumes and the G-test of their M histogram against canonical_pmf.

    Returns n, lam_chi, lam_chi_err, G, dof, p.  p is NaN when nothing is testable (a boundary
    MLE lam_chi = 0 puts all mass on one state; fewer than three pooled bins).
    """
    v = np.asarray(volumes, dtype=float).ravel()
    out = {
        "n": float(v.size),
        "lam_chi": math.nan,
        "lam_chi_err": math.nan,
        "G": math.nan,
        "dof": 0.0,
        "p": math.nan,
    }
    if v.size == 0:
        return out
    lam, err = ba.fit_lambda_chi(v, N, H)
    out["lam_chi"], out["lam_chi_err"] = lam, err
    states = ba.allowed_states(N, H)
    m = state_index(v, N, H)
    m_max = int(states["M"].max())
    if np.any((m < 0) | (m > m_max)):
        out["G"], out["dof"], out["p"] = math.inf, float(max(len(states) - 2, 1)), 0.0
        return out
    if lam == 0.0 or math.isnan(lam):
        return out
    pmf = ba.canonical_pmf(N, H, lam)
    observed = np.bincount(m, minlength=m_max + 1)
    G, dof = g_test(observed, pmf, fitted=1, min_expected=min_expected)
    out["G"], out["dof"], out["p"] = G, float(dof), _sf(G, dof)
    return out


def exact_fluctuation_curve(N: int, H: float, num: int = 401) -> pd.DataFrame:
    """Exact finite-N canonical <phi>, <V> (sigma^2) and sigma_V^2 (sigma^4) along lam_chi.

    The reduced inverse compactivity t = (V_1 - V_0)/lam_chi runs over sinh-spaced values in
    [-40, 40] (both signs: the dense and the loose, inverted-population branch).
    """
    states = ba.allowed_states(N, H)
    step = float(states["V"].iloc[1] - states["V"].iloc[0]) if len(states) > 1 else 1.0
    t = np.sinh(np.linspace(-np.arcsinh(40.0), np.arcsinh(40.0), num))
    rows = []
    v = states["V"].to_numpy(float)
    phi = states["phi"].to_numpy(float)
    for tt in t:
        lam = math.inf if tt == 0.0 else step / tt
        p = ba.canonical_pmf(N, H, lam)
        mean_v = float(p @ v)
        rows.append((lam, float(p @ phi), mean_v, float(p @ (v - mean_v) ** 2)))
    return pd.DataFrame(rows, columns=["lam_chi", "phi_mean", "V_mean", "V_var"])


# --- tables ----------------------------------------------------------------------------------

GROUP_KEYS = ("run", "scene", "H", "N", "mu", "gamma_nominal")


def n_stacked_distribution(taps: pd.DataFrame) -> pd.DataFrame:
    """Counts and fractions of n_stacked per (run, scene, H, N, mu, gamma_nominal)."""
    keys = [k for k in GROUP_KEYS if k in taps.columns]
    counts = taps.groupby([*keys, "n_stacked"], dropna=False).size().rename("count")
    counts = counts.reset_index()
    counts["fraction"] = counts["count"] / counts.groupby(keys, dropna=False)["count"].transform(
        "sum"
    )
    counts["count"] = counts["count"].astype(np.int64)
    return counts.sort_values([*keys, "n_stacked"]).reset_index(drop=True)


def ensemble_table(taps: pd.DataFrame, min_expected: float = MIN_EXPECTED) -> pd.DataFrame:
    """One row per (run, scene, H, N, mu, gamma_nominal) of the taps given (frictionless ones).

    Columns: n, on_model_fraction, stable_fraction (stable on-model codes / all taps),
    n_stacked_mean, the flat_measure_test results (n_tested, n_unstable, position_stat/dof/p,
    pair_stat/dof/p, flat_p) and canonical_gof of the volumes (lam_chi, lam_chi_err, G, gof_dof,
    gof_p).
    """
    keys = [k for k in GROUP_KEYS if k in taps.columns]
    rows = []
    for key, grp in taps.groupby(keys, sort=True, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        N = int(grp["N"].iloc[0])
        H = float(grp["H"].iloc[0])
        codes = grp.loc[grp["on_model"].astype(bool), "gap_code"].tolist()
        flat = flat_measure_test(codes, min_expected)
        gof = canonical_gof(grp["V"].to_numpy(float), N, H, min_expected)
        n = len(grp)
        rows.append(
            {
                **dict(zip(keys, key, strict=True)),
                "n": n,
                "on_model_fraction": len(codes) / n,
                "stable_fraction": (flat["n"] - flat["n_unstable"]) / n,
                "n_stacked_mean": float(grp["n_stacked"].mean()),
                "n_tested": int(flat["n_tested"]),
                "n_unstable": int(flat["n_unstable"]),
                "position_stat": flat["position_stat"],
                "position_dof": int(flat["position_dof"]),
                "position_p": flat["position_p"],
                "pair_stat": flat["pair_stat"],
                "pair_dof": int(flat["pair_dof"]),
                "pair_p": flat["pair_p"],
                "flat_p": flat["p"],
                "lam_chi": gof["lam_chi"],
                "lam_chi_err": gof["lam_chi_err"],
                "G": gof["G"],
                "gof_dof": int(gof["dof"]),
                "gof_p": gof["p"],
            }
        )
    return pd.DataFrame(rows)


def n_stacked_fractions(taps: pd.DataFrame) -> pd.DataFrame:
    """Distribution of n_stacked per gamma_nominal, every scene and instance of ``taps`` pooled.

    Columns: gamma_nominal, n_stacked, count, fraction (count / taps at that Gamma); sorted.
    """
    counts = taps.groupby(["gamma_nominal", "n_stacked"], sort=True).size().rename("count")
    counts = counts.reset_index()
    total = counts.groupby("gamma_nominal")["count"].transform("sum")
    counts["fraction"] = counts["count"] / total
    counts["count"] = counts["count"].astype(np.int64)
    return counts


def stacked_profiles(taps: pd.DataFrame) -> pd.DataFrame:
    """``stacked_profile`` of the on-model gap codes at each gamma_nominal of ``taps``.

    Columns: gamma_nominal, position, observed, expected; a Gamma without stable on-model codes
    has no rows.  The codes must all be of one length (one N).
    """
    parts = []
    on_model = taps[taps["on_model"].astype(bool)]
    for gamma, grp in on_model.groupby("gamma_nominal", sort=True):
        prof = stacked_profile(grp["gap_code"].tolist())
        if len(prof):
            parts.append(prof.assign(gamma_nominal=gamma))
    columns = ["gamma_nominal", "position", "observed", "expected"]
    if not parts:
        return pd.DataFrame(columns=columns)
    return pd.concat(parts, ignore_index=True)[columns]
