"""The studies as workflow targets (tapcolumn.studies, workflow/rules/studies.smk).

Engine-free: the study config expands to the cells it says, the sweep asks for exactly the
pours a plan still needs, the cache reads back bit for bit and refuses other physics, the pooled
statistics equal the per-tap ones, and the ported summaries reproduce the stored tables of the
old benchmark scripts. End to end (marker `workflow`): the smoke study (config/studies_smoke.yaml,
2 settings x 1 cell x 2 pours, N = 12) runs under Snakemake, resumes without rerunning a pour,
and a pour rerun from its seed gives the same packing.
"""

from __future__ import annotations

import copy
import csv
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from analysis import bowles_ashwin, pour_stats
from analysis import studies as summaries
from analysis.rigid_limit import stiffness_sweep
from tapcolumn import config as cfg
from tapcolumn import contact, tables
from tapcolumn.studies import cache, run, spec, summarise, sweep
from tapcolumn.studies.spec import StudyError
from tapcolumn.studies.summarise import OUTPUTS

REPO = Path(__file__).resolve().parent.parent
DATA = REPO / "data" / "studies"
SMOKE = REPO / "config" / "studies_smoke.yaml"
BIN = Path(sys.executable).parent


def raw_study(**overrides) -> dict:
    study = {
        "taps": 3,
        "transient": 1,
        "settings": {"soft": {"youngs_modulus": 1e7}, "stiff": {"youngs_modulus": 4e8}},
        "cells": [{"H": [1.846, 1.28], "mu": 0.5, "gamma": [3.0, 10.0]}],
        "pours": {"first_seed": 11, "count": 3},
    }
    return {"studies": {"s": study | overrides}}


def one_cell(**overrides) -> spec.CellSpec:
    return spec.validate(raw_study(**overrides))["s"].cells[0]


# --- the study config ------------------------------------------------------------------------


def test_default_studies_expand_to_their_cells():
    studies = spec.load()
    counts = {name: len(s.cells) for name, s in studies.items()}
    # settings x cells, less the cells a setting is restricted from (paired_pours: two settings
    # at H = 1.846 only)
    assert counts == {
        "accuracy_cost": 9 * 8,
        "paired_pours": 4 * 8 + 2 * 4,
        "cross_engine": 2 * 12,
        "cross_engine_walls": 2,
        "jitter_exploration": 3 * 2,
        "cost_vs_n": 8,
        "engine_speed": 4 * 6,  # the three presets and the paper's Box2D
        # the paper's Box2D in every cell, 9 Box2D and 1 LIGGGHTS ablation at 1.846
        "hard_vs_soft": 8 + 10 * 4,
        "own_time_step": 8,  # paired_pours' accurate setting with dt from the cell's Gamma
        "fig5_pours": 2 * 6,  # LIGGGHTS accurate and Box2D, both mu x Gamma = 1.9, 5.1, 14.4
        "reproduction_spreads": 2 * 8,  # both engines at H = 1.48, 1.78 x both mu x Gamma = 3, 10
    }
    hard = studies["hard_vs_soft"]
    plans = {(c.setting, c.cell[:6]): c.pours.count for c in hard.cells}
    assert plans["box2d", "H1.846"] == 100 and plans["box2d", "H1.28_"] == 40
    # 40 pours per ablation; 20 at 400 iterations, 10 where a pour may never come to rest
    assert {n for (s, _), n in plans.items() if s != "box2d"} == {10, 20, 40}
    assert plans["dt0.00031", "H1.846"] == 10 and plans["iter400", "H1.846"] == 20
    assert hard.cell("box2d", "H1.846_mu0.5_G3").pours.first_seed == 1001
    accurate = studies["paired_pours"].cell("E4e+08_dt0.05", "H1.28_mu1e-05_G10")
    assert accurate.preset["youngs_modulus"] == 4e8 and accurate.preset["dt_fraction"] == 0.05
    assert accurate.pours.adaptive and accurate.pours.target_sem == 0.002
    # the recheck: the same setting and seeds, as many pours as paired_pours ran per cell
    own = {c.cell: c for c in studies["own_time_step"].cells}
    stored = pd.read_csv(DATA / "paired_pours_runs.csv")
    ran = stored[stored.setting == "E4e+08_dt0.05"].groupby("cell").seed.agg(["size", "min"])
    assert {c: o.pours.count for c, o in own.items()} == ran["size"].to_dict()
    assert (ran["min"] == 1001).all() and {o.pours.first_seed for o in own.values()} == {1001}
    for name, o in own.items():
        soft = studies["paired_pours"].cell("E4e+08_dt0.05", name)
        assert o.gamma_own and o.gamma_max == o.knobs["gamma"]
        assert (o.preset, o.knobs, o.taps, o.transient) == (
            soft.preset,
            soft.knobs,
            soft.taps,
            soft.transient,
        )


def test_engine_speed_box2d_setting_leaves_the_presets_cells_as_they_were():
    """The paper's Box2D added to engine_speed runs the presets' cells (same pours) and leaves
    each preset cell's spec and fingerprint what it is without it, so cached pours still count."""
    raw = cfg.read_yaml(spec.DEFAULT_PATH)
    study = spec.validate(copy.deepcopy(raw))["engine_speed"]
    del raw["studies"]["engine_speed"]["settings"]["box2d"]
    before = {(c.setting, c.cell): c for c in spec.validate(raw)["engine_speed"].cells}
    now = {(c.setting, c.cell): c for c in study.cells}
    assert {s for s, _ in now} - {s for s, _ in before} == {"box2d"}
    for key, cell in before.items():
        assert now[key] == cell and now[key].fingerprint() == cell.fingerprint(), key
    paper = [c for c in study.cells if c.setting == "box2d"]
    assert {c.cell for c in paper} == {c for _, c in before}
    pours = {c.pours for c in before.values()}
    assert {c.knobs["engine"] for c in paper} == {"box2d"} and {c.pours for c in paper} == pours


@pytest.mark.parametrize("name", ["paired_pours", "hard_vs_soft", "cross_engine"])
def test_stored_runs_carry_the_fingerprints_of_todays_cells(name):
    """A new study key (box2d, gamma_max own, ...) leaves the cells that do not use it with the
    fingerprint their stored pours were cached under, so no finished pour is refused or rerun."""
    stored = pd.read_csv(DATA / f"{name}_runs.csv")
    study = spec.load()[name]
    for (setting, cell), prints in stored.groupby(["setting", "cell"]).fingerprint:
        assert study.cell(setting, cell).fingerprint() in set(prints), (setting, cell)


def test_grid_is_the_product_and_names_are_stable():
    study = spec.validate(raw_study())["s"]
    assert [c.cell for c in study.cells[:4]] == [
        "H1.846_mu0.5_G3",
        "H1.846_mu0.5_G10",
        "H1.28_mu0.5_G3",
        "H1.28_mu0.5_G10",
    ]
    assert [c.setting for c in study.cells] == ["soft"] * 4 + ["stiff"] * 4


def test_fingerprint_follows_the_physics_not_the_plan():
    base = one_cell()
    more_pours = one_cell(pours={"first_seed": 11, "count": 30})
    stiffer = one_cell(settings={"soft": {"youngs_modulus": 2e7}})
    assert base.fingerprint() == more_pours.fingerprint()
    assert base.fingerprint() != stiffer.fingerprint()
    assert base.fingerprint() != one_cell(taps=4).fingerprint()


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"taps": 0}, "studies.s.taps = 0"),
        ({"transient": 3}, "transient = 3 must be < taps = 3"),
        ({"cells": [{"H": 1.9, "mu": 0.5, "gamma": 3.0}]}, "H = 1.9"),
        ({"cells": [{"H": 1.5, "nu": 0.5, "gamma": 3.0}]}, "unknown knob 'nu'"),
        ({"pours": {"count": 3, "target_sem": 0.01, "max": 9}}, "either count"),
        ({"pours": {"target_sem": 0.01}}, "needs max"),
        ({"settings": {"a": {"H": 1.5}}}, "knob 'H' is also a cell knob"),
        ({"settings": {"a": {"preset": "turbo"}}}, "preset = 'turbo' is not a preset"),
        ({"settings": {"a": {"youngs": 1e7}}}, "studies.s.settings.a"),
        ({"gamma_max": "mine"}, "studies.s.gamma_max = 'mine'"),
        ({"gamma_max": 0.0}, "studies.s.gamma_max = 0.0"),
        ({"settings": {"a": {"gamma_max": "cell"}}}, "studies.s.settings.a.gamma_max = 'cell'"),
    ],
)
def test_bad_study_is_one_line_naming_the_field(overrides, message):
    with pytest.raises(StudyError) as err:
        spec.validate(raw_study(**overrides))
    text = str(err.value)
    assert message in text and "\n" not in text


