"""analysis.paper_claims on synthetic ramps whose answers are known by construction."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from analysis import bowles_ashwin as ba
from analysis.paper_claims import (
    CLAIM_COLUMNS,
    claims_table,
    side_by_side_markdown,
    steady_claims,
)

GAMMAS = np.arange(1.25, 20.01, 1.25)


def ramp_steps(
    H: float,
    N: int,
    mu: float,
    phi_of_gamma,
    noise: float,
    samples: int = 8,
    seed: int = 0,
) -> pd.DataFrame:
    """Step rows of one scene: `samples` one-tap samples per Gamma, half per direction."""
    rng = np.random.default_rng(seed)
    rows = []
    for gamma in GAMMAS:
        for k in range(samples):
            scale = noise(gamma) if callable(noise) else noise
            phi = phi_of_gamma(gamma) + scale * rng.standard_normal()
            rows.append(
                {
                    "scene": f"H{H}_N{N}_mu{mu}",
                    "H": H,
                    "N": N,
                    "mu": mu,
                    "frictional": mu >= 1e-4,
                    "instance": k // 4,
                    "cycle": (k // 2) % 2,
                    "direction": "down" if k % 2 == 0 else "up",
                    "gamma_nominal": float(gamma),
                    "n": 1,
                    "phi_mean": phi,
                    "V_mean": N * (math.pi / 4.0) / phi,
                    "V_var": math.nan,
                }
            )
    return pd.DataFrame(rows)


def lattice_taps(H: float, N: int, mu: float, count: int) -> pd.DataFrame:
    m = np.arange(count) % ((N - 2) // 2 + 1)
    return pd.DataFrame(
        {
            "scene": f"H{H}_N{N}_mu{mu}",
            "H": H,
            "N": N,
            "mu": mu,
            "frictional": mu >= 1e-4,
            "protocol": "ramp",
            "V_rigid": np.asarray(ba.exact_volume(N, m, H)),
            "on_model": True,
        }
    )


def parabola(minimum: float, at: float, curvature: float = 2e-4):
    return lambda g: minimum + curvature * (g - at) ** 2


def claim(table: pd.DataFrame, name: str, scene: str | None = None) -> pd.Series:
    rows = table[table.claim == name]
    if scene is not None:
        rows = rows[rows.scene == scene]
    assert len(rows) == 1, rows
    return rows.iloc[0]


def test_a_parabolic_ramp_has_its_minimum_where_it_was_put():
    """phi(Gamma) = 0.70 + 2e-4 (Gamma - 7)^2, noise 1e-3: the minimum at 7 within 2 s.e."""
    steps = ramp_steps(1.846, 24, 0.5, parabola(0.70, 7.0), noise=1e-3)
    table = claims_table(steps, lattice_taps(1.846, 24, 1e-5, 0))
    row = claim(table, "phi_minimum")
    assert row.verdict == "holds"
    assert abs(row.value - 7.0) <= 2.0 * row.error
    assert 0.0 < row.error < 1.5


def test_a_flat_ramp_shows_no_minimum():
    steps = ramp_steps(1.846, 24, 0.5, lambda g: 0.70, noise=1e-3)
    row = claim(claims_table(steps, lattice_taps(1.846, 24, 1e-5, 0)), "phi_minimum")
    assert row.verdict == "undecided"


def test_frictional_sigma_at_the_same_phi_is_told_from_noise():
    """A V-shaped phi(Gamma) about Gamma = 10: the same phi on both sides. Four times the noise
    on the high-Gamma side (16x sigma_V^2) holds; the same noise on both sides does not."""
    shape = lambda g: 0.70 + 1e-3 * abs(g - 10.0)  # noqa: E731
    taps = lattice_taps(1.846, 24, 1e-5, 0)
    louder = ramp_steps(1.846, 24, 0.5, shape, noise=lambda g: 2e-3 if g > 10 else 5e-4, samples=16)
    row = claim(claims_table(louder, taps), "sigma_same_phi")
    assert row.verdict == "holds" and row.value > 3.0
    same = ramp_steps(1.846, 24, 0.5, shape, noise=5e-4, samples=16)
    row = claim(claims_table(same, taps), "sigma_same_phi")
    assert row.verdict == "undecided" and row.value < 2.5


def test_frictionless_volumes_off_the_lattice_are_counted():
    """One tap of 40 moved 0.01 sigma^2 off the lattice: 39/40 on it, verdict differs."""
    taps = lattice_taps(1.28, 17, 1e-5, 40)
    steps = ramp_steps(1.28, 17, 1e-5, parabola(0.633, 5.0, 1e-5), noise=2e-4)
    assert claim(claims_table(steps, taps), "discrete_volumes").verdict == "holds"
    taps.loc[3, "V_rigid"] += 0.01
    row = claim(claims_table(steps, taps), "discrete_volumes")
    assert row.value == pytest.approx(39 / 40, abs=1e-12)
    assert row.verdict == "differs"


def test_h128_frictional_dip_below_phi_smax_is_told_from_noise():
    smax = ba.phi_limits(1.28)["phi_smax"]
    taps = lattice_taps(1.28, 17, 1e-5, 0)
    deep = ramp_steps(1.28, 17, 0.5, parabola(smax - 0.003, 5.0, 2e-5), noise=3e-4)
    row = claim(claims_table(deep, taps), "below_phi_smax")
    assert row.verdict == "holds"
    assert row.value == pytest.approx(-0.003, abs=5 * row.error)
    shallow = ramp_steps(1.28, 17, 0.5, parabola(smax + 0.003, 5.0, 2e-5), noise=3e-4)
    assert claim(claims_table(shallow, taps), "below_phi_smax").verdict == "differs"


def test_friction_extremes_compare_the_two_mu_at_one_width():
    rough = ramp_steps(1.846, 24, 0.5, lambda g: 0.68 + 0.004 * g, noise=5e-4, seed=1)
    smooth = ramp_steps(1.846, 24, 1e-5, lambda g: 0.70 + 0.001 * g, noise=5e-4, seed=2)
    table = claims_table(pd.concat([rough, smooth]), lattice_taps(1.846, 24, 1e-5, 0))
    lowest, highest = claim(table, "friction_lowest"), claim(table, "friction_highest")
    assert lowest.value == pytest.approx(0.68 + 0.005 - 0.70 - 0.00125, abs=0.002)
    assert (lowest.verdict, highest.verdict) == ("holds", "holds")


def test_collapse_needs_two_widths_and_sees_a_shared_shape():
    shape = parabola(0.0, 6.0, 1.0)
    one = ramp_steps(1.846, 24, 0.5, lambda g: 0.70 + 0.0004 * shape(g), noise=2e-4)
    table = claims_table(one, lattice_taps(1.846, 24, 1e-5, 0))
    assert claim(table, "collapse", "frictional").verdict == "not measured"
    # the same shape at another width, scaled to its own range, collapses onto the first
    other = ramp_steps(1.78, 22, 0.5, lambda g: 0.65 + 0.0002 * shape(g), noise=1e-4, seed=3)
    both = claims_table(pd.concat([one, other]), lattice_taps(1.846, 24, 1e-5, 0))
    assert claim(both, "collapse", "frictional").verdict == "holds"
    # a curve with its minimum elsewhere and a different shape does not
    bent = ramp_steps(1.78, 22, 0.5, lambda g: 0.65 + 0.002 * abs(g - 2.0) ** 0.5, noise=1e-4)
    apart = claims_table(pd.concat([one, bent]), lattice_taps(1.846, 24, 1e-5, 0))
    assert claim(apart, "collapse", "frictional").verdict == "differs"


def test_the_claims_table_is_the_same_on_every_build():
    steps = ramp_steps(1.28, 17, 1e-5, parabola(0.633, 5.0, 1e-5), noise=2e-4)
    taps = lattice_taps(1.28, 17, 1e-5, 20)
    first, second = (
        claims_table(steps, taps),
        claims_table(steps.sample(frac=1, random_state=4), taps),
    )
    assert list(first.columns) == list(CLAIM_COLUMNS)
    pd.testing.assert_frame_equal(first, second)


def test_side_by_side_matches_rows_on_claim_and_scene():
    steps = ramp_steps(1.28, 17, 1e-5, parabola(0.633, 5.0, 1e-5), noise=2e-4)
    one = claims_table(steps, lattice_taps(1.28, 17, 1e-5, 20))
    other = one[one.claim != "phi_minimum"]
    text = side_by_side_markdown({"liggghts": one, "box2d": other})
    lines = text.splitlines()
    assert lines[0] == "| claim | scene | liggghts | box2d |"
    assert len(lines) == 2 + len(one)
    (minimum,) = [line for line in lines if line.startswith("| phi(Gamma) has a minimum")]
    row = claim(one, "phi_minimum")
    assert minimum.endswith(f"({row.verdict}) | - |")


def test_a_flat_curve_cannot_be_scaled_so_no_collapse_verdict():
    """A chain that keeps its packing gives the same phi at every Gamma (Box2D frictionless):
    phi' is undefined, so the collapse is not measured rather than failed."""
    shape = parabola(0.0, 6.0, 1.0)
    curved = ramp_steps(1.846, 24, 1e-5, lambda g: 0.70 + 0.0004 * shape(g), noise=2e-4)
    flat = ramp_steps(1.48, 18, 1e-5, lambda g: 0.59, noise=0.0)
    table = claims_table(pd.concat([curved, flat]), lattice_taps(1.846, 24, 1e-5, 0))
    row = claim(table, "collapse", "frictionless")
    assert row.verdict == "not measured" and "H1.48_N18_mu1e-05" in row.detail


