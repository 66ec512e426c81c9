"""The paper's claims measured on a ramp run's tables: value +- error and a verdict per scene.

One row per (claim, scene), or per width or friction class for the claims that compare scenes
(``CLAIM_COLUMNS``). The samples are the ramp's step rows: every (instance, cycle, direction) of
a Gamma step is one sample of the steady state at that Gamma, both branches pooled (the design
of docs/reproduction.md: the chains lock between taps, the information is in instances).
Errors are standard errors; where a claim is a function of the whole curve (the Gamma of the
minimum, the phi of the largest sigma_V^2) they come from a bootstrap of the samples within
each Gamma, with a fixed seed so that the table is the same on every rebuild.

Verdicts: ``holds``, ``differs`` (the measured value is on the other side of the claim by more
than two standard errors, or, for claims without an error, plainly), ``undecided`` (within two
standard errors), ``not measured`` (the tables lack what the claim needs, e.g. one width for a
collapse).
"""

from __future__ import annotations

import math
import warnings
import zlib
from collections.abc import Callable, Iterator

import numpy as np
import pandas as pd
from numpy.typing import NDArray
from scipy import stats

from analysis import bowles_ashwin as ba
from analysis.instance_sizing import instances_for_se, target_se
from analysis.pour_canonical import FRICTIONLESS_MU
from analysis.scaling import locate_minimum
from analysis.sign_flip import sign_flip_max_z
from analysis.steps import pooled_moments

CLAIM_COLUMNS = (
    "claim",
    "scene",
    "H",
    "mu",
    "value",
    "error",
    "reference",
    "verdict",
    "detail",
)
BOOTSTRAP = 400
"""Bootstrap replicates of the curve-wide claims."""
COLLAPSE_DRAWS = 100
"""Bootstrap draws per curve behind the collapse claim's noise level."""
SEED = 20260101
NARROW = 0.5
"""A tapped phi range is "much narrower" than the model's when it spans at most this share."""
SIGNIFICANCE = 0.05
"""A test's p below this rejects its null (the canonical histogram; one sigma_V^2 per phi)."""
LOW_GAMMA = 3.0
"""Below this Gamma the paper finds the histograms "far from" canonical; above, a fair fit."""
PAPER_PEAK_PHI = 0.633
"""The paper's phi of the largest frictionless sigma_V^2 at H = 1.28 (its section 4)."""

_SCENE_KEYS = ["scene", "H", "N", "mu", "frictional"]
_SAMPLE_COLUMNS = [
    *_SCENE_KEYS,
    "gamma_nominal",
    "instance",
    "cycle",
    "direction",
    "n",
    "phi_mean",
    "V_mean",
    "V_var",
]


def ramp_samples(steps: pd.DataFrame) -> pd.DataFrame:
    """The ramp's step rows (direction down or up), the columns the claims read, sorted."""
    ramp = steps[steps["direction"].isin(["down", "up"])]
    # a fixed row order: the bootstrap draws by position
    order = ["scene", "gamma_nominal", "instance", "cycle", "direction"]
    return ramp.sort_values(order, kind="stable")[_SAMPLE_COLUMNS].reset_index(drop=True)