def test_only_restricts_a_setting_to_its_cells():
    settings = {
        "soft": {"youngs_modulus": 1e7},
        "wide": {"youngs_modulus": 1e8, "only": {"H": [1.846]}},
    }
    study = spec.validate(raw_study(settings=settings))["s"]
    wide = [c.cell for c in study.cells if c.setting == "wide"]
    assert wide == ["H1.846_mu0.5_G3", "H1.846_mu0.5_G10"]


# --- which pours a cell needs ----------------------------------------------------------------


def rows_for(values: dict[int, float], failed: tuple[int, ...] = ()) -> pd.DataFrame:
    return pd.DataFrame(
        [
            {
                "seed": s,
                "phi_rigid_mean": math.nan if s in failed else v,
                "failure": "not settled" if s in failed else "",
            }
            for s, v in values.items()
        ]
    )


def test_fixed_plan_asks_for_the_missing_seeds_in_order():
    c = one_cell()  # seeds 11, 12, 13
    assert sweep.walk(c, rows_for({})).pending == [11, 12, 13]
    partial = sweep.walk(c, rows_for({12: 0.7}))
    assert partial.pending == [11, 13] and list(partial.selected.seed) == [12]
    done = sweep.walk(c, rows_for({11: 0.7, 12: 0.7, 13: 0.7, 14: 0.7}))
    assert done.complete and list(done.selected.seed) == [11, 12, 13]  # 14: not in the plan


def test_failed_pours_are_replaced_or_stop_the_cell():
    replace = one_cell(failures={"allowed": 2, "replace": True})
    walk = sweep.walk(replace, rows_for({11: 0.7, 12: 0.7, 13: 0.7}, failed=(12,)))
    assert walk.pending == [14]  # the failed pour is replaced by the next seed
    strict = one_cell()
    with pytest.raises(StudyError, match="1 failed pours .*seed 12: not settled"):
        sweep.walk(strict, rows_for({11: 0.7, 12: 0.7}, failed=(12,)))


def adaptive(target: float, allowed: int = 0, **plan) -> spec.CellSpec:
    pours = {"first_seed": 1, "target_sem": target, "min": 4, "max": 12, "round": 4} | plan
    return one_cell(pours=pours, failures={"allowed": allowed})


def test_adaptive_plan_adds_rounds_until_the_standard_error_is_reached():
    rng = np.random.default_rng(0)
    spread = {s: 0.7 + 0.03 * rng.standard_normal() for s in range(1, 13)}
    first4 = {s: v for s, v in spread.items() if s <= 4}
    se4 = pour_stats.sem(list(first4.values()))
    assert sweep.walk(adaptive(se4 * 1.01), rows_for(first4)).complete
    assert sweep.walk(adaptive(se4 * 0.99), rows_for(first4)).pending == [5, 6, 7, 8]
    # a round cut short by a kill is finished, not restarted
    killed = {s: v for s, v in spread.items() if s <= 6}
    assert sweep.walk(adaptive(1e-9), rows_for(killed)).pending == [7, 8]
    # never beyond max, failed pours included
    capped = sweep.walk(adaptive(1e-9, allowed=1), rows_for(spread, failed=(3,)))
    assert capped.complete and len(capped.selected) == 12


def test_adaptive_plan_checks_min_before_the_target():
    walk = sweep.walk(adaptive(1.0, min=8), rows_for({s: 0.7 for s in range(1, 5)}))
    assert walk.pending == [5, 6, 7, 8]  # s.e. 0 < target, but only 4 of the 8 pours


# --- the cache -------------------------------------------------------------------------------


def test_cache_rows_read_back_bit_for_bit(tmp_path):
    c = one_cell()
    path = tmp_path / "cache.csv"
    rows = []
    for seed in (11, 12):
        row = {
            "study": "s",
            "setting": c.setting,
            "cell": c.cell,
            "seed": seed,
            "fingerprint": c.fingerprint(),
            "phi_rigid_mean": 0.1 + 0.2 + seed * 1e-17 * 3,  # not a short decimal
            "packings": "13.535 13.577",
            "failure": "scene X, taps 0-2: not settled, 7 checks" if seed == 12 else "",
            "phi_autocorr1": math.nan,
        }
        cache.append_row(path, row)
        rows.append(row)
    back = cache.read_rows(path, c)
    assert back.phi_rigid_mean.tolist() == [r["phi_rigid_mean"] for r in rows]
    assert back.failure.tolist() == [r["failure"] for r in rows]
    assert back.packings.iloc[0] == "13.535 13.577" and back.phi_autocorr1.isna().all()


def test_a_cache_of_the_columns_before_tap_volumes_resumes_and_is_upgraded(tmp_path):
    """A cache written before V_rigid_taps existed is read (that column empty), and the next
    appended row first rewrites it under today's header with every old cell unchanged."""
    c = one_cell()
    path = tmp_path / "cache.csv"
    older = [col for col in cache.COLUMNS if col not in cache.ADDED]
    key = {"study": "s", "setting": c.setting, "cell": c.cell, "fingerprint": c.fingerprint()}
    old = key | {"seed": 11, "phi_rigid_mean": 0.1 + 0.2, "kept": 1, "failure": "a, b"}
    with open(path, "w", newline="") as fh:
        csv.writer(fh, lineterminator="\n").writerows([older, [old.get(k, "") for k in older]])
    before = path.read_text().splitlines()[1]
    rows = cache.read_rows(path, c)
    assert list(rows.columns) == cache.COLUMNS and rows.V_rigid_taps.tolist() == [""]
    assert rows.phi_rigid_mean.tolist() == [0.1 + 0.2] and rows.failure.tolist() == ["a, b"]
    cache.append_row(path, key | {"seed": 12, "kept": 2, "V_rigid_taps": "13.5 13.25"})
    lines = path.read_text().splitlines()
    assert lines[0] == ",".join(cache.COLUMNS)
    # the old row: the same cells, one empty cell more where the column was added
    at = cache.COLUMNS.index("V_rigid_taps")
    cells = next(csv.reader([lines[1]]))
    assert cells[:at] + cells[at + 1 :] == next(csv.reader([before])) and cells[at] == ""
    back = cache.read_rows(path, c)
    assert back.seed.tolist() == [11, 12] and back.V_rigid_taps.tolist() == ["", "13.5 13.25"]
    assert back.phi_rigid_mean.iloc[0] == 0.1 + 0.2
    # a header of no version is still refused
    (tmp_path / "other.csv").write_text("study,seed\n")
    with pytest.raises(StudyError, match="cache columns differ"):
        cache.read_rows(tmp_path / "other.csv", c)


def test_a_line_cut_by_a_kill_is_dropped_before_appending(tmp_path):
    c = one_cell()
    path = tmp_path / "cache.csv"
    key = {"study": "s", "setting": c.setting, "cell": c.cell, "fingerprint": c.fingerprint()}
    cache.append_row(path, key | {"seed": 11, "phi_rigid_mean": 0.7})
    with open(path, "a") as fh:
        fh.write("s,soft,H1.846_mu0.5_G3,12,")  # the kill came mid-write
    assert cache.repair(path) > 0
    cache.append_row(path, key | {"seed": 12, "phi_rigid_mean": 0.71})
    assert cache.read_rows(path, c).seed.tolist() == [11, 12]


def test_cache_of_other_physics_is_refused(tmp_path):
    c = one_cell()
    path = tmp_path / "cache.csv"
    cache.append_row(
        path,
        {
            "study": "s",
            "setting": c.setting,
            "cell": c.cell,
            "seed": 11,
            "youngs_modulus": 1e7,
            "fingerprint": "0" * 16,
        },
    )
    with pytest.raises(StudyError, match="made with other knobs"):
        cache.read_rows(path, c)


# --- statistics over pours -------------------------------------------------------------------


def fake_taps(rng: np.random.Generator, n: int) -> pd.DataFrame:
    phi_rigid = 0.70 + 0.02 * rng.standard_normal(n)
    v = 24 / phi_rigid * math.pi / 4
    return pd.DataFrame(
        {
            "phi": phi_rigid + 0.003,
            "phi_rigid": phi_rigid,
            "V": v - 0.05,
            "V_rigid": v,
            "pair_overlap": rng.uniform(0, 0.01, n),
            "wall_overlap": rng.uniform(0, 0.01, n),
            "gap_code": ["zszz"] * n,
            "cpu_seconds": rng.uniform(0.1, 0.2, n),
            "steps": rng.integers(5000, 9000, n),
            "settle_time": rng.uniform(5, 10, n),
            "sleeps": np.zeros(n, int),
        }
    )


