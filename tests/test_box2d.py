"""Physics of the box2d engine (the paper's hard-disk method, tapcolumn.box2d_engine).

Like the soft engines' tests (tests/test_engine_physics.py): frictionless settled columns on the
model's discrete volumes, the flight time, the effective restitution, same seed -> same table,
segmented = unsegmented chains, a bad input in one line. Box2D runs in this process and is
cheap: the whole file takes about half a minute. Units: sigma = 1, g = 1, disk mass 1.
"""

from __future__ import annotations

import copy
import io
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis import bowles_ashwin, geometry
from tapcolumn import box2d_engine as b2e
from tapcolumn import config as cfg
from tapcolumn import scene
from tapcolumn.cli import main
from tapcolumn.deck import DeckPhysics
from tapcolumn.errors import EngineError
from tapcolumn.segment import TAPS_FILE, run_segment

REPO = Path(__file__).resolve().parent.parent
CONFIG = cfg.load(REPO / "config.yaml")
H_WIDE = 1.846
TARGET_RESTITUTION = 0.058
# absolute, on e_eff = post / pre speed: Box2D applies e exactly, in float32 (measured < 1e-5)
RESTITUTION_TOLERANCE = 1e-4
GAP_TOLERANCE = geometry.GAP_TOLERANCE  # sigma, on every rigid gap of a settled column
VOLUME_TOLERANCE = 1e-6  # relative to H: V_rigid is the exact V_M up to float32 positions
# per-tap columns that measure the machine, not the physics
MACHINE_COLUMNS = ["cpu_seconds"]


def box2d_scene(h: float, n: int, mu: float, seed: int = 1) -> DeckPhysics:
    config = copy.deepcopy(CONFIG)
    config["material"]["total_mass"] = float(n)  # unit disk mass
    sc = cfg.derive_scene({"H": h, "mu": mu, "N": n}, config)
    return scene.deck_physics(sc, config, seed=seed)


def physics_rows(table: pd.DataFrame) -> pd.DataFrame:
    return table.drop(columns=MACHINE_COLUMNS).reset_index(drop=True)


@pytest.mark.engine
def test_frictionless_columns_settle_on_the_models_discrete_volumes(tmp_path: Path) -> None:
    """N = 24 at H = 1.846, taps at Gamma 2-10: every rigid gap zigzag or stacked within 1e-3,
    V_rigid the model's exact V_M for the number of stacked gaps, and every contact overlap
    within Box2D's penetration allowance b2_linearSlop (the only skin left after the walls')."""
    params = box2d_scene(H_WIDE, 24, 1e-5)
    table = run_segment(params, [5.0, 2.0, 10.0, 3.0], tmp_path, engine="box2d")
    z = geometry.zigzag_gap(H_WIDE)
    for row in table.itertuples():
        assert set(row.gap_code) <= {geometry.ZIGZAG, geometry.STACKED}, row.gap_code
        gaps = geometry.rigid_gaps(np.array(row.xs), np.array(row.heights), H_WIDE)
        off = np.minimum(np.abs(gaps - z), np.abs(gaps - 1.0))
        assert off.max() <= GAP_TOLERANCE, f"tap {row.tap}: rigid gap off by {off.max():.3g}"
        exact = bowles_ashwin.exact_volume(24, row.gap_code.count("s"), H_WIDE)
        assert abs(row.V_rigid - exact) <= VOLUME_TOLERANCE * H_WIDE, (row.V_rigid, exact)
        # measured: 0.005 after impacts faster than linearSlop / dt, (float32) 1e-6 above it
        slop = b2e.LINEAR_SLOP + 1e-5
        assert row.pair_overlap <= slop and row.wall_overlap <= slop, (
            row.pair_overlap,
            row.wall_overlap,
        )


@pytest.mark.engine
def test_flight_lasts_two_v0_over_g(tmp_path: Path) -> None:
    """One disk launched from the base at v0 in the lab frame under gravity is back on it after
    round(2 v0 / g / dt) steps, within one step (symplectic Euler); the kick tap's flight is that
    many steps and a tap's steps are its flight plus its settle chunks."""
    params = b2e.box2d_physics(box2d_scene(H_WIDE, 1, 1e-5))
    settings = b2e.Box2DSettings()
    for v0 in (1.3, 5.0, 20.0):
        state = b2e.ColumnState([H_WIDE / 2], [0.5], [0.0], [0.0], [v0], [0.0])
        column = b2e.Column(params, settings, state)
        column.gravity(True)
        steps, vy, last = 0, v0, math.inf
        while vy < last:  # gravity slows it every step until the base stops it
            last = vy
            column.run(1)
            steps += 1
            vy = column.bodies[0].linearVelocity[1]
        steps -= 1  # the step that found the base
        expected = round(2.0 * v0 / params.gravity / settings.dt)
        assert abs(steps - expected) <= 1, (v0, steps, expected)
    gammas = [0.5, 1.3, 2.0]
    table = run_segment(box2d_scene(H_WIDE, 1, 1e-5), gammas, tmp_path, engine="box2d")
    checks = np.rint(table.settle_time / (params.settle_check_steps * params.dt)).astype(int)
    flights = [round(2.0 * g / params.gravity / settings.dt) for g in gammas]
    assert (table.steps == np.array(flights) + checks * params.settle_check_steps).all()