def steady_row(setting: str, mu: float, gamma: float, **values: float) -> dict[str, object]:
    """One row of a fig5_pours.csv-like steady-state table at the paper's Fig. 5 scene."""
    row: dict[str, object] = {"setting": setting, "engine": setting, "H": 1.846, "N": 24}
    row |= {"mu": mu, "gamma": gamma, "pours": 80, "taps": 400, "states": 5}
    row |= {"densest_share": 0.0, "densest_share_se": 0.0, "lam_chi": math.nan}
    row |= {"lam_chi_se": math.nan, "p": math.nan, "p_one_per_pour": math.nan}
    row |= {"paper_lam_chi": {1.9: 0.52, 5.1: 0.58, 14.4: 0.38}[gamma] if mu < 1e-3 else math.nan}
    return row | values


def test_steady_claims_give_the_verdicts_their_numbers_imply() -> None:
    """lam_chi within 2 s.e. of the paper's holds, 5 s.e. away differs; a rejected canonical
    fit at low Gamma holds and at high Gamma differs; a densest share of 0 holds, 0.16 +- 0.02
    differs, and its reference is the canonical share at the fitted lam_chi; other settings'
    rows are not read."""
    table = pd.DataFrame(
        [
            steady_row("accurate", 1e-5, 1.9, lam_chi=0.50, lam_chi_se=0.02, p_one_per_pour=0.001),
            steady_row("accurate", 1e-5, 5.1, lam_chi=0.68, lam_chi_se=0.02, p_one_per_pour=0.3),
            steady_row(
                "accurate",
                1e-5,
                14.4,
                lam_chi=0.39,
                lam_chi_se=0.01,
                p_one_per_pour=0.01,
                densest_share=0.16,
                densest_share_se=0.02,
            ),
            steady_row("accurate", 0.5, 14.4),
            steady_row("box2d", 1e-5, 5.1, lam_chi=0.1, lam_chi_se=0.01, p_one_per_pour=0.0),
        ]
    )
    claims = steady_claims(table, "accurate")
    assert list(claims.columns) == list(CLAIM_COLUMNS)
    verdict = {(r.claim, r.scene.split("Gamma=")[1], r.mu): r.verdict for r in claims.itertuples()}
    assert verdict == {
        ("lam_chi", "1.9", 1e-5): "holds",
        ("lam_chi", "5.1", 1e-5): "differs",
        ("lam_chi", "14.4", 1e-5): "holds",
        ("not_canonical_low_gamma", "1.9", 1e-5): "holds",
        ("canonical_fit", "5.1", 1e-5): "holds",
        ("canonical_fit", "14.4", 1e-5): "differs",
        ("densest_unsampled", "14.4", 0.5): "holds",
        ("densest_unsampled", "14.4", 1e-5): "differs",
    }
    densest = claims[(claims.claim == "densest_unsampled") & (claims.mu < 1e-3)].iloc[0]
    assert densest.reference == pytest.approx(ba.canonical_pmf(24, 1.846, 0.39)[0], rel=1e-12)
    assert 0.0 < densest.reference < 1.0
    assert steady_claims(table, "no such setting").empty


