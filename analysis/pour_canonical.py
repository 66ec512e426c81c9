"""Canonical (Edwards) fits of lam_chi to the volumes of independent pours (no I/O).

The paper fits lam_chi to 1000 steady taps of one chain (Fig. 5: 0.52, 0.58 and 0.38 at
Gamma = 1.9, 5.1 and 14.4, H = 1.846, frictionless). A deterministic chain stays near one packing
(docs/reproduction.md), so its histogram is a few packings visited many times; the many-pour
studies keep one tap of each independent pour, which samples the packings a tap at Gamma leads
to from anywhere. ``pour_fits`` fits the same canonical law, Omega(N, M) exp(-V_M / lam_chi), to
those pours' rigid volumes (frictionless cells only: the model's states are frictionless ones),
with the G-test of analysis.ensemble_tests; ``lam_chi_table`` sets them beside the paper's.

The fig5_pours study keeps several taps of each pour (200 pours x 5 kept taps after 2 transient
ones, so 1000 taps per histogram as the paper's): ``kept_taps`` lists every kept tap's V_rigid
(analysis.pour_stats.tap_volumes), ``steady_state_table`` fits lam_chi to all of them and
``steady_histograms`` bins them on the model's lattice. Taps of one pour are correlated, so the
Fisher standard error, which counts every tap as an independent sample, is too small: the
error reported is the jackknife over pours (each pour left out in turn), the Fisher one beside
it, and the G-test is given both on every tap (as the paper's) and on one tap per pour.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from analysis import bowles_ashwin as ba
from analysis import ensemble_tests as et
from analysis import volume_histograms as vh
from analysis.canonical_fits import fits_by
from analysis.pour_stats import jackknife_spread, tap_volumes
from analysis.studies import failed, succeeded

# Fig. 5 of the paper (H = 1.846, N = 24, frictionless): Gamma -> lam_chi (sigma^2)
PAPER_LAM_CHI = {1.9: 0.52, 5.1: 0.58, 14.4: 0.38}
PAPER_SCENE = (1.846, 24)  # (H, N) of the paper's Fig. 5
FRICTIONLESS_MU = 1e-3  # mu below this is a frictionless scene (the paper's 1e-5)
POUR_KEYS = ("study", "setting", "engine", "H", "N", "gamma")
STEADY_KEYS = ("setting", "engine", "H", "N", "mu", "gamma")  # one histogram and fit per group
DENSEST_M = 0  # the all-zigzag column, the smallest allowed volume V_0


def pour_fits(
    runs: pd.DataFrame, keys: Sequence[str] = POUR_KEYS, volume: str = "V_rigid_mean"
) -> pd.DataFrame:
    """lam_chi (ML, sigma^2) and its s.e., n and the G-test p of every frictionless group of
    ``keys`` among the pours that ran; ``volume`` is each pour's kept volume (one kept tap per
    pour in the hard_vs_soft and paired_pours protocols: its V_rigid)."""
    ok = succeeded(runs)
    ok = ok[ok.mu < FRICTIONLESS_MU]
    return fits_by(ok, keys, volume)[[*keys, "n", "lam_chi", "lam_chi_err", "G", "p"]]


def _fit(lam: float, err: float, n: float, p: float) -> str:
    if not np.isfinite(lam):
        return "-"
    if lam == 0.0:  # the ML estimate of a sample in one state: no temperature to fit
        return f"0: one packing ({int(n)})"
    test = f", p = {p:.2g}" if np.isfinite(p) else ""
    return f"{lam:.3f} ± {err:.3f} ({int(n)}{test})"


def lam_chi_table(rows: pd.DataFrame) -> str:
    """Markdown table, one line per (source, Gamma): the paper's lam_chi beside tapcolumn's.

    ``rows``: columns source (what was fitted), gamma, n, lam_chi, lam_chi_err, p; the paper's
    numbers are added as their own lines at their Gamma values."""
    paper = pd.DataFrame(
        {
            "source": "the paper (Box2D, one chain of 1000 steady taps)",
            "gamma": list(PAPER_LAM_CHI),
            "lam_chi": list(PAPER_LAM_CHI.values()),
        }
    )
    table = pd.concat([paper, rows], ignore_index=True).sort_values("gamma", kind="stable")
    lines = [
        "| Γ | source | λχ ± s.e. (samples, G-test p) |",
        "|---:|---|---|",
    ]
    for r in table.itertuples(index=False):
        fit = (
            f"{r.lam_chi:.2f}"
            if pd.isna(getattr(r, "n", np.nan))
            else _fit(r.lam_chi, r.lam_chi_err, r.n, r.p)
        )
        lines.append(f"| {r.gamma:g} | {r.source} | {fit} |")
    return "\n".join(lines)


def kept_taps(
    runs: pd.DataFrame, keys: Sequence[str] = STEADY_KEYS
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Every kept tap of the pours that ran, and the pours whose taps are not recorded.

    First table: one row per kept tap, columns ``keys``, seed, tap (0 for a pour's first kept
    tap) and V_rigid (sigma^2), in the order of the runs. Second: keys and seed of the pours that
    ran but kept more than one tap before their record held the taps' volumes (their moments
    alone do not give a histogram; analysis.pour_stats.tap_volumes).
    """
    keys = list(keys)
    rows, skipped = [], []
    for _, pour in succeeded(runs).iterrows():
        fields = {k: pour[k] for k in keys} | {"seed": pour["seed"]}
        volumes = tap_volumes(pour)
        if volumes is None:
            skipped.append(fields)
            continue
        rows += [fields | {"tap": i, "V_rigid": v} for i, v in enumerate(volumes)]
    taps = pd.DataFrame(rows, columns=[*keys, "seed", "tap", "V_rigid"])
    return taps, pd.DataFrame(skipped, columns=[*keys, "seed"])


