"""Hard cases stay numerically stable (issue 7): real LIGGGHTS runs at the `fast` preset.

Each case runs a few taps through `tapcolumn.segment.run_segment`, which already stops on a
violated invariant (finite, settled overlap < 0.1 sigma over all disk pairs and walls, vertical
order, at rest); the tests check the invariants again and then that the values are physical:

* order: disks keep their bottom-to-top order (no tunnelling; the runner's invariant);
* overlap: the deepest settled overlap over *all* disk pairs and the walls is below
  - frictionless: the Hertz static overlap of a disk-disk contact carrying twice the column's
    weight W = N m g at the shallowest contact angle, F = 2 W / z(H) (an upper bound on every
    static contact force when walls carry no weight);
  - frictional: the elastic overlap of one binary impact at the scene's largest impact speed
    (contact.largest_impact_speed), since friction can lock in forces far above W;
* phi: within the model's allowed range plus the overlap slack. Every gap is at least
  sqrt((1 - d_pair)^2 - (H - 1 + 2 d_wall)^2) (touching disks pressed into the walls), which
  bounds phi from above; the rigid-limit phi (overlaps removed) is at most the model's phi_max,
  and, frictionless, at least its phi_min. Frictional columns have no lower bound: friction
  can hold a wedged pack above a void (seen at Gamma = 40: a 2.4 sigma gap, phi = 0.53 below
  the model's phi_min = 0.555);
* at rest: the largest disk kinetic energy is below the settling threshold.

Cases (N = 8 unless said, seed 1, e = 0.058, each at mu = 1e-5 and 0.5): Gamma = 20 and 40,
H = 1.01 and 1.865 at Gamma = 10, the lowest restitution LIGGGHTS accepts (e = 0.046; e = 0.01 is
refused by the engine), and a tall column N = 96 at Gamma = 5 (frictionless: the static load
grows to the base as Hertz says; frictional: the walls carry part of it). Heavy frictionless
columns do not settle within the settling budget: N = 96 of unit mass is a strict xfail
documenting the error (the smallest failing N found is 80).
"""

from __future__ import annotations

import copy
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis import bowles_ashwin, geometry
from tapcolumn import config as cfg
from tapcolumn import contact, observables, scene, segment
from tapcolumn.deck import DeckPhysics
from tapcolumn.errors import EngineError

REPO = Path(__file__).resolve().parent.parent
CONFIG = cfg.load(REPO / "config.yaml")  # preset fast, e = 0.058, total mass 24
FRICTIONS = (1e-5, 0.5)
GAP_SLACK = 1e-6  # sigma: float32 positions (analysis.dumps) at column heights < 100
pytestmark = pytest.mark.engine


@dataclass(frozen=True)
class Case:
    H: float
    mu: float
    N: int = 8
    gamma: float = 10.0
    taps: int = 2
    restitution: float | None = None
    unit_mass: bool = False  # total mass N (disk mass 1) instead of the config's 24
    monitor: int = 0  # overlap monitor interval in steps (0: off)
    youngs: float | None = None  # Young's modulus instead of the fast preset's


def deck(case: Case, seed: int = 1) -> DeckPhysics:
    """Deck parameters of a case, through the same validation as a config file."""
    raw = copy.deepcopy(CONFIG)
    sc = {"H": case.H, "mu": case.mu, "N": case.N}
    if case.restitution is not None:
        sc["restitution"] = case.restitution
    raw["scenes"] = [sc]
    raw["steady"]["widths"] = []
    if case.unit_mass:
        raw["material"]["total_mass"] = float(case.N)
    if case.youngs is not None:
        raw.setdefault("presets", {})["fast"] = {
            **cfg.load_schema()["properties"]["presets"]["default"]["fast"],
            "youngs_modulus": case.youngs,
        }
    study = cfg.validate(raw, source="hard case")
    params = scene.deck_physics(
        study["scenes"][0], study, seed=seed, preset_name="fast", gamma_max=case.gamma
    )
    return params


def tap(case: Case, out: Path, seed: int = 1) -> tuple[DeckPhysics, pd.DataFrame]:
    params = deck(case, seed)
    table = segment.run_segment(
        params, [case.gamma] * case.taps, out, monitor_overlap_every=case.monitor
    )
    assert len(table) == case.taps
    return params, table