@pytest.mark.parametrize(("noise", "verdict"), [(0.002, "holds"), (0.012, "differs")])
def test_the_design_precision_is_the_largest_point_error_against_its_target(noise, verdict):
    """8 samples per Gamma from 2 instances: s.e. ~ noise / sqrt(8) against H = 1.846's 0.003;
    the instances asked for scale as the squared ratio."""
    steps = ramp_steps(1.846, 24, 0.5, lambda g: 0.70, noise=noise)
    row = claim(claims_table(steps, lattice_taps(1.846, 24, 1e-5, 0)), "point_precision")
    assert row.reference == 0.003
    assert row.verdict == verdict
    # the largest of 16 s.e. estimates from 8 samples each: within 1.6x of the true s.e.
    assert noise / math.sqrt(8) <= row.value <= 1.6 * noise / math.sqrt(8)
    needed = int(row.detail.split("); ")[1].split()[0])
    assert needed == max(1, math.ceil(2 * (row.value / 0.003) ** 2 - 1e-9))


def test_the_design_precision_at_h128_asks_for_its_tighter_target():
    steps = ramp_steps(1.28, 17, 0.5, lambda g: 0.80, noise=0.004)
    row = claim(claims_table(steps, lattice_taps(1.28, 17, 1e-5, 0)), "point_precision")
    assert row.reference == 0.001
    assert row.verdict == "differs"