def densest_share(volumes: np.ndarray, N: int, H: float) -> float:
    """Share of the volumes whose nearest lattice state is the densest (M = 0): for frictionless
    columns the all-zigzag state itself, for frictional ones within half a lattice spacing of
    its volume V_0."""
    return float(np.mean(et.state_index(volumes, N, H) == DENSEST_M))


def _leave_one_out_share(pours: list[NDArray[np.float64]], N: int, H: float) -> NDArray:
    """The densest share of the taps of every pour but one, for each pour left out."""
    n = np.array([len(v) for v in pours], dtype=float)
    densest = np.array([np.sum(et.state_index(v, N, H) == DENSEST_M) for v in pours], dtype=float)
    return (densest.sum() - densest) / (n.sum() - n)


def _leave_one_out_lam_chi(pours: list[NDArray[np.float64]], N: int, H: float) -> list[float]:
    """lam_chi of the taps of every pour but one, for each pour left out. The ML lam_chi depends
    on the volumes through their mean only (an exponential family in 1/lam_chi with statistic V,
    analysis.bowles_ashwin.fit_lambda_chi), so each is the fit to the other pours' mean."""
    n = np.array([len(v) for v in pours], dtype=float)
    total = np.array([v.sum() for v in pours])
    means = (total.sum() - total) / (n.sum() - n)
    return [ba.fit_lambda_chi(np.array([m]), N, H)[0] for m in means]


def _jackknife(loo: Callable, pours: list[NDArray[np.float64]], N: int, H: float) -> float:
    return jackknife_spread(loo(pours, N, H)) if len(pours) > 1 else math.nan


STEADY_COLUMNS = [
    *STEADY_KEYS,
    "pours",
    "failed_pours",
    "pours_without_taps",
    "taps",
    "V_rigid_mean",
    "states",
    "densest_share",
    "densest_share_se",
    "lam_chi",
    "lam_chi_se",
    "lam_chi_se_fisher",
    "G",
    "dof",
    "p",
    "p_one_per_pour",
    "paper_lam_chi",
    "cpu_per_tap",
]