def test_pooled_moments_of_pour_records_are_those_of_all_their_taps():
    rng = np.random.default_rng(4)
    tables = [fake_taps(rng, n) for n in (6, 9, 4, 7)]
    records = pd.DataFrame([pour_stats.pour_record(t, transient=2) for t in tables])
    kept = pd.concat([t.iloc[2:] for t in tables])
    assert pour_stats.pooled_mean(records, "phi") == pytest.approx(kept.phi.mean(), abs=1e-12)
    assert pour_stats.pooled_var(records, "V") == pytest.approx(kept.V.var(ddof=1), abs=1e-12)
    within = np.mean([t.iloc[2:].phi_rigid.var(ddof=0) for t in tables])
    share = within / kept.phi_rigid.var(ddof=0)
    assert pour_stats.within_share(records, "phi_rigid") == pytest.approx(share, abs=1e-12)
    assert records.kept.tolist() == [4, 7, 2, 5]


def test_jackknife_error_of_a_mean_of_equal_pours_is_the_standard_error():
    rng = np.random.default_rng(5)
    records = pd.DataFrame([pour_stats.pour_record(fake_taps(rng, 5), 0) for _ in range(8)])
    se = pour_stats.jackknife_se(records, lambda t: pour_stats.pooled_mean(t, "phi"))
    assert se == pytest.approx(pour_stats.sem(records.phi_mean), abs=1e-12)


def test_many_pour_summary_reproduces_the_stored_study():
    """The summary of the old paired_pours.py, ported to the runs table, gives the stored tables
    from the stored runs: the same bootstrap draws, the same fit, to 1e-12 relative (the fit's
    last digits move with the CPU's floating-point paths: 3 ulp on an AMD EPYC)."""
    runs = cache.read_runs(DATA / "paired_pours_runs.csv")
    summary = summaries.pour_summary(runs, spec.load()["paired_pours"].base_preset)
    stored = pd.read_csv(DATA / "paired_pours.csv")
    pd.testing.assert_frame_equal(summary[list(stored.columns)], stored, rtol=1e-12)
    front = pd.read_csv(DATA / "paired_pours_settings.csv")
    pd.testing.assert_frame_equal(summaries.settings_table(summary), front, rtol=1e-12)


def test_stiffness_sweep_is_the_settings_at_the_base_knobs():
    meta = pd.DataFrame(
        {
            "youngs_modulus": [1e7, 4e8, 4e8, 4e8],
            "dt_fraction": [0.05, 0.05, 0.1, 0.05],
            "settle_ke": [1e-8, 1e-8, 1e-8, 1e-6],
            "settle_budget": [math.nan] * 4,  # not recorded: not compared
        },
        index=["soft", "stiff", "coarse_dt", "loose_settle"],
    )
    base = {"youngs_modulus": 1e7, "dt_fraction": 0.05, "settle_ke": 1e-8, "settle_budget": 200.0}
    assert stiffness_sweep(meta, base) == ["soft", "stiff"]


def test_accuracy_settings_reproduce_the_stored_summary():
    table = pd.read_csv(DATA / "accuracy_cost.csv")
    stored = pd.read_csv(DATA / "accuracy_cost_summary.csv")
    pd.testing.assert_frame_equal(summaries.accuracy_settings(table), stored, rtol=1e-12)


def test_engine_comparison_is_the_difference_in_standard_errors():
    rows = pd.DataFrame(
        [
            {
                "engine": e,
                "H": 1.28,
                "mu": 0.5,
                "N": 12,
                "gamma": 10.0,
                "phi_mean": m,
                "phi_se": s,
                "V_var": 1e-3,
                "V_var_se": 2e-4,
                "pours": 40,
                "stalls": 0,
                "cpu_per_tap": 0.2,
            }
            for e, m, s in (("liggghts", 0.6317, 0.0003), ("lammps", 0.6349, 0.0004))
        ]
    )
    out = summaries.engine_comparison(rows).iloc[0]
    assert out.dphi == pytest.approx(0.0032, abs=1e-12)
    assert out.dphi_z == pytest.approx(0.0032 / 0.0005, rel=1e-9)


# --- engine speed against the paper's Box2D (engine_speed), on synthetic pours ---------------

# CPU seconds per measured tap of each pour: (setting, mu, gamma) -> [(kept taps, cpu per tap)]
SPEED_POURS = {
    ("fast", 0.5, 1.0): [(4, 0.14)],
    ("fast", 0.5, 5.0): [(4, 0.40), (2, 0.46)],
    ("fast", 1e-5, 1.0): [(4, 0.47)],
    ("accurate", 0.5, 1.0): [(4, 0.33)],
    ("accurate", 0.5, 5.0): [(4, 1.18)],
    ("accurate", 1e-5, 1.0): [(4, 0.62)],
    ("box2d", 0.5, 1.0): [(4, 0.028), (4, 0.032)],
    ("box2d", 0.5, 5.0): [(4, 0.12)],
    # box2d at (1e-5, 1): one failed pour only (speed_runs)
}


def speed_runs() -> pd.DataFrame:
    """engine_speed's runs table for SPEED_POURS, and a failed box2d pour at (1e-5, 1)."""
    rows = []
    for (setting, mu, gamma), pours in SPEED_POURS.items():
        for kept, cpu in pours:
            rows.append(
                {
                    "setting": setting,
                    "engine": "box2d" if setting == "box2d" else "liggghts",
                    "mu": mu,
                    "gamma": gamma,
                    "N": 24,
                    "disk_mass": 1.0,
                    "dt": 0.0031 if setting == "box2d" else 1.37e-4,
                    "failure": "",
                    "kept": kept,
                    "steps_per_tap_kept": 1000.0 * gamma,
                    "cpu_per_tap_kept": cpu,
                    "cpu_kept_min": 0.9 * cpu,
                    "cpu_kept_max": 1.1 * cpu,
                    "settle_time_kept": 2.0,
                    "phi_mean": 0.7,
                    "phi_m2": 0.0,
                    # runs of the in-process engine made before the runner timed it recorded 0
                    "engine_cpu_seconds": 0.0 if setting == "box2d" else 1.2 * kept * cpu,
                    "wall_seconds": 1.5 * kept * cpu,
                    "host": "h",
                    "load_start": 0.1,
                }
            )
    failed = rows[-1] | {"mu": 1e-5, "gamma": 1.0, "failure": "not settled", "cpu_per_tap_kept": 9}
    return pd.DataFrame([*rows, failed])


def test_speed_ratio_is_each_presets_cpu_over_box2ds_at_the_same_mu_and_gamma(
    tmp_path, monkeypatch
):
    """ratio_to_box2d: a row's CPU per measured tap (pours weighted by their kept taps) over the
    box2d row's at the same (mu, Gamma), never another cell's; 1 for box2d itself, NaN where
    box2d has no successful pour (a failed pour counts nowhere); the markdown carries it."""
    table = summaries.speed_table(speed_runs()).set_index(["preset", "mu", "gamma"])
    box2d_1, box2d_5 = (0.028 + 0.032) / 2, 0.12
    fast_5 = (4 * 0.40 + 2 * 0.46) / 6
    expected = {
        ("fast", 0.5, 1.0): 0.14 / box2d_1,
        ("fast", 0.5, 5.0): fast_5 / box2d_5,
        ("accurate", 0.5, 1.0): 0.33 / box2d_1,
        ("accurate", 0.5, 5.0): 1.18 / box2d_5,
        ("box2d", 0.5, 1.0): 1.0,
        ("box2d", 0.5, 5.0): 1.0,
    }
    for key, ratio in expected.items():
        assert table.loc[key, "ratio_to_box2d"] == pytest.approx(ratio, rel=1e-12), key
    assert ("box2d", 1e-5, 1.0) not in table.index
    assert table.loc[("fast", 1e-5, 1.0)].isna().ratio_to_box2d
    assert table.loc[("accurate", 1e-5, 1.0)].isna().ratio_to_box2d
    # no engine CPU recorded (box2d runs before the runner timed it): unknown, not 0
    assert np.isnan(table.loc[("box2d", 0.5, 1.0), "cpu_over_wall"])
    assert table.loc[("fast", 0.5, 5.0), "cpu_over_wall"] == pytest.approx(0.8, rel=1e-12)
    # the markdown: the column, its value per row, "-" where there is no box2d row
    from tapcolumn.studies import run as study_run
    from tapcolumn.studies import summarise

    # the version line only (it would start the engines); no engine result is faked
    monkeypatch.setattr(study_run, "engine_version", lambda engine: f"{engine} x.y")
    record = {"cells": [{"knobs": {"H": 1.846}, "taps": 5, "transient": 1, "gamma_max": 20.0}]}
    summarise.engine_speed(speed_runs(), record, tmp_path)
    lines = (tmp_path / "engine_speed.md").read_text().splitlines()
    cells = [[c.strip() for c in line.split("|")[1:-1]] for line in lines if line[:2] == "| "]
    col = cells[0].index("ratio to box2d")
    md = {tuple(c[:3]): c[col] for c in cells[1:]}
    assert md["fast", "0.5", "5"] == f"{fast_5 / box2d_5:.3g}" == "3.5"
    assert md["box2d", "0.5", "1"] == "1"
    assert md["fast", "1e-05", "1"] == md["accurate", "1e-05", "1"] == "-"
    stored = pd.read_csv(tmp_path / "engine_speed.csv")
    assert stored.ratio_to_box2d.notna().sum() == len(expected)