def static_bound(params: DeckPhysics) -> float:
    weight = params.N * params.mass * params.gravity
    pair, _ = contact.disk_contacts(params.mass, 0.5, params.youngs, params.poisson)
    return contact.static_overlap(pair, 2.0 * weight / geometry.zigzag_gap(params.H))


def impact_bound(params: DeckPhysics) -> float:
    contacts = contact.disk_contacts(params.mass, 0.5, params.youngs, params.poisson)
    return max(contact.max_impact_overlap(c, params.impact_speed) for c in contacts)


def assert_physical(params: DeckPhysics, table: pd.DataFrame) -> dict[str, float]:
    """The invariants and the physical bounds of the module docstring; returns the extremes."""
    observables.check_invariants(params, table)
    h, n = params.H, params.N
    states = bowles_ashwin.allowed_states(n, h)
    phi_max, phi_min = states.phi.max(), states.phi.min()
    frictionless = not params.frictional
    bound = static_bound(params) if frictionless else impact_bound(params)
    worst = {"overlap": 0.0, "bound": bound, "gap_margin": math.inf}
    for row in table.itertuples():
        ys, xs = np.asarray(row.heights), np.asarray(row.xs)
        assert np.isfinite(ys).all() and np.isfinite(xs).all()
        assert row.order_ok, f"tap {row.tap}: disks swapped"
        assert row.ke_max < params.settle_ke_abs, f"tap {row.tap}: not at rest"
        d_pair = observables.any_pair_overlap(xs, ys)
        d_wall = geometry.wall_overlap(xs, ys, h)
        assert max(d_pair, d_wall) < bound, (
            f"tap {row.tap}: settled overlap {max(d_pair, d_wall):.3g} >= bound {bound:.3g}"
        )
        gaps = np.diff(ys)
        gap_min = math.sqrt((1.0 - d_pair) ** 2 - (h - 1.0 + 2.0 * d_wall) ** 2)
        assert gaps.min() >= gap_min - GAP_SLACK, (gaps.min(), gap_min)
        phi_hi = n * math.pi / 4.0 / (h * (1.0 + (n - 1) * gap_min))
        assert row.phi <= phi_hi + 1e-9, (row.phi, phi_hi)
        assert row.phi_rigid <= row.phi + 1e-12  # removing overlaps only opens the column
        assert row.phi_rigid <= phi_max * (1 + 1e-9), (row.phi_rigid, phi_max)
        if frictionless:  # no wall friction: every disk rests on the one below, on-model
            assert row.phi_rigid >= phi_min * (1 - 1e-9), (row.phi_rigid, phi_min)
            assert gaps.max() <= 1.0 + GAP_SLACK and row.on_model, (gaps.max(), row.gap_code)
        worst["overlap"] = max(worst["overlap"], d_pair, d_wall)
        worst["gap_margin"] = min(worst["gap_margin"], gaps.min() - gap_min)
    return worst


# --- the hardest impacts -------------------------------------------------------------------------


@pytest.mark.parametrize("mu", FRICTIONS)
def test_gamma_20(tmp_path, mu):
    params, table = tap(Case(H=1.846, mu=mu, gamma=20.0), tmp_path)
    assert_physical(params, table)


@pytest.mark.slow
@pytest.mark.parametrize("mu", FRICTIONS)
def test_gamma_40_with_overlap_monitor(tmp_path, mu):
    """The hardest tap: also the deepest overlap at any time of the tap (monitor every 10
    steps, a collision lasts 20) stays below the single-impact bound, and no disk ever
    penetrates a wall or the base by more than it."""
    params, table = tap(Case(H=1.846, mu=mu, gamma=40.0, monitor=10), tmp_path)
    assert_physical(params, table)
    bound = impact_bound(params)
    assert (table.max_overlap < bound).all(), (table.max_overlap.tolist(), bound)
    monitor = np.loadtxt(tmp_path / "overlaps.txt", comments="#", ndmin=2)
    assert len(monitor) > table.steps.sum() // 10 - 2 * len(table)  # it covered the taps
    assert monitor[:, 1:].max() < bound
    (tmp_path / "overlaps.txt").unlink()  # ~15 MB; pytest keeps its last temp directories