def steady_state_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Per (setting, engine, H, N, mu, Gamma) the steady state of independent pours' kept taps.

    Columns (STEADY_COLUMNS): pours (that ran and recorded their taps), failed_pours,
    pours_without_taps (ran, but recorded before the taps' volumes were: left out), taps (kept
    taps used), V_rigid_mean (sigma^2), states (distinct nearest lattice states visited),
    densest_share (``densest_share``) with its jackknife s.e. over pours; for frictionless groups
    lam_chi (ML over every kept tap, sigma^2), lam_chi_se (jackknife over pours: the error to
    quote), lam_chi_se_fisher (Fisher information counting every tap as independent: too small
    when a pour's taps are correlated), G, dof and p (G-test of every tap's state against the
    fitted pmf, as the paper's; its taps are not independent either), p_one_per_pour (the same
    test on the last kept tap of each pour, independent samples, lam_chi refitted to them), and
    paper_lam_chi (the paper's Fig. 5 value at this Gamma, H = 1.846, N = 24; else NaN);
    cpu_per_tap (engine seconds, every tap of every pour that ran).
    """
    taps, skipped = kept_taps(runs)
    keys = list(STEADY_KEYS)
    tap_groups = dict(list(taps.groupby(keys, sort=False)))
    skipped_counts = skipped.groupby(keys, sort=False).size().to_dict()
    rows = []
    for key, grp in runs.groupby(keys, sort=True):
        fields = dict(zip(keys, key, strict=True))
        N, H = int(fields["N"]), float(fields["H"])
        mine = tap_groups.get(key, taps.iloc[:0])
        pours = [g.to_numpy(float) for _, g in mine.groupby("seed", sort=True).V_rigid]
        row = fields | {
            "pours": len(pours),
            "failed_pours": len(failed(grp)),
            "pours_without_taps": int(skipped_counts.get(key, 0)),
            "taps": len(mine),
            "cpu_per_tap": float(succeeded(grp).cpu_per_tap.mean()),
        }
        paper = PAPER_LAM_CHI.get(round(float(fields["gamma"]), 6), np.nan)
        scene = bool(np.isclose(H, PAPER_SCENE[0]) and N == PAPER_SCENE[1])
        frictionless = float(fields["mu"]) < FRICTIONLESS_MU
        row["paper_lam_chi"] = paper if (scene and frictionless) else np.nan
        if len(mine):
            v = mine.V_rigid.to_numpy(float)
            row |= {
                "V_rigid_mean": float(v.mean()),
                "states": int(len(np.unique(et.state_index(v, N, H)))),
                "densest_share": densest_share(v, N, H),
                "densest_share_se": _jackknife(_leave_one_out_share, pours, N, H),
            }
        if len(mine) and frictionless:
            gof = et.canonical_gof(v, N, H)
            last = np.array([vols[-1] for vols in pours])
            lam = gof["lam_chi"]
            se = _jackknife(_leave_one_out_lam_chi, pours, N, H)
            row |= {
                "lam_chi": lam,
                # a boundary estimate (one state) has no spread to jackknife
                "lam_chi_se": se if np.isfinite(lam) and lam != 0.0 else np.nan,
                "lam_chi_se_fisher": gof["lam_chi_err"],
                "G": gof["G"],
                "dof": gof["dof"],
                "p": gof["p"],
                "p_one_per_pour": et.canonical_gof(last, N, H)["p"],
            }
        rows.append(row)
    return pd.DataFrame(rows).reindex(columns=STEADY_COLUMNS)


HISTOGRAM_COLUMNS = [
    *STEADY_KEYS,
    "bin",
    "V_lo",
    "V_hi",
    "M",
    "V_M",
    "count",
    "fraction",
    "canonical",
]


def steady_histograms(taps: pd.DataFrame, table: pd.DataFrame) -> pd.DataFrame:
    """The kept taps' V_rigid histogram per group of ``table`` (``steady_state_table``).

    Bins of analysis.volume_histograms.lattice_edges, shared by every group of one (H, N): a
    quarter of the lattice spacing wide, an allowed volume at the centre of every fourth, so a
    frictionless tap lands in its state's bin and a frictional one between. Columns
    (HISTOGRAM_COLUMNS): the group's keys, bin, V_lo and V_hi (sigma^2), M and V_M (the state at
    the bin's centre, -1 and NaN for the bins between), count, fraction (of the group's taps) and
    canonical (the fitted canonical probability of M at the group's lam_chi, frictionless groups
    with a finite non-zero lam_chi; else NaN).
    """
    keys = list(STEADY_KEYS)
    parts = []
    for (H, N), scene in taps.groupby(["H", "N"], sort=True):
        states = ba.allowed_states(int(N), float(H))
        lattice = states.V.to_numpy(float)
        edges = vh.lattice_edges(lattice, scene.V_rigid)
        hist = vh.grouped_histograms(scene, edges, keys, volume="V_rigid")
        centres = (hist.V_lo.to_numpy() + hist.V_hi.to_numpy()) / 2
        m = et.state_index(centres, int(N), float(H))
        on = (m >= 0) & (m < len(lattice))
        on &= np.abs(centres - lattice[np.clip(m, 0, len(lattice) - 1)]) < 1e-6 * lattice[-1]
        hist["M"] = np.where(on, m, -1)
        hist["V_M"] = np.where(on, lattice[np.clip(m, 0, len(lattice) - 1)], np.nan)
        hist["canonical"] = np.nan
        fits = hist[keys].merge(table, on=keys, how="left").lam_chi.to_numpy(float)
        for lam in np.unique(fits[np.isfinite(fits) & (fits != 0.0)]):
            pmf = ba.canonical_pmf(int(N), float(H), float(lam))
            at = on & (fits == lam)
            hist.loc[at, "canonical"] = pmf[hist.M[at].to_numpy()]
        parts.append(hist)
    if not parts:
        return pd.DataFrame(columns=HISTOGRAM_COLUMNS)
    return pd.concat(parts, ignore_index=True)[HISTOGRAM_COLUMNS]