def test_stored_engine_speed_table_is_its_stored_runs_summary():
    """data/studies/engine_speed.csv (the issue 17 bench) is speed_table of the stored runs,
    every preset with a ratio to the Box2D row measured in the same run."""
    table = summaries.speed_table(cache.read_runs(DATA / "engine_speed_runs.csv"))
    stored = pd.read_csv(DATA / "engine_speed.csv")
    pd.testing.assert_frame_equal(table, stored, rtol=1e-12)
    assert table.ratio_to_box2d.notna().all()
    assert (table[table.preset == "box2d"].ratio_to_box2d == 1).all()


def test_stored_fig5_pours_tables_are_their_stored_runs_summary(tmp_path):
    """data/studies/fig5_pours*.csv (issue 19's Fig. 5 piece) are the summary of the stored runs
    to 1e-12 relative, every cell with the pours it was run with (Box2D 200, LIGGGHTS `accurate`
    at least 80) and a lam_chi fit at every frictionless cell."""
    runs = cache.read_runs(DATA / "fig5_pours_runs.csv")
    record = spec.study_record(spec.load()["fig5_pours"])
    summarise.fig5_pours(runs, record, tmp_path)
    for name in ("fig5_pours.csv", "fig5_pours_histograms.csv"):
        stored = pd.read_csv(DATA / name)
        fresh = pd.read_csv(tmp_path / name)
        pd.testing.assert_frame_equal(fresh, stored, rtol=1e-12)
    table = pd.read_csv(DATA / "fig5_pours.csv")
    box2d = table[table.setting == "box2d"]
    assert len(box2d) == 6 and (box2d.pours == 200).all()
    soft = table[table.setting == "accurate"]
    assert len(soft) == 6 and (soft.pours >= 80).all()
    assert table[table.mu < 1e-3].lam_chi.notna().all()


# --- hard disks against soft contacts (hard_vs_soft), on synthetic pours ---------------------

SOFT_SWEEP = {
    "E1e+07_dt0.05": 1e7,
    "E1e+08_dt0.05": 1e8,
    "E4e+08_dt0.05": 4e8,
    "E1.6e+09_dt0.05": 1.6e9,
}
FAST = {"youngs_modulus": 1e7, "dt_fraction": 0.05, "settle_ke": 1e-8}


def synthetic_pours(setting: str, seeds, phi, gaps, v_rigid, **knobs) -> pd.DataFrame:
    """One kept tap per pour (the hard_vs_soft protocol): M2 = 0, the pour mean its tap."""
    n = len(seeds)
    return pd.DataFrame(
        {
            "study": "s",
            "setting": setting,
            "cell": "H1.846_mu0.5_G3",
            "H": 1.846,
            "mu": 0.5,
            "N": 24,
            "gamma": 3.0,
            "seed": list(seeds),
            "failure": "",
            "kept": 1,
            "phi_mean": np.asarray(phi) + 0.004,
            "phi_m2": 0.0,
            "phi_rigid_mean": phi,
            "phi_rigid_m2": 0.0,
            "V_mean": np.asarray(v_rigid) - 0.1,
            "V_m2": 0.0,
            "V_rigid_mean": v_rigid,
            "V_rigid_m2": 0.0,
            "gap_code_last": gaps,
            "cpu_per_tap": [0.25] * n,
            "cpu_per_tap_kept": [0.25] * n,
            "settle_time_kept": [5.0] * n,
            "wall_seconds": 1.0,
            **{k: [v] * n for k, v in (FAST | knobs).items()},
        }
    )


def test_hard_vs_soft_differences_are_paired_over_the_same_pours():
    """Box2D against LIGGGHTS accurate over the seeds both ran (soft seeds Box2D did not run
    are left out): the paired mean difference and its s.e., stacked gaps counted as 's' in the
    gap code, sigma_V^2 the variance over pours, and phi_inf the exact rigid limit of a sweep
    linear in E^(-2/5); each ablation against the paper's setting on the same pours."""
    rng = np.random.default_rng(3)
    seeds = [1001, 1002, 1003, 1004]
    hard_phi = np.array([0.60, 0.62, 0.61, 0.63])
    gaps = ["zszz", "zzzz", "sszz", "zsxz"]  # 1, 0, 2, 1 stacked
    v = np.array([30.0, 30.2, 29.9, 30.1])
    hard = pd.concat(
        [
            synthetic_pours("box2d", seeds, hard_phi, gaps, v, engine="box2d"),
            synthetic_pours(
                "iter100", seeds[:3], hard_phi[:3] + [0.01, 0.0, 0.02], gaps[:3], v[:3]
            ),
        ],
        ignore_index=True,
    )
    soft_seeds = [*seeds, 1005, 1006]  # the soft study ran more pours
    noise = rng.normal(0, 0.01, len(soft_seeds))
    soft = pd.concat(
        [
            synthetic_pours(
                name,
                soft_seeds,
                0.65 + noise + 0.5 * e**-0.4,
                ["zzzz"] * len(soft_seeds),
                30.0 + noise,
                youngs_modulus=e,
            )
            for name, e in SOFT_SWEEP.items()
        ],
        ignore_index=True,
    )
    table = summaries.hard_vs_soft(hard, soft, FAST, n_boot=50).set_index("setting")
    paper = table.loc["box2d"]
    accurate = 0.65 + noise[:4] + 0.5 * 4e8**-0.4
    diff = hard_phi - accurate
    assert paper.pours == 4 and paper.soft_pours == 4
    assert paper.phi_rigid_mean == pytest.approx(hard_phi.mean(), abs=1e-12)
    assert paper.phi_rigid_se == pytest.approx(hard_phi.std(ddof=1) / 2, rel=1e-9)
    assert paper.phi_mean - paper.phi_rigid_mean == pytest.approx(0.004, abs=1e-12)
    assert paper.dphi_soft == pytest.approx(diff.mean(), abs=1e-12)
    assert paper.dphi_soft_se == pytest.approx(diff.std(ddof=1) / 2, rel=1e-9)
    assert paper.dphi_soft_z == pytest.approx(paper.dphi_soft / paper.dphi_soft_se, rel=1e-12)
    assert paper.stacked_mean == pytest.approx(1.0, abs=1e-12)
    assert paper.dstacked_soft == pytest.approx(1.0, abs=1e-12)
    assert paper.V_var == pytest.approx(v.var(ddof=1), rel=1e-9)
    assert paper.soft_V_var == pytest.approx(noise[:4].var(ddof=1), rel=1e-9)
    # the sweep is exactly linear in E^(-2/5): its limit is the pours' mean without the term
    assert paper.phi_inf == pytest.approx(0.65 + noise[:4].mean(), abs=1e-9)
    assert paper.dphi_inf == pytest.approx(hard_phi.mean() - paper.phi_inf, abs=1e-12)
    assert paper.dphi_inf_se >= paper.phi_rigid_se
    ablations = summaries.hard_ablations(hard).set_index("setting")
    iter100 = ablations.loc["iter100"]
    assert iter100.paired_pours == 3
    assert iter100.dphi == pytest.approx(0.01, abs=1e-12)
    assert iter100.dphi_se == pytest.approx(np.std([0.01, 0.0, 0.02], ddof=1) / 3**0.5, rel=1e-9)
    assert iter100.dstacked == pytest.approx(0.0, abs=1e-12)
    # a soft-engine ablation is paired with the soft study's accurate runs, not with Box2D
    comoving = synthetic_pours(
        "liggghts_comoving", seeds[:3], accurate[:3] - 0.02, gaps[:3], v[:3], engine="liggghts"
    )
    both = pd.concat([hard, comoving], ignore_index=True)
    soft_side = summaries.hard_ablations(both, soft).set_index("setting").loc["liggghts_comoving"]
    assert soft_side.reference == f"{summaries.SOFT_ACCURATE} (soft)"
    assert soft_side.paired_pours == 3 and soft_side.dphi == pytest.approx(-0.02, abs=1e-12)
    assert summaries.hard_ablations(both, soft).set_index("setting").loc["iter100"].dphi == (
        pytest.approx(0.01, abs=1e-12)
    )
    # no soft table: the hard numbers stand, the soft columns are empty
    alone = summaries.hard_vs_soft(hard, None, FAST).set_index("setting").loc["box2d"]
    assert alone.phi_rigid_mean == paper.phi_rigid_mean and np.isnan(alone.dphi_soft)