@pytest.mark.parametrize("mu", FRICTIONS)
def test_stiffer_than_the_engines_si_guard(tmp_path, mu):
    """Y = 4e9 (10x accurate, the rigid-limit study's direction): LIGGGHTS refuses Y > 1e9
    unless told the particles are hard, so the deck says so and the taps run; the deepest
    overlap during the taps (monitored every 10 steps) stays below the single-impact bound of
    that stiffness (3.8e-3 sigma at Gamma = 10, against 9.5e-3 at accurate's 4e8)."""
    params, table = tap(Case(H=1.846, mu=mu, gamma=10.0, youngs=4e9, monitor=10), tmp_path)
    assert params.youngs == 4e9
    assert "hard_particles  yes" in (tmp_path / "in.tap").read_text()
    assert_physical(params, table)
    assert (table.max_overlap < impact_bound(params)).all()
    (tmp_path / "overlaps.txt").unlink()


# --- widths at both ends of the model ---------------------------------------------------------


@pytest.mark.parametrize("mu", FRICTIONS)
def test_nearly_single_file_h_1_01(tmp_path, mu):
    params, table = tap(Case(H=1.01, mu=mu), tmp_path)
    assert_physical(params, table)
    # every gap is within the overlap slack of stacked (1) or zigzag (~1 - 5e-5 at H = 1.01)
    for row in table.itertuples():
        assert np.all(np.abs(np.diff(row.heights) - 1.0) < 1e-3)


@pytest.mark.parametrize("mu", FRICTIONS)
def test_at_the_edge_h_1_865(tmp_path, mu):
    """At H = 1.865 a zigzag pair i, i+2 on one wall is 2 z = 1.0035 apart: the soft contacts'
    compression brings next-nearest neighbours into contact, which the all-pairs overlap (in
    the runner's invariant since issue 7) sees and the neighbour-only pair_overlap does not."""
    params, table = tap(Case(H=1.865, mu=mu), tmp_path)
    worst = assert_physical(params, table)
    assert worst["overlap"] < 0.01
    for row in table.itertuples():
        ys, xs = np.asarray(row.heights), np.asarray(row.xs)
        next_nearest = 1.0 - np.hypot(xs[2:] - xs[:-2], ys[2:] - ys[:-2])
        assert 0.0 < next_nearest.max() < worst["bound"]  # they touch (1.6-2.5e-4 sigma seen)
        assert next_nearest.max() <= observables.any_pair_overlap(xs, ys) + 1e-12


# --- restitution -------------------------------------------------------------------------------


def test_lowest_restitution_liggghts_accepts(tmp_path):
    """Target e = 0.046 at Gamma = 20: its calibrated engine input (scene.engine_restitution)
    is just above 0.05, the smallest LIGGGHTS 3.8 accepts - the strongest normal damping the
    engine can run."""
    params, table = tap(Case(H=1.846, mu=1e-5, gamma=20.0, taps=1, restitution=0.046), tmp_path)
    assert 0.05 < params.restitution_input < 0.052
    assert_physical(params, table)


def test_restitution_0_01_is_refused_by_liggghts_with_one_line(tmp_path):
    """The schema accepts 0 < e <= 1, but LIGGGHTS 3.8 refuses an input restitution <= 0.05
    ('0.05 < coefficientRestitution <= 1 required'); e = 0.01 would be handed to it as 0.0135
    (calibrated), so the runner refuses it before starting the engine, in one line."""
    params = deck(Case(H=1.846, mu=0.5, gamma=20.0, taps=1, restitution=0.01))
    assert params.restitution_input < 0.05
    with pytest.raises(EngineError) as info:
        segment.run_segment(params, [20.0], tmp_path)
    message = str(info.value)
    assert "\n" not in message
    # refused before the engine starts, naming the scene, the restitution and the limit
    assert "restitution = 0.01 needs engine input" in message
    assert "LIGGGHTS 3.8 accepts only 0.05 < e <= 1" in message
    assert not any((tmp_path / n).exists() for n in segment.outputs())
    assert not (tmp_path / "failed").exists()


# --- a tall column -------------------------------------------------------------------------------


def pair_overlaps(row) -> np.ndarray:
    ys, xs = np.asarray(row.heights), np.asarray(row.xs)
    return 1.0 - np.hypot(np.diff(xs), np.diff(ys))