def impact(speed: float) -> float:
    """e_eff of one disk moving down onto the base at `speed`, no gravity."""
    params = b2e.box2d_physics(box2d_scene(H_WIDE, 1, 1e-5))
    state = b2e.ColumnState([H_WIDE / 2], [0.55], [0.0], [0.0], [-speed], [0.0])
    column = b2e.Column(params, b2e.Box2DSettings(), state)
    column.run(math.ceil(0.1 / speed / 0.0031) + 20)  # well past the impact
    return column.bodies[0].linearVelocity[1] / speed


@pytest.mark.engine
@pytest.mark.parametrize("speed", [1.5, 5.0, 10.0, 40.0])
def test_restitution_above_box2d_velocity_threshold(speed: float) -> None:
    """Impacts faster than b2_velocityThreshold = 1 bounce with e = 0.058 (continuous
    collision included: at 10 and 40 the disk moves more than the TOI target per step)."""
    e = impact(speed)
    assert abs(e - TARGET_RESTITUTION) <= RESTITUTION_TOLERANCE, e


@pytest.mark.engine
@pytest.mark.parametrize("speed", [0.1, 0.5, 0.99])
def test_restitution_below_threshold_is_perfectly_inelastic(speed: float) -> None:
    """Box2D 2.3 gives no restitution to impacts slower than 1 (compiled in): the disk stops."""
    assert abs(impact(speed)) <= 1e-6


@pytest.mark.engine
def test_same_seed_same_table_and_segments_chain_exactly(tmp_path: Path) -> None:
    """Same seed -> byte-identical parquet (machine columns dropped); 2 + 2 taps through a
    restart give the rows of 4 taps in one run (every tap starts from a world built afresh)."""
    params = box2d_scene(1.28, 17, 0.5, seed=7)
    gammas = [3.0, 10.0, 3.0, 5.0]
    runs = []
    for name in ("a", "b"):
        run_segment(params, gammas, tmp_path / name, engine="box2d")
        buf = io.BytesIO()
        physics_rows(pd.read_parquet(tmp_path / name / TAPS_FILE)).to_parquet(buf, index=False)
        runs.append(buf.getvalue())
    assert runs[0] == runs[1]
    run_segment(params, gammas[:2], tmp_path / "s0", engine="box2d")
    run_segment(
        params,
        gammas[2:],
        tmp_path / "s1",
        restart_in=tmp_path / "s0" / "final.restart",
        first_tap=2,
        engine="box2d",
    )
    parts = [pd.read_parquet(tmp_path / s / TAPS_FILE) for s in ("s0", "s1")]
    whole = physics_rows(pd.read_parquet(tmp_path / "a" / TAPS_FILE))
    chained = physics_rows(pd.concat(parts))
    assert chained.drop(columns=["heights", "xs"]).equals(whole.drop(columns=["heights", "xs"]))
    for col in ("heights", "xs"):
        assert np.array_equal(np.stack(chained[col]), np.stack(whole[col]))