def test_box2d_knob_is_merged_fingerprinted_and_engine_bound():
    """A setting's box2d keys go over the base config's section (the rest its defaults) and
    into the fingerprint of box2d cells; the deck engines' cells have none (fingerprints as
    before); a box2d knob with another engine is one line naming it; a grid's pours override
    the study's and a setting's override the grid's."""
    base = cfg.load(REPO / "config.yaml")["box2d"]
    study = raw_study(
        settings={
            "paper": {"engine": "box2d"},
            "iter": {"engine": "box2d", "box2d": {"velocity_iterations": 100}},
            "soft": {"youngs_modulus": 1e7, "pours": {"count": 2}},
        },
        cells=[
            {"H": 1.846, "mu": 0.5, "gamma": 3.0, "pours": {"count": 5}},
            {"H": 1.28, "mu": 0.5, "gamma": 3.0},
        ],
    )
    cells = {(c.setting, c.cell): c for c in spec.validate(study)["s"].cells}
    paper, it = cells["paper", "H1.846_mu0.5_G3"], cells["iter", "H1.846_mu0.5_G3"]
    assert paper.box2d == base and it.box2d == base | {"velocity_iterations": 100}
    assert paper.fingerprint() != it.fingerprint()
    assert cells["soft", "H1.846_mu0.5_G3"].box2d == {}
    assert paper.pours.count == 5 and cells["paper", "H1.28_mu0.5_G3"].pours.count == 3
    assert cells["soft", "H1.846_mu0.5_G3"].pours.count == 2
    bad = raw_study(settings={"x": {"engine": "liggghts", "box2d": {"dt": 0.001}}})
    with pytest.raises(StudyError, match="knob 'box2d' needs engine box2d") as exc:
        spec.validate(bad)
    assert "\n" not in str(exc.value)
    bad = raw_study(settings={"x": {"engine": "box2d", "box2d": {"iterations": 3}}})
    with pytest.raises(StudyError, match="box2d"):
        spec.validate(bad)


def test_own_gamma_max_takes_dt_from_the_cells_gamma_and_keeps_other_cells_keys():
    """`gamma_max: own` (a setting's or the study's) gives each cell the dt of its own Gamma
    (jittered: the pour's largest tap), larger than Gamma_max = 20's at Gamma = 3 by
    (42 / 8)^(1/5); its fingerprint differs from the fixed gamma_max's, and a cell without it
    has the spec text and fingerprint it had before the key existed (no gamma_own in either)."""
    settings = {"soft": {"youngs_modulus": 1e7}, "own": {"youngs_modulus": 1e7, "gamma_max": "own"}}
    cells = {(c.setting, c.cell): c for c in spec.validate(raw_study(settings=settings))["s"].cells}
    fixed, own = cells["soft", "H1.846_mu0.5_G3"], cells["own", "H1.846_mu0.5_G3"]
    assert (fixed.gamma_max, fixed.gamma_own) == (20.0, False)
    assert (own.gamma_max, own.gamma_own) == (3.0, True)
    assert cells["own", "H1.846_mu0.5_G10"].gamma_max == 10.0
    assert "gamma_own" not in fixed.to_dict() and own.to_dict()["gamma_own"] is True
    assert spec.CellSpec.from_dict(own.to_dict()) == own
    assert spec.CellSpec.from_dict(fixed.to_dict()) == fixed
    assert fixed.fingerprint() == one_cell().fingerprint() != own.fingerprint()
    # the same physics as a fixed gamma_max of the cell's Gamma, told apart by the flag
    three = spec.validate(raw_study(gamma_max=3.0))["s"].cells[0]
    assert own.fingerprint() != three.fingerprint()
    dt_own, dt_fixed = run.deck_parameters(own, 11).dt, run.deck_parameters(fixed, 11).dt
    assert dt_own == run.deck_parameters(three, 11).dt
    assert dt_own / dt_fixed == pytest.approx((42.0 / 8.0) ** 0.2, rel=1e-5)
    # the study's own gamma_max, with jitter: dt for the pour's largest tap
    jitter = raw_study(gamma_max="own", defaults={"gamma_jitter": 0.3})
    cell = spec.validate(jitter)["s"].cells[0]
    top = max(run.tap_intensities(cell, 11))
    assert top != 3.0 and cell.gamma_max == 3.0
    params = run.deck_parameters(cell, 11)
    assert params.impact_speed == contact.largest_impact_speed(top, params.gravity)


# --- the runner seam, without an engine ------------------------------------------------------


def test_seam_builds_the_cross_engine_deck_of_the_papers_scene():
    """The paper's N = 24 at H = 1.846 (equal total mass 24: unit disks), the standard preset,
    dt = 0.05 of the Hertz collision time at the hardest impact of Gamma_max = 10."""
    cell = spec.load()["cross_engine"].cell("lammps", "H1.846_mu0.5_G5")
    params = run.deck_parameters(cell, seed=1)
    assert params.N == 24 and params.mass == pytest.approx(1.0, rel=1e-12)
    assert params.preset == "study" and params.youngs == 1.0e8
    speed = contact.largest_impact_speed(10.0, params.gravity)
    t_c = contact.shortest_collision_time(params.mass, params.youngs, params.poisson, speed)
    assert params.dt == pytest.approx(0.05 * t_c, rel=1e-5)
    assert run.tap_intensities(cell, 1) == [5.0] * 3


def test_jittered_taps_are_reproducible_per_pour():
    cell = spec.load()["jitter_exploration"].cell("eps0.3", "mu0.5")
    a, b = run.tap_intensities(cell, 3), run.tap_intensities(cell, 4)
    assert a == run.tap_intensities(cell, 3) and a != b
    assert np.std(a) / 5.0 == pytest.approx(0.3, rel=0.5)  # 20 draws of 5 (1 + 0.3 xi)


def test_wall_friction_knob_reaches_the_deck_or_is_refused():
    cell = spec.load()["cross_engine_walls"].cells[0]
    scene_keys = cfg.load_schema()["$defs"]["scene"]["properties"]
    if "wall_mu" in scene_keys:  # the decks' knob (the lead's change) is in
        assert run.deck_parameters(cell, seed=1).wall_mu == 0.0
    else:
        with pytest.raises(StudyError, match="wall_mu") as err:
            run.deck_parameters(cell, seed=1)
        assert "\n" not in str(err.value)


# --- end to end under Snakemake ---------------------------------------------------------------

STUDY = "results/studies/paired_pours"