@pytest.mark.parametrize(("offset", "verdict"), [(0.0, "holds"), (0.004, "differs")])
def test_branches_agree_unless_one_branch_is_offset(offset, verdict):
    """Down branch shifted by `offset` against noise 1e-3 over 16 Gamma x 4 chain-cycles: the
    mean down - up is the offset within 2 s.e., and it is told from no offset."""
    steps = ramp_steps(1.846, 24, 0.5, lambda g: 0.70, noise=1e-3)
    steps.loc[steps.direction == "down", "phi_mean"] += offset
    row = claim(claims_table(steps, lattice_taps(1.846, 24, 1e-5, 0)), "branches_agree")
    assert row.verdict == verdict
    assert abs(row.value - offset) <= 2.0 * row.error
    assert 0.0 < row.error < 1e-3


def test_branches_agree_for_chains_locked_in_one_packing():
    steps = ramp_steps(1.846, 24, 1e-5, lambda g: 0.70, noise=0.0)
    row = claim(claims_table(steps, lattice_taps(1.846, 24, 1e-5, 0)), "branches_agree")
    assert (row.value, row.error, row.verdict) == (0.0, 0.0, "holds")


def test_a_first_cycle_looser_than_the_last_is_told_and_branches_still_agree():
    """The first cycle 0.005 looser (a pour not yet annealed) against noise 1e-3: the cycles
    differ by that within 2 s.e., the branches (both cycles alike) agree."""
    steps = ramp_steps(1.846, 24, 0.5, lambda g: 0.70, noise=1e-3)
    steps.loc[steps.cycle == 0, "phi_mean"] -= 0.005
    table = claims_table(steps, lattice_taps(1.846, 24, 1e-5, 0))
    cycles = claim(table, "cycles_agree")
    assert cycles.verdict == "differs" and abs(cycles.value + 0.005) <= 2.0 * cycles.error
    assert claim(table, "branches_agree").verdict == "holds"