@pytest.mark.slow
def test_tall_frictional_column_unit_disks(tmp_path):
    """N = 96 disks of mass 1 (weight 96 m g, four times the paper's N = 24 column). With
    friction the walls carry part of the weight (Janssen): the base force, from its Hertz
    overlap, is below the column's weight, and the contacts' overlaps do not grow down the
    column the way the frictionless ones do (measured: base 13-45 % of the weight, pair
    overlaps 1-4e-3 sigma all along)."""
    params, table = tap(Case(H=1.846, mu=0.5, N=96, gamma=5.0, unit_mass=True), tmp_path)
    assert_physical(params, table)
    _, wall = contact.disk_contacts(params.mass, 0.5, params.youngs, params.poisson)
    weight = params.N * params.mass * params.gravity
    for row in table.itertuples():
        assert 0.0 < 0.5 - row.heights[0] < contact.static_overlap(wall, weight)


@pytest.mark.slow
def test_tall_frictionless_column_carries_its_weight_to_the_base(tmp_path):
    """N = 96 frictionless disks (the config's total mass 24): the walls carry no weight, so
    the base overlap is the Hertz static overlap under the whole weight N m g, and each contact
    carries the weight above it (normal force W_above d / dy), largest at the bottom.

    Tolerance 20 %: the settling criterion (largest disk kinetic energy below 1e-8 m g sigma)
    can stop a tall column at a turning point of its slow breathing oscillation, whose
    amplitude is a few percent of the static compression at N = 96 (1-2 % at N = 8).
    """
    params, table = tap(Case(H=1.846, mu=1e-5, N=96, gamma=5.0, taps=1), tmp_path)
    assert_physical(params, table)
    pair, wall = contact.disk_contacts(params.mass, 0.5, params.youngs, params.poisson)
    (row,) = table.itertuples()
    ys = np.asarray(row.heights)
    base = contact.static_overlap(wall, params.N * params.mass * params.gravity)
    assert 0.5 - ys[0] == pytest.approx(base, rel=0.2)
    overlaps = pair_overlaps(row)
    dy = np.diff(ys)
    weight_above = params.mass * params.gravity * np.arange(params.N - 1, 0, -1)
    expected = [
        contact.static_overlap(pair, w * (1.0 - o) / g)
        for w, o, g in zip(weight_above, overlaps, dy, strict=True)
    ]
    np.testing.assert_allclose(overlaps, expected, rtol=0.2)
    assert overlaps[:10].mean() > 3.0 * overlaps[-10:].mean()


@pytest.mark.slow
def test_heavy_frictionless_tall_column_settles(tmp_path):
    """N = 96 frictionless disks of mass 1 (weight 96 m g) at the fast preset. Before the
    restitution input was calibrated (0.058 handed to the engine as is) this stopped in the pour
    with 'not settled after 200.0 time units': the upper disks kept sliding up and down the
    frictionless walls together in a slow (period ~1.6) oscillation; unit-mass columns of
    N = 80 failed in the first tap, N = 64 needed 199.9 of the 200 time units. With the
    calibrated input it settles; it stays here because it is the marginal case of the settle
    budget. A failure must be the clear one-line settling error with nothing finished left."""
    case = Case(H=1.846, mu=1e-5, N=96, gamma=5.0, taps=1, unit_mass=True)
    try:
        params, table = tap(case, tmp_path)
    except EngineError as exc:
        message = str(exc)
        assert "\n" not in message
        assert "not settled after 200.0 time units (max disk KE" in message, message
        assert not any((tmp_path / n).exists() for n in segment.outputs())
        raise
    assert_physical(params, table)


# --- determinism at a hard tap ----------------------------------------------------------------


def test_hard_frictional_taps_rerun_byte_identically(tmp_path):
    """Gamma = 20 with friction (chaotic flights): the rerun's taps.parquet has the same bytes
    once the engine-time column is dropped."""
    case = Case(H=1.846, mu=0.5, gamma=20.0, taps=2)
    blobs = []
    for i in range(2):
        tap(case, tmp_path / f"run{i}")
        frame = pd.read_parquet(tmp_path / f"run{i}" / "taps.parquet").drop(columns=["cpu_seconds"])
        buf = io.BytesIO()
        frame.to_parquet(buf, index=False)
        blobs.append(buf.getvalue())
    assert blobs[0] == blobs[1]