def snakemake(
    workdir: Path, *args: str, config: Path = SMOKE, target: str = "paired_pours"
) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env["PATH"] = os.pathsep.join([str(BIN), env.get("PATH", "")])
    proc = subprocess.run(
        [
            str(BIN / "snakemake"),
            target,
            "--snakefile",
            str(REPO / "Snakefile"),
            "--directory",
            str(workdir),
            "--cores",
            "2",
            "--configfile",
            str(REPO / "config.yaml"),
            str(config),
            *args,
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=900,
    )
    if proc.returncode != 0:
        raise AssertionError(f"snakemake failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return proc


@pytest.fixture(scope="module")
def smoke_study(tmp_path_factory) -> Path:
    workdir = tmp_path_factory.mktemp("studies")
    snakemake(workdir)
    return workdir


def stop_before(workdir: Path, cell_output: Path) -> None:
    """The state of a study stopped while a cell's job ran: that cell's output and everything
    downstream of it missing (its cache is whatever the job wrote)."""
    cell_output.unlink()
    (workdir / STUDY / "runs.csv").unlink()
    for path in (workdir / STUDY).glob("paired_pours*"):
        path.unlink()


def cache_files(workdir: Path) -> list[Path]:
    return sorted((workdir / STUDY / "cache").glob("*/*.csv"))


@pytest.mark.workflow
@pytest.mark.engine
def test_smoke_study_caches_every_pour_once(smoke_study):
    files = cache_files(smoke_study)
    assert [f.parent.name for f in files] == ["E1e+07_dt0.05", "E3e+07_dt0.05"]
    for f in files:
        rows = cache.read_table(f)
        # the adaptive plan stopped after its first round: s.e. of 2 pours << target 1
        assert rows.seed.tolist() == [1001, 1002]
        assert (rows.failure == "").all() and (rows.kept == 2).all()
        assert rows.phi_rigid_mean.between(0.55, 0.80).all()
        # soft contacts overlap: the measured column is shorter, its phi larger
        assert (rows.overlap_bias > 0).all() and (rows.max_settled_overlap < 0.05).all()
    runs = cache.read_table(smoke_study / STUDY / "runs.csv")
    assert len(runs) == 4 and set(runs.N) == {12}


@pytest.mark.workflow
@pytest.mark.engine
def test_summary_standard_error_is_that_of_the_cached_pours(smoke_study):
    summary = pd.read_csv(smoke_study / STUDY / "paired_pours.csv").set_index("setting")
    for f in cache_files(smoke_study):
        values = cache.read_table(f).phi_rigid_mean
        row = summary.loc[f.parent.name]
        assert row.pours == 2 and row.paired_pours == 2
        assert abs(row.phi_rigid_mean - values.mean()) <= 1e-12
        assert abs(row.phi_rigid_sem - values.std(ddof=1) / math.sqrt(2)) <= 1e-12
    assert (smoke_study / STUDY / "paired_pours.png").stat().st_size > 0


@pytest.mark.workflow
@pytest.mark.engine
def test_resume_reruns_nothing_and_a_rerun_pour_is_the_same_packing(smoke_study):
    files = cache_files(smoke_study)
    before = {f: f.read_bytes() for f in files}
    cell_out = sorted((smoke_study / STUDY / "cells").glob("*/*.parquet"))
    # a finished study: nothing to do at all
    proc = snakemake(smoke_study, "-n")
    assert "Nothing to be done" in proc.stdout + proc.stderr
    # a cell job rerun with its cache complete runs no engine
    stop_before(smoke_study, cell_out[0])
    snakemake(smoke_study)
    assert {f: f.read_bytes() for f in files} == before
    log = (smoke_study / STUDY / "logs" / files[0].parent.name / files[0].name).with_suffix(".log")
    assert "complete, 2 pours (0 run now)" in log.read_text()
    # a job killed after its first pour, mid-write of the second row: only seed 1002 reruns,
    # and from the same seed the engine makes the same packing
    original = cache.read_table(files[1])
    lines = before[files[1]].decode().splitlines(keepends=True)
    files[1].write_text("".join(lines[:2]) + lines[2][:40])
    stop_before(smoke_study, cell_out[1])
    snakemake(smoke_study)
    rerun = cache.read_table(files[1])
    assert rerun.seed.tolist() == [1001, 1002]
    for col in ("phi_rigid_mean", "phi_mean", "V_rigid_mean", "gap_code_last", "packings"):
        assert rerun[col].tolist() == original[col].tolist(), col
    assert rerun.wall_seconds.iloc[0] == original.wall_seconds.iloc[0]  # seed 1001 kept
    assert rerun.wall_seconds.iloc[1] != original.wall_seconds.iloc[1]  # seed 1002 ran again
    second_log = smoke_study / STUDY / "logs" / files[1].parent.name / files[1].name
    assert "1 pours to run (1 cached)" in second_log.with_suffix(".log").read_text()


@pytest.mark.workflow
@pytest.mark.engine
def test_a_cache_started_from_the_stored_runs_reruns_no_stored_pour(smoke_study):
    """A fresh clone has the stored runs table, not the cache: `seed-cache` (cache.seed) starts
    each cell's cache from it, and the study then runs no engine for a pour the table holds."""
    files = cache_files(smoke_study)
    runs = smoke_study / "stored_runs.csv"
    runs.write_bytes((smoke_study / STUDY / "runs.csv").read_bytes())
    before = [cache.read_table(f) for f in files]
    (smoke_study / STUDY / "runs.csv").unlink()  # a fresh clone: no cache, no cell outputs
    for path in (smoke_study / STUDY).glob("paired_pours*"):
        path.unlink()
    for f in files:
        f.unlink()
        (smoke_study / STUDY / "cells" / f.parent.name / f"{f.stem}.parquet").unlink()
        cell_spec = spec.read_cell(smoke_study / STUDY / "specs" / f.parent.name / f"{f.stem}.json")
        assert cache.seed(f, cell_spec, cache.read_stored_runs(runs)) == (2, 0)
        # a cache it has is kept
        assert cache.seed(f, cell_spec, cache.read_stored_runs(runs)) == (0, 0)
    snakemake(smoke_study)
    for f, old in zip(files, before, strict=True):
        log = (smoke_study / STUDY / "logs" / f.parent.name / f.name).with_suffix(".log")
        assert "complete, 2 pours (0 run now)" in log.read_text()
        pd.testing.assert_frame_equal(cache.read_table(f), old, check_dtype=False)


def test_a_seeded_cache_keeps_only_the_cells_own_physics_and_reads_back_exactly(tmp_path):
    """Fig. 5's stored LIGGGHTS pours as a fresh clone's cache: every value of the cell's rows
    as stored, a stored row of other physics left out (the cache would refuse it)."""
    stored = pd.read_csv(REPO / "data" / "studies" / "fig5_pours_runs.csv", dtype=str)
    c = spec.load(REPO / "config" / "studies.yaml")["fig5_pours"].cell(
        "accurate", "H1.846_mu1e-05_G5.1"
    )
    mine = (stored.setting == c.setting) & (stored.cell == c.cell)
    assert mine.sum() >= 80
    stored.loc[mine[mine].index[0], "fingerprint"] = "0123456789abcdef"
    runs = tmp_path / "runs.csv"
    stored.to_csv(runs, index=False)
    path = tmp_path / "cache" / "cell.csv"
    assert cache.seed(path, c, cache.read_stored_runs(runs)) == (mine.sum() - 1, 1)
    back = cache.read_rows(path, c)
    expect = pd.read_csv(runs)
    expect = expect[(expect.setting == c.setting) & (expect.cell == c.cell)].iloc[1:]
    for col in ("seed", "phi_rigid_mean", "V_rigid_m2", "engine_cpu_seconds"):
        assert back[col].tolist() == expect[col].tolist(), col
    assert back.V_rigid_taps.tolist() == expect.V_rigid_taps.tolist()
    with pytest.raises(StudyError, match="nope.csv: not a readable runs table"):
        cache.read_stored_runs(tmp_path / "nope.csv")


def tiny_studies() -> dict:
    """Every study target at a size of seconds (N = 6-12, 1-2 pours, 2-5 taps, Gamma <= 3)."""
    small = {"gamma_max": 5.0, "defaults": {"N": 8, "disk_mass": 1.0}}
    engines = {"liggghts": {"engine": "liggghts"}, "lammps": {"engine": "lammps"}}
    crossed = small | {"taps": 4, "transient": 1, "settings": engines}
    crossed |= {"pours": {"first_seed": 1, "seed_step": 1000, "count": 2}}
    crossed |= {"failures": {"allowed": 2, "replace": True}}
    walls = copy.deepcopy(crossed)
    if "wall_mu" in cfg.load_schema()["$defs"]["scene"]["properties"]:
        walls["defaults"]["wall_mu"] = 0.0  # the decks' knob is in: the real ablation
    smoke = cfg.read_yaml(SMOKE)["studies"]
    return {
        "paired_pours": smoke["paired_pours"],
        "accuracy_cost": small
        | {
            "taps": 3,
            "transient": 1,
            "settings": {
                "E1e+07_dt0.05_ke1e-08": {"youngs_modulus": 1e7},
                "E3e+07_dt0.05_ke1e-08": {"youngs_modulus": 3e7},
                "E1e+07_dt0.1_ke1e-08": {"youngs_modulus": 1e7, "dt_fraction": 0.1},
            },
            "cells": [{"H": 1.846, "mu": 0.5, "gamma": 3.0}],
            "pours": {"first_seed": 101, "count": 2},
        },
        "cross_engine": crossed | {"cells": [{"H": 1.846, "mu": 1e-5, "gamma": 3.0}]},
        "cross_engine_walls": walls | {"cells": [{"H": 1.28, "mu": 0.5, "gamma": 3.0}]},
        "jitter_exploration": {
            "gamma_max": 5.0,
            "taps": 5,
            "transient": 1,
            "defaults": {"H": 1.846, "gamma": 3.0, "N": 8, "disk_mass": 1.0},
            "settings": {"eps0": {"gamma_jitter": 0.0}, "eps0.3": {"gamma_jitter": 0.3}},
            "cells": [{"mu": 0.5}],
            "pours": {"first_seed": 3, "count": 2},
        },
        "cost_vs_n": {
            "gamma_max": 5.0,
            "taps": 2,
            "defaults": {"H": 1.846, "gamma": 3.0, "disk_mass": 1.0},
            "settings": {"fast": {"preset": "fast"}},
            "cells": [{"mu": 0.5, "N": [6, 12]}],
            "pours": {"first_seed": 5, "count": 1},
        },
        "engine_speed": small
        | {
            "taps": 3,
            "transient": 1,
            "defaults": {"H": 1.846, "N": 8, "disk_mass": 1.0},
            "settings": {"fast": {"preset": "fast"}},
            "cells": [{"mu": 0.5, "gamma": [1.0, 3.0]}],
            "pours": {"first_seed": 1, "count": 1},
        },
        "hard_vs_soft": tiny_hard_vs_soft(),
        "own_time_step": small
        | {
            "taps": 3,
            "transient": 2,
            "settings": {"E4e+08_dt0.05_own": {"youngs_modulus": 4e8, "gamma_max": "own"}},
            "cells": [{"H": 1.846, "mu": 0.5, "gamma": 3.0}],
            "pours": {"first_seed": 1001, "count": 1},
        },
        "fig5_pours": tiny_fig5_pours(),
        "reproduction_spreads": tiny_fig5_pours() | {"taps": 2, "volume": "rigid"},
    }


def test_own_time_step_is_judged_against_the_soft_studys_rigid_limit_on_the_same_pours(tmp_path):
    """The own-dt setting is kept out of the stiffness sweep: the rigid limit is paired_pours'
    own, a setting shifted by 0.01 on every pour has an error 0.01 larger than accurate's and a
    paired difference from it of exactly 0.01; cells without a soft counterpart are left out."""
    soft = cache.read_table(DATA / "paired_pours_runs.csv")
    cell = "H1.28_mu0.5_G3"
    accurate = soft[(soft.setting == summaries.SOFT_ACCURATE) & (soft.cell == cell)]
    own = accurate.assign(
        setting=summarise.OWN_DT_SETTING, phi_rigid_mean=accurate.phi_rigid_mean + 0.01
    )
    other_column = own.assign(N=8)  # no soft cell of N = 8
    base = {"dt_fraction": 0.05, "settle_ke": 1e-8}
    summarise.own_time_step(pd.concat([own, other_column]), {"base_preset": base}, tmp_path, soft)
    table = pd.read_csv(tmp_path / "own_time_step.csv").set_index("setting")
    assert (table.N == 17).all() and len(table) == 2
    mine, ref = table.loc[summarise.OWN_DT_SETTING], table.loc[summaries.SOFT_ACCURATE]
    assert mine.phi_inf == pytest.approx(ref.phi_inf, abs=1e-12)
    assert mine.error_rigid - ref.error_rigid == pytest.approx(0.01, abs=1e-12)
    assert mine.vs_ceiling == pytest.approx(0.01, abs=1e-12) and mine.vs_ceiling_se < 1e-12
    assert mine.paired_pours == len(accurate)


def tiny_hard_vs_soft() -> dict:
    """The hard_vs_soft study at N = 8: the paper's Box2D and one ablation, 2 pours (seconds)."""
    return {
        "taps": 3,
        "transient": 2,
        "volume": "rigid",
        "defaults": {"engine": "box2d", "N": 8, "disk_mass": 1.0},
        "settings": {"box2d": {}, "reversed": {"box2d": {"body_order": "reversed"}}},
        "cells": [{"H": 1.846, "mu": 0.5, "gamma": 3.0, "pours": {"count": 2}}],
        "pours": {"first_seed": 1001, "count": 1},
    }


@pytest.mark.engine
def test_a_box2d_pour_records_the_dt_it_steps_at_and_its_cpu(tmp_path):
    """Box2D runs in the runner's process and steps at its own dt: the runs table records that
    dt (not the soft deck's) and the process's CPU time, so engine_speed's cpu/wall is not 0.
    N = 8, 3 taps: about a second."""
    cell = spec.validate({"studies": {"s": tiny_hard_vs_soft()}})["s"].cell(
        "box2d", "H1.846_mu0.5_G3"
    )
    result = run.run_pour(cell, 1001, tmp_path)
    assert result.failure == ""
    assert result.facts["dt"] == cell.box2d["dt"] == 0.0031
    assert result.facts["dt"] != run.deck_parameters(cell, 1001).dt
    # the taps' own CPU (taps.parquet) is part of the pour's (the pour and the rows besides)
    taps_cpu = float(result.taps.cpu_seconds.sum())
    assert 0 < taps_cpu <= result.facts["engine_cpu_seconds"]


def tiny_fig5_pours() -> dict:
    """The fig5_pours study at N = 8: its two settings, both mu at Gamma = 1.9, 2 pours of one
    transient and 2 kept taps (seconds)."""
    return {
        "gamma_max": 5.0,
        "taps": 3,
        "transient": 1,
        "volume": "rigid",
        "defaults": {"N": 8, "disk_mass": 1.0},
        "settings": {
            "accurate": {"engine": "liggghts", "preset": "accurate"},
            "box2d": {"engine": "box2d"},
        },
        "cells": [{"H": 1.846, "mu": [0.5, 1e-5], "gamma": 1.9}],
        "pours": {"first_seed": 1001, "count": 2},
    }


@pytest.mark.workflow
@pytest.mark.engine
@pytest.mark.lammps
@pytest.mark.slow
def test_every_study_target_runs_at_tiny_size(tmp_path):
    config = tmp_path / "studies_tiny.yaml"
    config.write_text(yaml.safe_dump({"studies": tiny_studies()}))
    snakemake(tmp_path, config=config, target="studies")
    out = tmp_path / "results" / "studies"
    for target, files in OUTPUTS.items():
        for name in files:
            assert (out / target / name).stat().st_size > 0, f"{target}/{name}"
    accuracy = pd.read_csv(out / "accuracy_cost" / "accuracy_cost_summary.csv").set_index("setting")
    soft, stiff = accuracy.loc["E1e+07_dt0.05_ke1e-08"], accuracy.loc["E3e+07_dt0.05_ke1e-08"]
    # stiffer contacts overlap less once settled, so the measured phi is less biased
    assert stiff.max_settled_overlap < soft.max_settled_overlap
    assert 0 < stiff.overlap_bias < soft.overlap_bias
    chains = pd.read_csv(out / "cross_engine" / "cross_engine_chains.csv")
    assert sorted(chains.engine) == ["lammps", "liggghts"] and (chains.n == 2 * 3).all()
    assert chains.phi_mean.between(0.6, 0.8).all()
    assert (
        "Ablation, H = 1.28, mu = 0.5, Gamma = 3"
        in (out / "cross_engine" / "cross_engine.md").read_text()
    )
    jitter = pd.read_csv(out / "jitter_exploration" / "jitter_exploration.csv")
    assert jitter.eps.tolist() == [0.0, 0.3]
    # a share of the variance: in [0, 1], or undefined (NaN) when no tap differs at all
    share = jitter.within_chain_share
    assert (share.between(0, 1) | (share.isna() & (jitter.phi_sem_pours == 0))).all(), jitter
    cost = pd.read_csv(out / "cost_vs_n" / "cost_vs_n.csv")
    assert cost.status.tolist() == ["ok", "ok"] and (cost.us_per_disk_step > 0).all()
    speed = pd.read_csv(out / "engine_speed" / "engine_speed.csv").set_index("gamma")
    # a harder tap flies longer (flight time 2 Gamma / g) and takes more steps
    assert speed.loc[3.0, "steps_per_tap"] > speed.loc[1.0, "steps_per_tap"]
    assert (speed.taps == 2).all()
    hard = pd.read_csv(out / "hard_vs_soft" / "hard_vs_soft.csv").set_index("setting")
    loose, dense = (8 * math.pi / 4 / bowles_ashwin.exact_volume(8, k, 1.846) for k in (7, 0))
    assert hard.loc["box2d"].pours == 2
    assert loose - 1e-9 <= hard.loc["box2d"].phi_rigid_mean <= dense + 1e-9
    steady = pd.read_csv(out / "fig5_pours" / "fig5_pours.csv")
    assert sorted(steady.setting) == ["accurate"] * 2 + ["box2d"] * 2 and (steady.taps == 4).all()


@pytest.mark.workflow
@pytest.mark.engine
def test_hard_vs_soft_target_reads_the_soft_runs_it_finds(tmp_path):
    """The hard_vs_soft target at tiny size runs Box2D only (no soft pour) and compares with
    the paired_pours runs table it finds in results/studies/ (the same cell, N and seeds),
    naming it in its markdown; its tables hold the paired differences, and store copies them."""
    config = tmp_path / "studies_tiny.yaml"
    config.write_text(yaml.safe_dump({"studies": {"hard_vs_soft": tiny_hard_vs_soft()}}))
    soft_dir = tmp_path / "results" / "studies" / "paired_pours"
    soft_dir.mkdir(parents=True)
    soft = pd.concat(
        [
            synthetic_pours(name, [1001, 1002], [0.70, 0.72], ["zzzzzzz"] * 2, [11.0, 11.1]).assign(
                N=8, youngs_modulus=e
            )
            for name, e in SOFT_SWEEP.items()
        ],
        ignore_index=True,
    )
    soft.reindex(columns=cache.COLUMNS).to_csv(soft_dir / "runs.csv", index=False)
    snakemake(tmp_path, config=config, target="hard_vs_soft")
    out = tmp_path / "results" / "studies" / "hard_vs_soft"
    assert not (soft_dir / "cells").exists()  # no soft run was triggered
    runs = cache.read_table(out / "runs.csv")
    assert sorted(runs.setting) == ["box2d", "box2d", "reversed", "reversed"]
    assert (runs.failure.fillna("") == "").all() and runs.N.eq(8).all()
    table = pd.read_csv(out / "hard_vs_soft.csv").set_index("setting")
    paper = table.loc["box2d"]
    assert paper.pours == 2 and paper.soft_pours == 2
    hard = runs[runs.setting == "box2d"].sort_values("seed").phi_rigid_mean.to_numpy()
    assert paper.dphi_soft == pytest.approx((hard - [0.70, 0.72]).mean(), abs=1e-12)
    # a settled column's gaps lie between the zigzag one and 1 (stacked): phi between the
    # model's all-stacked and all-zigzag columns of N = 8
    loose, dense = (8 * math.pi / 4 / bowles_ashwin.exact_volume(8, k, 1.846) for k in (7, 0))
    assert loose - 1e-9 <= paper.phi_rigid_mean <= dense + 1e-9 and paper.cpu_per_tap > 0
    assert "results/studies/paired_pours/runs.csv" in (out / "hard_vs_soft.md").read_text()
    ablations = pd.read_csv(out / "hard_vs_soft_ablations.csv")
    assert ablations.setting.tolist() == ["reversed"] and ablations.paired_pours.tolist() == [2]
    subprocess.run(
        [
            sys.executable,
            "-m",
            "tapcolumn.studies",
            "store",
            "hard_vs_soft",
            "--results",
            str(tmp_path / "results" / "studies"),
            "--data",
            str(tmp_path / "data"),
        ],
        check=True,
        cwd=REPO,
    )
    assert sorted(p.name for p in (tmp_path / "data").iterdir()) == [
        "hard_vs_soft.csv",
        "hard_vs_soft.md",
        "hard_vs_soft_ablations.csv",
        "hard_vs_soft_runs.csv",
    ]


@pytest.mark.slurm
@pytest.mark.workflow
@pytest.mark.engine
def test_smoke_study_runs_through_slurm_as_one_job_per_cell(slurm_cluster, smoke_study, tmp_path):
    """The smoke study under the project's SLURM profile: each (setting, cell) is one COMPLETED
    SLURM job, the summary a local job, and every pour the same packing as the local run."""
    from slurm_cluster import run_snakemake

    args = [
        "--profile",
        str(REPO / "workflow" / "profiles" / "slurm"),
        "--slurm-init-seconds-before-status-checks",
        "2",
        "--configfile",
        str(REPO / "config.yaml"),
        str(SMOKE),
        "--snakefile",
        str(REPO / "Snakefile"),
        "--directory",
        str(tmp_path),
        "paired_pours",
    ]
    res = run_snakemake(slurm_cluster, tmp_path, args, timeout=600)
    assert res.returncode == 0, res.stdout[-6000:] + slurm_cluster.log_tails()
    jobs = list(slurm_cluster.jobs(workdir=tmp_path))
    comments = sorted(j["Comment"] for j in jobs)
    assert comments == [
        f"rule_study_cell_wildcards_paired_pours_{s}_H1.846_mu0.5_G3"
        for s in ("E1e+07_dt0.05", "E3e+07_dt0.05")
    ], jobs
    assert {j["JobState"] for j in jobs} == {"COMPLETED"}, jobs
    for f in cache_files(tmp_path):
        local = cache.read_table(smoke_study / f.relative_to(tmp_path))
        remote = cache.read_table(f)
        for col in ("seed", "phi_rigid_mean", "V_rigid_mean", "gap_code_last"):
            assert remote[col].tolist() == local[col].tolist(), col


def test_engine_cells_take_the_rigid_volume_when_asked():
    """engine_cells' phi and sigma_V^2 come from phi_rigid / V_rigid with volume="rigid"."""
    pours = pd.DataFrame(
        {
            "setting": "liggghts",
            "study": "cross_engine",
            "cell": "c",
            "engine": "liggghts",
            "preset": "standard",
            "dt": 1e-4,
            "restitution_input": 0.06,
            "H": 1.28,
            "mu": 0.5,
            "N": 17,
            "gamma": 5.0,
            "seed": [1, 2, 3],
            "status": "ok",
            "kept": 2,
            "phi_mean": [0.60, 0.61, 0.62],
            "phi_m2": 0.0,
            "phi_rigid_mean": [0.63, 0.64, 0.65],
            "phi_rigid_m2": 0.0,
            "V_mean": [20.0, 20.0, 20.0],
            "V_m2": 0.0,
            "V_rigid_mean": [19.0, 19.0, 19.0],
            "V_rigid_m2": [0.5, 0.5, 0.5],
            "n_distinct": 1,
            "packings": "a",
            "cpu_per_tap_kept": 1.0,
            "wall_seconds": 1.0,
        }
    )
    try:
        rigid = summaries.engine_cells(pours, "rigid").iloc[0]
        measured = summaries.engine_cells(pours).iloc[0]
    except KeyError as exc:  # the synthetic pours lack a column the summary needs
        pytest.fail(f"synthetic pour table incomplete: {exc}")
    assert rigid.phi_mean == pytest.approx(0.64, abs=1e-12)
    assert measured.phi_mean == pytest.approx(0.61, abs=1e-12)
    # three pours x two taps, within-pour M2 0.5 each, equal means: var = 1.5 / 5
    assert rigid.V_var == pytest.approx(1.5 / 5, rel=1e-12)
    assert measured.V_var == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(ValueError, match="volume"):
        summaries.engine_cells(pours, "soft")


def test_legacy_runs_get_the_equal_height_n_and_the_volume_of_their_kept_tap():
    """Runs of the former paired_pours script (no N, no V columns) are filled in: N of the
    equal-height column, V_rigid = N pi / 4 / phi_rigid of the one kept tap, M2 = 0."""
    import math

    import pandas as pd

    from tapcolumn.studies.cache import from_legacy

    old = pd.DataFrame(
        [
            {
                "setting": "E4e+08_dt0.05",
                "H": 1.846,
                "mu": 1e-5,
                "gamma": 3.0,
                "seed": 1001,
                "failure": None,
                "phi_rigid": 0.7,
                "phi": 0.71,
                "gap_code": "zz",
                "cpu_per_tap": 0.9,
            }
        ]
    )
    row = from_legacy(old).iloc[0]
    assert row.N == 24 and row.engine == "liggghts"
    assert abs(row.V_rigid_mean - 24 * math.pi / 4 / 0.7) < 1e-12 and row.V_rigid_m2 == 0.0
    assert row.cpu_per_tap_kept == 0.9


def test_reproduction_instances_meet_the_measured_pour_spreads():
    """config/reproduction.yaml's instances at H = 1.48 and 1.78 are at least what the stored
    spreads over pours ask for (LIGGGHTS accurate, analysis.instance_sizing), and at least 2
    (sigma_V^2's error bars come from instances); the stored table is the stored runs'
    summary."""
    from analysis import instance_sizing

    runs = cache.read_runs(DATA / "reproduction_spreads_runs.csv")
    spreads = instance_sizing.pour_spreads(summaries.pour_cells(runs))
    stored = pd.read_csv(DATA / "reproduction_spreads.csv")
    pd.testing.assert_frame_equal(spreads.reset_index(drop=True), stored, rtol=1e-12)
    config = yaml.safe_load((cfg.REPO / "config" / "reproduction.yaml").read_text())
    cycles = config["protocol"]["cycles"]
    sizes = instance_sizing.scene_instances(
        spreads[spreads.setting == "accurate"], instance_sizing.TARGET_SE, 2 * cycles
    )
    assert len(sizes) == 4
    # a scene whose stored ramp has 10 instances is sized by that ramp's own spread instead
    # (tests/test_instance_sizing.py)
    stored_ramps = tables.read_table(DATA.parent / "reproduction" / "timings.parquet")
    measured = stored_ramps.groupby("scene").instance.nunique()
    for size in sizes.itertuples():
        (scene,) = [
            s for s in config["scenes"] if s["H"] == size.H and math.isclose(s["mu"], size.mu)
        ]
        name = cfg.scene_name(size.H, size.N, size.mu)
        if measured.get(name, 0) < 10:
            assert scene["instances"] >= max(2, size.instances), scene