def canonical_steps(H: float, N: int, lam_by_gamma, samples: int, seed: int = 5) -> pd.DataFrame:
    """Frictionless one-tap samples drawn from the exact N-disk canonical ensemble at each
    Gamma's lam_chi: a column that is an Edwards ensemble, state by state."""
    rng = np.random.default_rng(seed)
    states = ba.allowed_states(N, H)
    rows = []
    for gamma in GAMMAS:
        p = ba.canonical_pmf(N, H, lam_by_gamma(gamma))
        for k, i in enumerate(rng.choice(len(states), size=samples, p=p)):
            rows.append(
                {
                    "scene": f"H{H}_N{N}_mu1e-05",
                    "H": H,
                    "N": N,
                    "mu": 1e-5,
                    "frictional": False,
                    "instance": k // 4,
                    "cycle": (k // 2) % 2,
                    "direction": "down" if k % 2 == 0 else "up",
                    "gamma_nominal": float(gamma),
                    "n": 1,
                    "phi_mean": float(states.phi.iloc[i]),
                    "V_mean": float(states.V.iloc[i]),
                    "V_var": math.nan,
                }
            )
    return pd.DataFrame(rows)


def test_a_canonical_column_meets_the_exact_ensemble_not_the_large_n_curve():
    """Samples drawn from the N = 24 canonical ensemble (lam_chi 0.3-0.6 over Gamma): their
    sigma_V^2 is the exact ensemble's within 2 s.e., and measurably below the large-N curve's
    at the same phi (the finite-N ensemble fluctuates less)."""
    steps = canonical_steps(1.846, 24, lambda g: 0.3 + 0.3 * g / 20.0, samples=400)
    table = claims_table(steps, lattice_taps(1.846, 24, 1e-5, 0))
    exact, large_n = claim(table, "sigma_vs_exact"), claim(table, "sigma_vs_model")
    assert exact.verdict == "holds" and abs(exact.value - 1.0) <= 2.0 * exact.error
    assert 0.0 < exact.error < 0.05
    assert large_n.verdict == "differs" and large_n.value < 0.9


def test_a_scenes_errors_do_not_depend_on_the_other_scenes_of_the_table():
    """Adding a scene (here one sorted before it) leaves another scene's bootstrap errors as
    they were: each scene draws from its own seeded generator."""
    wide = ramp_steps(1.846, 24, 0.5, parabola(0.70, 7.0), noise=1e-3)
    narrow = ramp_steps(1.28, 17, 0.5, lambda g: 0.633, noise=1e-3, seed=2)
    alone = claims_table(wide, lattice_taps(1.846, 24, 1e-5, 0))
    both = claims_table(pd.concat([narrow, wide]), lattice_taps(1.846, 24, 1e-5, 0))
    for name in ("phi_minimum", "sigma_maximum"):
        a, b = claim(alone, name, "H1.846_N24_mu0.5"), claim(both, name, "H1.846_N24_mu0.5")
        assert (a.value, a.error) == (b.value, b.error), name


def test_one_gammas_hysteresis_is_told_at_every_gamma_where_the_mean_hides_it():
    """The down branch 0.004 denser at one Gamma only, noise 1e-3, 10 chains x 2 cycles: the
    mean down - up over 16 Gammas (0.00025) stays within its error, the every-Gamma test finds
    the Gamma; without the offset it holds, and with too few chains it cannot decide."""
    steps = ramp_steps(1.846, 24, 0.5, lambda g: 0.70, noise=1e-3, samples=40)
    local = (steps.direction == "down") & (steps.gamma_nominal == GAMMAS[5])
    clean = claims_table(steps, lattice_taps(1.846, 24, 1e-5, 0))
    assert claim(clean, "branches_agree_each").verdict == "holds"
    steps.loc[local, "phi_mean"] += 0.004
    table = claims_table(steps, lattice_taps(1.846, 24, 1e-5, 0))
    assert claim(table, "branches_agree").verdict == "holds"
    each = claim(table, "branches_agree_each")
    assert each.verdict == "differs" and each.value > each.reference
    assert each.detail.startswith(f"20 samples; largest |z| at Gamma {GAMMAS[5]:g}: ")
    found = float(each.detail.split(": ")[1].split()[0])
    assert abs(found - 0.004) <= 3 * math.sqrt(2) * 1e-3 / math.sqrt(20)  # 3 s.e.
    assert claim(table, "cycles_agree_each").verdict == "holds"  # both cycles carry it
    few = ramp_steps(1.846, 24, 0.5, lambda g: 0.70, noise=1e-3, samples=8)
    few.loc[(few.direction == "down") & (few.gamma_nominal == GAMMAS[5]), "phi_mean"] += 0.004
    row = claim(claims_table(few, lattice_taps(1.846, 24, 1e-5, 0)), "branches_agree_each")
    assert row.verdict == "undecided" and "smallest possible 0.12" in row.detail