def _pooled(
    n: NDArray[np.float64],
    phi: NDArray[np.float64],
    v: NDArray[np.float64],
    var: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Tap-weighted phi and the pooled ddof=1 variance of V over the last axis's step rows."""
    _, phi_mean, _, v_var = pooled_moments(
        n, phi, v, var, total=lambda x: x.sum(axis=-1, keepdims=True)
    )
    return phi_mean[..., 0], v_var[..., 0]


def _curve_draws(scene: pd.DataFrame, rng: np.random.Generator) -> Iterator[tuple[float, ...]]:
    """Per Gamma of one scene: (gamma, phi, phi_sem, V_var, phi draws, V_var draws)."""
    for gamma, rows in scene.groupby("gamma_nominal", sort=True):
        arrays = [rows[c].to_numpy(float) for c in ("n", "phi_mean", "V_mean", "V_var")]
        phi, var = _pooled(*arrays)
        sem = float(np.std(arrays[1], ddof=1) / math.sqrt(len(rows))) if len(rows) > 1 else math.nan
        pick = rng.integers(0, len(rows), size=(BOOTSTRAP, len(rows)))
        phi_draws, var_draws = _pooled(*(a[pick] for a in arrays))
        yield float(gamma), float(phi), sem, float(var), phi_draws, var_draws


_PAIRED_KEYS = ("instance", "cycle", "direction", "gamma_nominal")


def paired_differences(scene: pd.DataFrame, by: str, first: object, second: object) -> pd.DataFrame:
    """phi of the ``first`` minus the ``second`` value of column ``by`` (a direction, a cycle)
    per matching (instance, cycle, direction, gamma_nominal) step of one scene's samples, the
    column ``by`` left out; column ``d``. Empty when either value is missing."""
    keys = [k for k in _PAIRED_KEYS if k != by]
    wide = scene.pivot_table(index=keys, columns=by, values="phi_mean", aggfunc="mean")
    if first not in wide.columns or second not in wide.columns or first == second:
        return pd.DataFrame(columns=[*keys, "d"])
    return (wide[first] - wide[second]).dropna().rename("d").reset_index()


def scene_curves(samples: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """Per scene: its curve (gamma, phi, phi_sem, V_var, count) with bootstrap draws as arrays
    in ``.attrs['phi_draws']`` and ``.attrs['var_draws']`` (BOOTSTRAP x Gamma). Each scene's
    draws come from a generator seeded by SEED and its name, so a scene's errors depend on its
    own samples only, not on which other scenes a table holds."""
    curves = {}
    for name, scene in samples.groupby("scene", sort=True):
        rng = np.random.default_rng([SEED, zlib.crc32(str(name).encode())])
        rows = list(_curve_draws(scene, rng))
        curve = pd.DataFrame([r[:4] for r in rows], columns=["gamma", "phi", "phi_sem", "V_var"])
        curve["count"] = scene.groupby("gamma_nominal", sort=True).size().to_numpy()
        curve.attrs["phi_draws"] = np.stack([r[4] for r in rows], axis=1)
        curve.attrs["var_draws"] = np.stack([r[5] for r in rows], axis=1)
        first = scene.iloc[0]
        curve.attrs.update({k: first[k] for k in _SCENE_KEYS})
        curve.attrs["instances"] = int(scene["instance"].nunique())
        cycles = sorted(scene["cycle"].unique())
        curve.attrs["branch_differences"] = paired_differences(scene, "direction", "down", "up")
        curve.attrs["cycle_differences"] = paired_differences(scene, "cycle", cycles[0], cycles[-1])
        curves[str(name)] = curve
    return curves


def _verdict(value: float, error: float, expect_positive: bool) -> str:
    sign = value if expect_positive else -value
    if math.isnan(error) or error == 0.0:
        return "holds" if sign > 0 else "differs"
    if sign > 2.0 * error:
        return "holds"
    return "differs" if sign < -2.0 * error else "undecided"


def _agrees(value: float, reference: float, error: float) -> str:
    """``holds`` when value is within two standard errors of the reference."""
    if not error > 0:
        return "undecided"
    return "holds" if abs(value - reference) <= 2.0 * error else "differs"


def _row(curve: pd.DataFrame | dict, claim: str, **fields: object) -> dict[str, object]:
    attrs = curve.attrs if isinstance(curve, pd.DataFrame) else curve
    row: dict[str, object] = {
        "claim": claim,
        "scene": attrs.get("scene", ""),
        "H": attrs.get("H", math.nan),
        "mu": attrs.get("mu", math.nan),
        "value": math.nan,
        "error": math.nan,
        "reference": math.nan,
        "verdict": "not measured",
        "detail": "",
    }
    row.update(fields)
    return row


def _precision(curve: pd.DataFrame) -> dict[str, object]:
    """The design's test (issue 19): the largest s.e. of a phi(Gamma) point against the width's
    target, and the instances that reach the target at the measured spread."""
    target = target_se(float(curve.attrs["H"]))
    worst = curve.phi_sem.idxmax() if curve.phi_sem.notna().any() else None
    if worst is None:
        return _row(curve, "point_precision", reference=target, detail="one sample per Gamma")
    sem = float(curve.phi_sem[worst])
    instances = int(curve.attrs["instances"])
    needed = instances_for_se(instances, sem, target)
    return _row(
        curve,
        "point_precision",
        value=sem,
        reference=target,
        verdict="holds" if sem <= target else "differs",
        detail=f"largest at Gamma {curve.gamma[worst]:g} ({int(curve['count'][worst])} samples, "
        f"{instances} instances); {needed} instance{'s' if needed > 1 else ''} reach {target:g} "
        "at this spread",
    )


def _offset(curve: pd.DataFrame, claim: str, attr: str, unit: list[str]) -> dict[str, object]:
    """The mean over ``unit`` groups (each one sample: a chain's Gamma steps are correlated) of
    their mean paired difference ``curve.attrs[attr]``, against zero; the detail names the
    Gamma of the largest mean difference. It tests a systematic offset, not one Gamma's."""
    d = curve.attrs[attr]
    if d.empty:
        return _row(curve, claim, reference=0.0, detail="nothing to pair")
    units = d.groupby(unit).d.mean()
    value = float(units.mean())
    error = float(units.std(ddof=1) / math.sqrt(len(units))) if len(units) > 1 else math.nan
    locked = value == 0.0 and error == 0.0  # every chain the same packing on both sides
    per_gamma = d.groupby("gamma_nominal").d.agg(["mean", "std", "size"])
    worst = per_gamma["mean"].abs().idxmax()
    at = per_gamma.loc[worst]
    return _row(
        curve,
        claim,
        value=value,
        error=error,
        reference=0.0,
        verdict="holds" if locked else _agrees(value, 0.0, error),
        detail=f"{len(units)} samples; largest at Gamma {worst:g}: "
        f"{at['mean']:+.4f} +- {at['std'] / math.sqrt(at['size']):.4f} ({int(at['size'])} pairs)",
    )


def _branches_agree(curve: pd.DataFrame) -> dict[str, object]:
    """The paper's premise for pooling: the annealed protocol gives one mean phi per Gamma,
    whichever branch: down minus up, a sample per (instance, cycle)."""
    return _offset(curve, "branches_agree", "branch_differences", ["instance", "cycle"])


def _cycles_agree(curve: pd.DataFrame) -> dict[str, object]:
    """The same for the repetitions: the first cycle (its down branch starts from the pour)
    minus the last, a sample per (instance, direction)."""
    return _offset(curve, "cycles_agree", "cycle_differences", ["instance", "direction"])


def _each_gamma(curve: pd.DataFrame, claim: str, attr: str, unit: list[str]) -> dict[str, object]:
    """The paired differences ``curve.attrs[attr]`` at every Gamma at once: the largest |z| over
    Gamma against its 95 % value under sign flips of whole ``unit`` vectors (analysis.sign_flip:
    a chain's Gamma steps stay correlated). ``undecided`` when the units are too few for any
    flip pattern to reach the significance level."""
    d = curve.attrs[attr]
    if d.empty:
        return _row(curve, claim, detail="nothing to pair")
    wide = d.pivot_table(index=unit, columns="gamma_nominal", values="d", aggfunc="mean")
    seed = zlib.crc32(f"{curve.attrs['scene']} {claim}".encode())
    test = sign_flip_max_z(wide.to_numpy(float), seed=seed)
    at = wide.iloc[:, test.at].dropna()
    if test.smallest_p > SIGNIFICANCE:
        verdict = "undecided"
    else:
        verdict = "differs" if test.p_value < SIGNIFICANCE else "holds"
    se = at.std(ddof=1) / math.sqrt(len(at)) if len(at) > 1 else math.nan
    return _row(
        curve,
        claim,
        value=test.max_z,
        reference=test.critical,
        verdict=verdict,
        detail=f"{test.units} samples; largest |z| at Gamma {wide.columns[test.at]:g}: "
        f"{at.mean():+.4f} +- {se:.4f}; sign-flip p = {test.p_value:.2g} "
        f"(smallest possible {test.smallest_p:.2g})",
    )


def _branches_agree_each(curve: pd.DataFrame) -> dict[str, object]:
    """The branches at every Gamma, not only on average (a local hysteresis the mean hides)."""
    return _each_gamma(curve, "branches_agree_each", "branch_differences", ["instance", "cycle"])


def _cycles_agree_each(curve: pd.DataFrame) -> dict[str, object]:
    """The cycles at every Gamma (the first branch's compaction where it happens)."""
    return _each_gamma(curve, "cycles_agree_each", "cycle_differences", ["instance", "direction"])


def _narrow_range(curve: pd.DataFrame) -> dict[str, object]:
    lo, hi = int(curve.phi.idxmin()), int(curve.phi.idxmax())
    span = float(curve.phi[hi] - curve.phi[lo])
    error = float(math.hypot(curve.phi_sem[hi], curve.phi_sem[lo]))
    states = ba.allowed_states(int(curve.attrs["N"]), float(curve.attrs["H"]))
    model = float(states.phi.max() - states.phi.min())
    return _row(
        curve,
        "narrow_range",
        value=span,
        error=error,
        reference=model,
        verdict=_verdict(NARROW * model - span, error, True),
        detail=f"tapped phi {curve.phi[lo]:.4f}-{curve.phi[hi]:.4f}: "
        f"{span / model:.0%} of the model's {states.phi.min():.4f}-{states.phi.max():.4f}",
    )


def _minimum(curve: pd.DataFrame) -> dict[str, object]:
    gamma = curve.gamma.to_numpy()
    draws = curve.attrs["phi_draws"]
    located = np.array([locate_minimum(gamma, d) for d in draws])
    g_min = locate_minimum(gamma, curve.phi.to_numpy())
    # depth: how far the lowest phi lies below both ends of the curve, per draw
    ends = np.minimum(draws[:, 0], draws[:, -1])
    depth_draws = ends - draws.min(axis=1)
    depth = float(min(curve.phi.iloc[0], curve.phi.iloc[-1]) - curve.phi.min())
    error = float(np.std(depth_draws, ddof=1))
    return _row(
        curve,
        "phi_minimum",
        value=g_min,
        error=float(np.std(located, ddof=1)),
        verdict=_verdict(depth, error, True),
        detail=f"lowest phi {curve.phi.min():.4f} lies {depth:.4f} +- {error:.4f} below the "
        f"curve's ends (Gamma {gamma[0]:g} and {gamma[-1]:g})",
    )


def _below_smax(curve: pd.DataFrame) -> dict[str, object]:
    smax = ba.phi_limits(float(curve.attrs["H"]))["phi_smax"]
    lo = int(curve.phi.idxmin())
    gap = float(curve.phi[lo] - smax)
    error = float(curve.phi_sem[lo])
    below_expected = float(curve.attrs["H"]) < 1.3 and bool(curve.attrs["frictional"])
    return _row(
        curve,
        "below_phi_smax" if below_expected else "above_phi_smax",
        value=gap,
        error=error,
        reference=smax,
        verdict=_verdict(gap, error, not below_expected),
        detail=f"lowest mean phi {curve.phi[lo]:.4f} at Gamma {curve.gamma[lo]:g} "
        f"against phi_Smax {smax:.4f}",
    )


def _discrete_volumes(taps: pd.DataFrame) -> Iterator[dict[str, object]]:
    for name, scene in taps[~taps["frictional"]].groupby("scene", sort=True):
        N, H = int(scene.N.iloc[0]), float(scene.H.iloc[0])
        lattice = ba.exact_volume(N, np.arange(N), H)
        off = np.min(np.abs(scene.V_rigid.to_numpy()[:, None] - lattice[None, :]), axis=1)
        on = float(np.mean(scene.on_model.to_numpy(bool) & (off < 1e-9 * H * N)))
        attrs = {"scene": name, "H": H, "mu": float(scene.mu.iloc[0])}
        yield _row(
            attrs,
            "discrete_volumes",
            value=on,
            reference=1.0,
            verdict="holds" if on == 1.0 else "differs",
            detail=f"{len(scene)} taps; largest distance to the lattice {off.max():.1e} sigma^2",
        )


def _sigma_peak(curve: pd.DataFrame) -> dict[str, object]:
    phi, var = curve.phi.to_numpy(), curve.V_var.to_numpy()
    peaks = np.array(
        [
            p[np.nanargmax(v)]
            for p, v in zip(curve.attrs["phi_draws"], curve.attrs["var_draws"], strict=True)
        ]
    )
    value = float(phi[np.nanargmax(var)])
    error = float(np.std(peaks, ddof=1))
    return _row(
        curve,
        "sigma_peak_phi",
        value=value,
        error=error,
        reference=PAPER_PEAK_PHI,
        verdict=_agrees(value, PAPER_PEAK_PHI, error),
        detail=f"largest sigma_V^2 {np.nanmax(var):.4g} sigma^4 over {len(phi)} Gamma values, "
        f"phi sampled {phi.min():.4f}-{phi.max():.4f}",
    )


def _sigma_maximum(curve: pd.DataFrame) -> dict[str, object]:
    """A maximum of sigma_V^2 against phi: the peak above the two loosest and the two densest."""
    order = np.argsort(curve.phi.to_numpy())
    var = curve.V_var.to_numpy()[order]
    draws = curve.attrs["var_draws"][:, order]

    def excess(v: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.nanmax(v, axis=-1) - np.maximum(
            np.nanmean(v[..., :2], axis=-1), np.nanmean(v[..., -2:], axis=-1)
        )

    value = float(excess(var))
    error = float(np.nanstd(excess(draws), ddof=1))
    return _row(
        curve,
        "sigma_maximum",
        value=value,
        error=error,
        verdict=_verdict(value, error, True),
        detail="largest sigma_V^2 minus the larger of the means at the two loosest and the two "
        "densest Gamma values (sigma^4)",
    )


def _large_n_variance(curve: pd.DataFrame) -> Callable[[NDArray[np.float64]], NDArray]:
    """The paper's model curve: N times the large-N sigma_V^2 per disk at the theta of phi."""
    H, N = float(curve.attrs["H"]), int(curve.attrs["N"])

    def model(phi: NDArray[np.float64]) -> NDArray[np.float64]:
        theta = np.asarray(ba.theta_of_phi(phi, H))
        inside = (theta > 0) & (theta < 0.5)
        return np.where(
            inside,
            N * np.asarray(ba.volume_variance_per_disk(np.clip(theta, 1e-12, 0.5 - 1e-12), H)),
            np.nan,
        )

    return model


def _exact_variance(curve: pd.DataFrame) -> Callable[[NDArray[np.float64]], NDArray]:
    """The N-disk column's own Edwards ensemble: the exact canonical sigma_V^2 at the mean phi,
    on the positive-compactivity branch (phi from phi_Smax to phi_max)."""
    from analysis.ensemble_tests import exact_fluctuation_curve

    exact = exact_fluctuation_curve(int(curve.attrs["N"]), float(curve.attrs["H"]), num=2001)
    dense = exact[np.isfinite(exact.lam_chi) & (exact.lam_chi > 0)].sort_values("phi_mean")
    lo, hi = float(dense.phi_mean.iloc[0]), float(dense.phi_mean.iloc[-1])

    def model(phi: NDArray[np.float64]) -> NDArray[np.float64]:
        phi = np.asarray(phi, float)
        var = np.interp(phi, dense.phi_mean.to_numpy(), dense.V_var.to_numpy())
        return np.where((phi > lo) & (phi < hi), var, np.nan)

    return model


def _variance_ratio(
    curve: pd.DataFrame,
    claim: str,
    model: Callable[[NDArray[np.float64]], NDArray],
    against: str,
) -> dict[str, object]:
    """Geometric mean over Gamma of the measured sigma_V^2 over a model's at the measured phi,
    its error from the bootstrap draws; ``holds`` within two s.e. of 1."""

    def log_ratio(phi: NDArray[np.float64], var: NDArray[np.float64]) -> NDArray[np.float64]:
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.log(var / model(phi))
        r = np.where(np.isfinite(r), r, np.nan)
        return np.nanmean(r, axis=-1)

    with warnings.catch_warnings():  # a constant column (sigma_V^2 = 0) has no ratio: NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        value = float(np.exp(log_ratio(curve.phi.to_numpy(), curve.V_var.to_numpy())))
        draws = np.exp(log_ratio(curve.attrs["phi_draws"], curve.attrs["var_draws"]))
        error = float(np.nanstd(draws, ddof=1))
    return _row(
        curve,
        claim,
        value=value,
        error=error,
        reference=1.0,
        verdict=_agrees(value, 1.0, error),
        detail=f"geometric mean over Gamma of measured sigma_V^2 over {against} at the "
        "measured phi",
    )


def _sigma_vs_model(curve: pd.DataFrame) -> dict[str, object]:
    return _variance_ratio(curve, "sigma_vs_model", _large_n_variance(curve), "the large-N model's")


def _sigma_vs_exact(curve: pd.DataFrame) -> dict[str, object]:
    return _variance_ratio(
        curve,
        "sigma_vs_exact",
        _exact_variance(curve),
        f"the exact canonical ensemble's of N = {int(curve.attrs['N'])} disks",
    )


def _sigma_same_phi(curve: pd.DataFrame) -> dict[str, object]:
    """Frictional sigma_V^2 differs between states of the same mean phi (the paper's Fig. 6b, c):
    the Gamma steps on either side of the lowest phi, paired by phi (disjoint pairs, closest
    first, |d phi| within two s.e.), their sigma_V^2 differences against the bootstrap s.e.,
    summed as chi^2 over the pairs; holds at p < 0.05, else undecided (equality is not shown)."""
    phi, sem = curve.phi.to_numpy(), curve.phi_sem.to_numpy()
    var, draws = curve.V_var.to_numpy(), curve.attrs["var_draws"]
    low = int(np.argmin(phi))
    close = sorted(
        (abs(phi[i] - phi[j]), i, j)
        for i in range(low)
        for j in range(low + 1, len(phi))
        if abs(phi[i] - phi[j]) <= 2.0 * math.hypot(sem[i], sem[j])
    )
    used: set[int] = set()
    z2 = []
    for _, i, j in close:
        spread = float(np.var(draws[:, i] - draws[:, j], ddof=1))
        if i in used or j in used or not spread > 0.0:
            continue
        used |= {i, j}
        z2.append((var[i] - var[j]) ** 2 / spread)
    if not z2:
        return _row(
            curve,
            "sigma_same_phi",
            detail="no two Gamma steps on either side of the lowest phi share a phi",
        )
    chi2, pairs = float(sum(z2)), len(z2)
    p = float(stats.chi2.sf(chi2, pairs))
    return _row(
        curve,
        "sigma_same_phi",
        value=chi2 / pairs,
        reference=1.0,
        verdict="holds" if p < SIGNIFICANCE else "undecided",
        detail=f"{pairs} pairs of Gamma steps with the same phi on either side of the lowest phi "
        f"(Gamma {curve.gamma.iloc[low]:g}): chi^2 {chi2:.1f} on {pairs} dof, p = {p:.2g}",
    )


def _friction_extremes(curves: dict[str, pd.DataFrame]) -> Iterator[dict[str, object]]:
    by_width: dict[float, dict[bool, pd.DataFrame]] = {}
    for curve in curves.values():
        by_width.setdefault(float(curve.attrs["H"]), {})[bool(curve.attrs["frictional"])] = curve
    for H, pair in sorted(by_width.items()):
        attrs = {"scene": f"H{H:g}", "H": H}
        if len(pair) < 2:
            yield _row(attrs, "friction_lowest", detail="needs both mu at this H")
            continue
        rough, smooth = pair[True], pair[False]
        for claim, pick, sign in (
            ("friction_lowest", "idxmin", -1.0),
            ("friction_highest", "idxmax", 1.0),
        ):
            i, j = getattr(rough.phi, pick)(), getattr(smooth.phi, pick)()
            diff = float(rough.phi[i] - smooth.phi[j])
            error = float(math.hypot(rough.phi_sem[i], smooth.phi_sem[j]))
            yield _row(
                attrs,
                claim,
                value=diff,
                error=error,
                verdict=_verdict(sign * diff, error, True),
                detail=f"frictional {rough.phi[i]:.4f} against frictionless {smooth.phi[j]:.4f}",
            )


def _scaled(gamma: NDArray[np.float64], phi: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
    """ln Gamma' and phi' of one curve (analysis.scaling's scaling, in ln Gamma')."""
    span = float(phi.max() - phi.min())
    return np.log(gamma / locate_minimum(gamma, phi)), (phi - phi.min()) / span


def _collapse(curves: dict[str, pd.DataFrame]) -> Iterator[dict[str, object]]:
    """Spread of phi' between widths on a common Gamma' grid, against the spread that the
    curves' own noise gives (each curve's bootstrap draws scaled the same way: the location of
    its minimum moves with them)."""
    for frictional in (True, False):
        group = [c for c in curves.values() if bool(c.attrs["frictional"]) == frictional]
        attrs = {"scene": "frictional" if frictional else "frictionless"}
        if len({float(c.attrs["H"]) for c in group}) < 2:
            yield _row(attrs, "collapse", detail="needs two widths or more")
            continue
        flat = [str(c.attrs["scene"]) for c in group if not c.phi.max() > c.phi.min()]
        if flat:
            detail = f"{', '.join(flat)}: phi the same at every Gamma, nothing to scale"
            yield _row(attrs, "collapse", detail=detail)
            continue
        scaled = [_scaled(c.gamma.to_numpy(), c.phi.to_numpy()) for c in group]
        grid = np.linspace(max(x.min() for x, _ in scaled), min(x.max() for x, _ in scaled), 25)
        on_grid = np.array([np.interp(grid, x, y) for x, y in scaled])
        spread = float(np.mean(np.std(on_grid, axis=0, ddof=1)))
        noise_var = []
        for c in group:
            draws = [
                np.interp(grid, *_scaled(c.gamma.to_numpy(), d))
                for d in c.attrs["phi_draws"][:COLLAPSE_DRAWS]
            ]
            noise_var.append(np.var(draws, axis=0, ddof=1))
        level = float(np.mean(np.sqrt(np.mean(noise_var, axis=0))))
        yield _row(
            attrs,
            "collapse",
            value=spread,
            reference=level,
            verdict="holds" if spread <= 2.0 * level else "differs",
            detail=f"mean std of phi' between {len(group)} widths over Gamma' "
            f"{math.exp(grid[0]):.2f}-{math.exp(grid[-1]):.2f}, against {level:.3f} from the "
            "curves' own noise",
        )


def _steady_scene(r: pd.Series) -> dict[str, object]:
    return {"scene": f"H{r.H:g}_N{int(r.N)}_mu{r.mu:g} Gamma={r.gamma:g}", "H": r.H, "mu": r.mu}


def _lam_chi(r: pd.Series) -> dict[str, object]:
    return _row(
        _steady_scene(r),
        "lam_chi",
        value=float(r.lam_chi),
        error=float(r.lam_chi_se),
        reference=float(r.paper_lam_chi),
        verdict=_agrees(float(r.lam_chi), float(r.paper_lam_chi), float(r.lam_chi_se)),
        detail=f"{int(r.taps)} kept taps of {int(r.pours)} pours, {int(r.states)} states; "
        "s.e. by jackknife over pours",
    )


def _canonical_fit(r: pd.Series) -> dict[str, object]:
    # the test on one tap per pour: the taps of a pour are correlated, the pours are not
    p = float(r.p_one_per_pour)
    canonical_expected = float(r.gamma) > LOW_GAMMA
    fits = p >= SIGNIFICANCE
    return _row(
        _steady_scene(r),
        "canonical_fit" if canonical_expected else "not_canonical_low_gamma",
        value=p,
        reference=SIGNIFICANCE,
        verdict=("holds" if fits == canonical_expected else "differs")
        if np.isfinite(p)
        else "undecided",
        detail=f"G-test p on the last tap of each of {int(r.pours)} pours (p = {r.p:.2g} on "
        "every kept tap, as the paper's)",
    )


def _densest_unsampled(r: pd.Series) -> dict[str, object]:
    share, error = float(r.densest_share), float(r.densest_share_se)
    if share == 0.0:
        verdict = "holds"
    else:
        verdict = "differs" if share > 2.0 * error else "undecided"
    reference, detail = math.nan, f"{int(r.taps)} kept taps of {int(r.pours)} pours"
    if np.isfinite(r.lam_chi) and r.lam_chi != 0.0:
        reference = float(ba.canonical_pmf(int(r.N), float(r.H), float(r.lam_chi))[0])
        detail += f"; the canonical share at the fitted lam_chi {r.lam_chi:.3f} is {reference:.3f}"
    return _row(
        _steady_scene(r),
        "densest_unsampled",
        value=share,
        error=error,
        reference=reference,
        verdict=verdict,
        detail=detail,
    )


def steady_claims(table: pd.DataFrame, setting: str) -> pd.DataFrame:
    """Fig. 5's claims from a steady-state table of independent pours (the study fig5_pours'
    ``fig5_pours.csv``, analysis.pour_canonical.steady_state_table), for one setting: per
    frictionless Gamma the fitted lam_chi against the paper's and whether the canonical
    histogram fits (it should not at low Gamma), and at the largest Gamma, per mu, the share of
    taps in the densest state (the paper: never sampled)."""
    mine = table[table["setting"] == setting].sort_values(["mu", "gamma"], kind="stable")
    rows = []
    frictionless = mine[mine["mu"] < FRICTIONLESS_MU].dropna(subset=["lam_chi"])
    rows += [_lam_chi(r) for _, r in frictionless.iterrows() if np.isfinite(r.paper_lam_chi)]
    rows += [_canonical_fit(r) for _, r in frictionless.iterrows()]
    top = mine[np.isclose(mine["gamma"], mine["gamma"].max())].dropna(subset=["densest_share"])
    rows += [_densest_unsampled(r) for _, r in top.iterrows()]
    return pd.DataFrame(rows, columns=list(CLAIM_COLUMNS))


SCENE_CLAIMS: tuple[
    tuple[Callable[[pd.DataFrame], dict[str, object]], Callable[[dict], bool]], ...
] = (
    (_precision, lambda a: True),
    (_branches_agree, lambda a: True),
    (_cycles_agree, lambda a: True),
    (_branches_agree_each, lambda a: True),
    (_cycles_agree_each, lambda a: True),
    (_narrow_range, lambda a: True),
    (_minimum, lambda a: True),
    (_below_smax, lambda a: True),
    (_sigma_maximum, lambda a: bool(a["frictional"])),
    (_sigma_same_phi, lambda a: bool(a["frictional"])),
    (_sigma_vs_model, lambda a: not a["frictional"]),
    (_sigma_vs_exact, lambda a: not a["frictional"]),
    (_sigma_peak, lambda a: not a["frictional"] and float(a["H"]) < 1.3),
)


def claims_table(steps: pd.DataFrame, taps: pd.DataFrame) -> pd.DataFrame:
    """Every claim of ``CLAIM_COLUMNS`` the tables can answer, in a fixed order.

    ``steps``: the steps table (ramp rows are used); ``taps``: ramp taps with scene, H, N, mu,
    frictional, V_rigid and on_model.
    """
    curves = scene_curves(ramp_samples(steps))
    if "protocol" in taps.columns:
        taps = taps[taps["protocol"] == "ramp"]
    rows = list(_discrete_volumes(taps))
    for claim, applies in SCENE_CLAIMS:
        rows += [claim(c) for c in curves.values() if applies(c.attrs)]
    rows += list(_friction_extremes(curves))
    rows += list(_collapse(curves))
    return pd.DataFrame(rows, columns=list(CLAIM_COLUMNS))


CLAIM_TEXT = {
    "point_precision": "the design: phi(Gamma) points (branches pooled) reach their target s.e. "
    "(largest s.e., target)",
    "branches_agree": "the annealed ramp gives one phi per Gamma: its branches agree "
    "(mean down - up)",
    "cycles_agree": "the annealed ramp gives one phi per Gamma: its repetitions agree "
    "(mean first - last cycle)",
    "branches_agree_each": "the annealed ramp gives one phi per Gamma: its branches agree at "
    "every Gamma (largest |z| of down - up, its 95 % sign-flip value)",
    "cycles_agree_each": "the annealed ramp gives one phi per Gamma: its repetitions agree at "
    "every Gamma (largest |z| of first - last cycle, its 95 % sign-flip value)",
    "discrete_volumes": "frictionless V takes only the model's discrete values (share of taps)",
    "narrow_range": "tapping's phi range is much narrower than the model's (range, model's)",
    "phi_minimum": "phi(Gamma) has a minimum (its Gamma)",
    "below_phi_smax": "H = 1.28 frictional phi dips below phi_Smax (lowest phi - phi_Smax)",
    "above_phi_smax": "phi stays above phi_Smax (lowest phi - phi_Smax)",
    "sigma_maximum": "frictional sigma_V^2 has a maximum against phi (peak excess, sigma^4)",
    "sigma_same_phi": "frictional sigma_V^2 differs at the same phi (chi^2 per pair of Gammas)",
    "sigma_vs_model": "frictionless sigma_V^2 is near the model's curve (ratio)",
    "sigma_vs_exact": "frictionless sigma_V^2 is near the N-disk canonical ensemble's (ratio)",
    "sigma_peak_phi": "H = 1.28 frictionless sigma_V^2 peaks near phi = 0.633 (phi of the peak)",
    "friction_lowest": "friction gives the lowest phi (frictional - frictionless lowest)",
    "friction_highest": "friction gives the highest phi (frictional - frictionless highest)",
    "collapse": "the phi'-Gamma' curves collapse (spread of phi', noise level)",
    "lam_chi": "H = 1.846 frictionless canonical fit: lam_chi (paper's value)",
    "canonical_fit": "the canonical histogram fits at intermediate and high Gamma (G-test p)",
    "not_canonical_low_gamma": "low Gamma histograms are far from canonical (G-test p)",
    "densest_unsampled": "high Gamma never samples the densest state (share of taps)",
}


def _number(x: object, digits: int = 4) -> str:
    return "-" if not isinstance(x, float) or math.isnan(x) else f"{x:.{digits}g}"


def claims_markdown(table: pd.DataFrame) -> str:
    """The claims table as markdown: claim, scene, value +- error, reference, verdict, detail."""
    lines = [
        "| claim | scene | value ± error | reference | verdict | detail |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for row in table.itertuples(index=False):
        value = _number(row.value)
        if isinstance(row.error, float) and not math.isnan(row.error):
            value += f" ± {_number(row.error, 2)}"
        text = CLAIM_TEXT.get(str(row.claim), str(row.claim))
        lines.append(
            f"| {text} | {row.scene} | {value} | {_number(row.reference)} | {row.verdict} "
            f"| {row.detail} |"
        )
    return "\n".join(lines) + "\n"


def side_by_side_markdown(claims: dict[str, pd.DataFrame]) -> str:
    """Several runs' claims tables as one markdown table: a value +- error (verdict) column per
    run, rows matched on (claim, scene); the runs in the given order."""
    names = list(claims)
    keyed = {
        name: {(r.claim, r.scene): r for r in table.itertuples(index=False)}
        for name, table in claims.items()
    }
    keys = list(dict.fromkeys(k for name in names for k in keyed[name]))
    lines = [
        "| claim | scene | " + " | ".join(names) + " |",
        "| --- | --- |" + " --- |" * len(names),
    ]
    for claim, scene in keys:
        cells = []
        for name in names:
            row = keyed[name].get((claim, scene))
            if row is None:
                cells.append("-")
                continue
            value = _number(row.value)
            if isinstance(row.error, float) and not math.isnan(row.error):
                value += f" ± {_number(row.error, 2)}"
            cells.append(f"{value} ({row.verdict})")
        lines.append(f"| {CLAIM_TEXT.get(claim, claim)} | {scene} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