@pytest.mark.engine
def test_bad_input_gives_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A restart that is not Box2D's, and a sine-tap scene, each stop with one line naming it."""
    bogus = tmp_path / "bogus.restart"
    bogus.write_text("Version LIGGGHTS 3.8\n")
    argv = ["tap", "--H", "1.846", "--mu", "0.5", "--gamma", "3", "--taps", "1", "--engine"]
    code = main([*argv, "box2d", "--out", str(tmp_path / "o"), "--restart", str(bogus)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and str(bogus) in err[0], err
    sine = replace_tap(box2d_scene(H_WIDE, 2, 1e-5), "sine")
    with pytest.raises(EngineError, match="tap = 'sine' is not built in engine box2d") as exc:
        run_segment(sine, [1.0], tmp_path / "s", engine="box2d")
    assert "\n" not in str(exc.value)
    study = tmp_path / "box2d.yaml"
    study.write_text("engine: box2d\nscenes:\n  - {H: 1.846, mu: 0.5}\n")
    code = main(["render", "--config", str(study), "--out", str(tmp_path / "decks")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "has no deck to render" in err[0], err


def replace_tap(params: DeckPhysics, tap: str) -> DeckPhysics:
    from dataclasses import replace

    return replace(params, tap=tap)


@pytest.mark.engine
def test_box2d_sleeping_is_off_unless_chosen() -> None:
    """By default no body ever sleeps (the rest criterion decides); with sleeping chosen, a disk
    resting on the base falls asleep after Box2D's b2_timeToSleep = 0.5 (within 0.1)."""
    params = b2e.box2d_physics(box2d_scene(H_WIDE, 1, 1e-5))
    for sleeping in (False, True):
        state = b2e.ColumnState([H_WIDE / 2], [0.5], [0.0], [0.0], [0.0], [0.0])
        column = b2e.Column(params, b2e.Box2DSettings(sleeping=sleeping), state)
        column.gravity(True)
        steps = 0
        while column.bodies[0].awake and steps < 1000:
            column.run(1)
            steps += 1
        if sleeping:
            assert abs(steps * 0.0031 - 0.5) <= 0.1, steps
        else:
            assert steps == 1000 and column.bodies[0].awake


# --- the solver choices (config section box2d, Box2DSettings) ----------------------------------

# sha256 of the physics rows (row_digest) of two chains run by the engine before its solver
# choices became settings (commit f98b3b6: no change of units): the defaults must give them
UNSCALED_DIGESTS = {
    (1.28, 17, 0.5, 7): "b08e5e5536f4c9c00bd011f15436335123bb58bf9e4e064996b17f15cebe0046",
    (1.846, 24, 1e-5, 3): "46bc7c44c17336149a3910a4def2a5542e6a930246b60b7656bdc543d791a4ff",
}


def row_digest(table: pd.DataFrame) -> str:
    """sha256 of every physics value of the rows (floats by repr, arrays as lists)."""
    import hashlib
    import json

    def plain(v: object) -> object:
        if isinstance(v, list | np.ndarray):
            return np.asarray(v).tolist()
        return v.item() if hasattr(v, "item") else v

    rows = [{k: plain(v) for k, v in r.items()} for r in physics_rows(table).to_dict("records")]
    return hashlib.sha256(json.dumps(rows, sort_keys=True).encode()).hexdigest()


@pytest.mark.engine
@pytest.mark.parametrize("scene_key", list(UNSCALED_DIGESTS))
def test_default_settings_give_the_rows_of_the_unscaled_engine(
    tmp_path: Path, scene_key: tuple
) -> None:
    """The config's default box2d section (a = b = 1) and no section at all give rows equal to
    the last bit to those of the engine before the change of units (Gamma 3 and 10)."""
    h, n, mu, seed = scene_key
    params = box2d_scene(h, n, mu, seed=seed)
    for name, section in (("none", None), ("config", CONFIG["box2d"])):
        table = run_segment(
            params, [3.0, 10.0], tmp_path / name, engine="box2d", engine_settings=section
        )
        assert row_digest(table) == UNSCALED_DIGESTS[scene_key], name


def impact_with(speed: float, settings: b2e.Box2DSettings) -> float:
    """e_eff of one disk moving down onto the base at `speed` (scene units), no gravity."""
    params = b2e.box2d_physics(box2d_scene(H_WIDE, 1, 1e-5), settings)
    state = b2e.ColumnState([H_WIDE / 2], [0.55], [0.0], [0.0], [-speed], [0.0])
    column = b2e.Column(params, settings, state)
    column.run(math.ceil(0.1 / speed / settings.dt) + 20)  # well past the impact
    return column.state().vy[0] / speed


@pytest.mark.engine
def test_restitution_threshold_is_the_settings_by_a_change_of_units() -> None:
    """At impact speed 0.5 the default threshold (1.0) makes the impact perfectly inelastic;
    restitution_threshold 0.1 gives it e = 0.058 (within 5 %), still 0 below 0.1 (at 0.05)."""
    assert abs(impact_with(0.5, b2e.Box2DSettings())) <= 1e-6
    low = b2e.Box2DSettings(restitution_threshold=0.1)
    assert abs(impact_with(0.5, low) - TARGET_RESTITUTION) <= 0.05 * TARGET_RESTITUTION
    assert abs(impact_with(0.05, low)) <= 1e-6


@pytest.mark.engine
@pytest.mark.parametrize("slop", [0.002, 0.01])
def test_linear_slop_bounds_the_settled_overlaps(tmp_path: Path, slop: float) -> None:
    """Settled contacts overlap by at most linear_slop (float32: + 1e-5), and the fast landings
    reach it (the largest overlap >= 0.9 slop): 2.5 and 0.5 x Box2D's compiled 0.005. The
    frictionless columns stay on the model's zigzag and stacked gaps."""
    params = box2d_scene(H_WIDE, 24, 1e-5)
    table = run_segment(
        params, [5.0, 10.0], tmp_path, engine="box2d", engine_settings={"linear_slop": slop}
    )
    largest = np.maximum(table.pair_overlap, table.wall_overlap).max()
    assert 0.9 * slop <= largest <= slop + 1e-5, (slop, largest)
    assert table.on_model.all() and all(set(c) <= {"z", "s"} for c in table.gap_code)


@pytest.mark.engine
def test_body_order_keeps_disk_ids_and_segments_chain_exactly(tmp_path: Path) -> None:
    """Reversed and shuffled creation orders keep the rows' disk ids (heights ascending, on the
    model's gaps), and a non-default order (with the units changed too) still gives the same
    rows split into two segments through a restart as in one run."""
    params = box2d_scene(1.28, 17, 1e-5, seed=5)
    section = {"body_order": "shuffled-3", "linear_slop": 0.002, "restitution_threshold": 0.1}
    whole = run_segment(params, [3.0, 5.0], tmp_path / "a", engine="box2d", engine_settings=section)
    run_segment(params, [3.0], tmp_path / "s0", engine="box2d", engine_settings=section)
    second = run_segment(
        params,
        [5.0],
        tmp_path / "s1",
        restart_in=tmp_path / "s0" / "final.restart",
        first_tap=1,
        engine="box2d",
        engine_settings=section,
    )
    assert row_digest(whole.iloc[1:]) == row_digest(second)
    rev = run_segment(
        params, [3.0], tmp_path / "r", engine="box2d", engine_settings={"body_order": "reversed"}
    )
    for table in (whole, rev):
        assert table.order_ok.all() and table.on_model.all()


def test_box2d_section_is_validated_and_in_the_scene_share() -> None:
    """A bad box2d key is one line naming it; the scene share (what the workflow's segments
    depend on) carries the section when box2d is the engine, and only then."""
    raw = {"engine": "box2d", "scenes": [{"H": 1.846, "mu": 0.5}]}
    with pytest.raises(cfg.ConfigError, match=r"box2d\.body_order") as exc:
        cfg.validate(copy.deepcopy(raw | {"box2d": {"body_order": "sideways"}}))
    assert "\n" not in str(exc.value)
    with pytest.raises(cfg.ConfigError, match=r"box2d\.linear_slop"):
        cfg.validate(copy.deepcopy(raw | {"box2d": {"linear_slop": 0.0}}))
    name = "H1.846_N24_mu0.5"
    default = cfg.scene_share(cfg.snapshot(raw), name)
    assert default["box2d"] == CONFIG["box2d"]
    changed = cfg.scene_share(cfg.snapshot(raw | {"box2d": {"velocity_iterations": 100}}), name)
    assert cfg.dump(changed) != cfg.dump(default)
    soft = {**raw, "engine": "liggghts", "box2d": {"velocity_iterations": 100}}
    assert "box2d" not in cfg.scene_share(cfg.snapshot(soft), name)
    assert b2e.box2d_settings(CONFIG["box2d"]) == b2e.Box2DSettings()
    with pytest.raises(EngineError, match="box2d.body_order"):
        b2e.box2d_settings({"body_order": "shuffled-x"})


@pytest.mark.engine
def test_a_stalled_settle_rebuilds_its_world_once_and_comes_to_rest(tmp_path: Path) -> None:
    """config/reproduction.yaml's Box2D ramp at H = 1.78, mu = 0.5, instance 5: after its first
    tap (Gamma = 20) a pair wedged across the channel rolls up and down the walls through the
    whole settle budget, driven by the contact impulses warm starting carries over
    (benchmarks/box2d_wedged_pair.py). At the budget the settle rebuilds its world from the
    disks' state; the pair falls onto the column and the tap ends at rest in the second budget,
    with no disk more than a diameter above the one below it (no floating pair)."""
    from tapcolumn.chain import segment

    physics = segment(REPO / "config" / "reproduction.yaml", "H1.78_N22_mu0.5", "ramp", 5, 0)
    box = b2e.box2d_physics(physics.physics)
    (row,) = run_segment(physics.physics, [20.0], tmp_path, engine="box2d").itertuples()
    assert physics.physics.settle_budget < row.settle_time < 2 * physics.physics.settle_budget
    assert row.ke_max < box.settle_ke_abs
    heights = np.sort(np.asarray(row.heights))
    assert np.diff(heights).max() <= 1.0 + GAP_TOLERANCE
    assert row.order_ok
