"""The compact stored copy of a run's tables (tapcolumn.stored): pieces merge scene by scene,
storing a piece again changes nothing, and only Fig. 1's taps keep their list columns."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pytest

from analysis.figures import fig1_columns
from analysis.selection import extreme_columns
from tapcolumn import layout, reproduction_doc, stored, tables
from tapcolumn.errors import TapcolumnError

TAPS_PER_CHAIN = 6


def _chain(
    scene: str, H: float, N: int, instance: int, seed: int, phi: float | None = None
) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    n = TAPS_PER_CHAIN
    return pd.DataFrame(
        {
            "protocol": "ramp",
            "scene": scene,
            "kind": "ramp",
            "instance": instance,
            "tap": np.arange(n),
            "H": H,
            "N": N,
            "mu": 0.5,
            "gamma": np.linspace(10, 2, n),
            "phi": rng.uniform(0.6, 0.8, n) if phi is None else np.full(n, phi),
            "n_stacked": rng.integers(0, 5, n),
            "gap_code": ["z" * (N - 1)] * n,
            "steps": rng.integers(5000, 9000, n),
            "cpu_seconds": rng.uniform(0.1, 0.2, n),
            "heights": [list(rng.uniform(0, 20, N)) for _ in range(n)],
            "xs": [list(rng.uniform(0, H, N)) for _ in range(n)],
        }
    )


def fake_run(
    root: Path,
    scenes: dict[str, tuple[float, int]],
    seed: int,
    engine: str = "liggghts",
    instances: tuple[int, ...] = (0, 1),
    share: str = "protocol: {seed: 1}",
    phi: float | None = None,
    averaged: int = 1,
) -> Path:
    """results/<run>'s four tables for the given chains of each scene, as the tables rule lays
    them out, its config snapshot (engine, preset) and each scene's share of the config."""
    root.mkdir(parents=True, exist_ok=True)
    layout.run_config(root).write_text(f"engine: {engine}\npreset: accurate\nseed: 1\n")
    for name in scenes:
        layout.scene_config(root, name).parent.mkdir(parents=True, exist_ok=True)
        layout.scene_config(root, name).write_text(f"scenes: [{{name: {name}}}]\n{share}\n")
    frames = [
        _chain(name, H, N, i, seed + 10 * k + i, phi)
        for k, (name, (H, N)) in enumerate(sorted(scenes.items()))
        for i in instances
    ]
    taps = pd.concat(frames, ignore_index=True)
    scalars = tables.DatasetWriter(layout.table(root, "taps"), "taps")
    listed = tables.DatasetWriter(layout.table(root, "taps_lists"), "taps")
    for chain in frames:
        arrow = pa.Table.from_pandas(chain, preserve_index=False)
        key = ("ramp", chain.scene.iloc[0], "ramp")
        scalars.write(key, arrow.drop_columns(["heights", "xs", "cpu_seconds"]))
        listed.write(key, arrow.select(tables.SORT_KEYS + ["heights", "xs"]))
    scalars.close()
    listed.close()
    steps = taps.groupby(["scene", "H", "N", "mu", "instance"], as_index=False).phi.mean()
    steps = steps.rename(columns={"phi": "phi_mean"}).assign(
        run="r", frictional=True, cycle=0, step=0, direction="down", gamma_nominal=5.0, n=averaged
    )
    tables.write_table_atomic(steps, layout.table(root, "steps"), "steps")
    timings = taps[tables.TIMING_COLUMNS]
    tables.write_table_atomic(timings, layout.table(root, "timings"), "timings")
    return root


def test_pieces_merge_scene_by_scene_and_restoring_a_piece_changes_nothing(tmp_path):
    wide = fake_run(tmp_path / "wide", {"H1.846_N24_mu0.5": (1.846, 24)}, seed=1)
    narrow = fake_run(tmp_path / "narrow", {"H1.28_N17_mu0.5": (1.28, 17)}, seed=2)
    dest = tmp_path / "data" / "reproduction"
    stored.store_tables(wide, dest)
    first = tables.data_digest(layout.table(dest, "taps"))
    done = stored.store_tables(narrow, dest)
    assert done.scenes == ["H1.28_N17_mu0.5", "H1.846_N24_mu0.5"]
    assert done.taps == 2 * 2 * TAPS_PER_CHAIN
    merged = tables.read_taps(layout.table(dest, "taps"))
    for run in (wide, narrow):
        own = tables.read_taps(layout.table(run, "taps"))
        scene = own.scene.iloc[0]
        pd.testing.assert_frame_equal(
            merged[merged.scene == scene].reset_index(drop=True), own, check_exact=True
        )
    steps = tables.read_table(layout.table(dest, "steps"))
    assert sorted(steps.scene.unique()) == done.scenes and len(steps) == 4
    cpu = sum(
        tables.read_table(layout.table(r, "timings")).cpu_seconds.sum() for r in (wide, narrow)
    )
    assert done.engine_hours == pytest.approx(cpu / 3600.0, rel=1e-12)
    # Fig. 1's taps only: the lowest and highest phi of each width, their lists as the run's
    lists = tables.read_taps(layout.table(dest, "taps_lists"))
    chosen = extreme_columns(merged)
    assert done.listed_taps == len(lists) == len(chosen) == 4
    keys = tables.SORT_KEYS
    assert lists[keys].values.tolist() == chosen.sort_values(keys)[keys].values.tolist()
    source = tables.read_taps(
        layout.table(narrow, "taps"), lists=layout.table(narrow, "taps_lists")
    )
    row = lists[lists.scene == "H1.28_N17_mu0.5"].iloc[0]
    match = source[(source.instance == row.instance) & (source.tap == row.tap)].iloc[0]
    assert list(row.heights) == list(match.heights)
    # the wide piece again: its rows replaced by the same rows, the narrow piece kept
    again = stored.store_tables(wide, dest)
    assert again == done
    assert tables.data_digest(layout.table(dest, "taps")) != first  # both widths now
    assert tables.read_taps(layout.table(dest, "taps")).equals(merged)


def test_replacing_a_scene_keeps_the_lists_fig1_then_draws_from_the_other(tmp_path):
    """Fig. 1 draws the loosest and densest tap of each width, among all its scenes. When a
    piece replaces the scene that held them (a changed share of the config) with one whose phi
    is in between, the width's extremes move to the other scene, which the piece did not run:
    the copy must already hold their lists (it keeps each scene's own extremes), and they are
    that run's lists."""
    both = {"H1.78_N22_mu0.5": (1.78, 22), "H1.78_N22_mu1e-05": (1.78, 22)}
    first = fake_run(tmp_path / "first", both, seed=5)
    dest = tmp_path / "data" / "reproduction"
    stored.store_tables(first, dest)
    before = extreme_columns(tables.read_taps(layout.table(dest, "taps")))
    held = before.scene.iloc[0]  # the scene of the width's loosest tap
    other = next(name for name in both if name != held)
    middle = fake_run(
        tmp_path / "middle", {held: both[held]}, seed=6, share="protocol: {seed: 2}", phi=0.7
    )
    stored.store_tables(middle, dest)
    merged = tables.read_taps(layout.table(dest, "taps"))
    chosen = extreme_columns(merged)
    assert set(chosen.scene) == {other}, chosen
    # read as Fig. 1 reads them from the copy; the run that made the other scene has every list
    drawn = tables.read_taps(
        layout.table(dest, "taps"),
        columns=[*fig1_columns.TAPS_COLUMNS, *tables.SORT_KEYS],
        reduce=fig1_columns.TAPS_REDUCE,
        lists=layout.table(dest, "taps_lists"),
    )
    made = tables.read_taps(layout.table(first, "taps"), lists=layout.table(first, "taps_lists"))
    assert drawn[tables.SORT_KEYS].equals(chosen[tables.SORT_KEYS])
    made = made.set_index(tables.SORT_KEYS)
    for row in drawn.itertuples():
        theirs = made.loc[tuple(getattr(row, k) for k in tables.SORT_KEYS)]
        assert list(row.heights) == list(theirs["heights"])
        assert list(row.xs) == list(theirs["xs"])


def test_a_copy_holding_only_fig1s_lists_takes_a_new_piece(tmp_path):
    """A copy stored before every scene's extremes were kept holds the lists of Fig. 1's taps
    only (one per width's extreme, not every scene's): a new piece still stores, keeping those
    lists and adding its own scene's."""
    both = {"H1.78_N22_mu0.5": (1.78, 22), "H1.78_N22_mu1e-05": (1.78, 22)}
    dest = tmp_path / "data" / "reproduction"
    stored.store_tables(fake_run(tmp_path / "first", both, seed=5), dest)
    lists = layout.table(dest, "taps_lists")
    figure = extreme_columns(tables.read_taps(layout.table(dest, "taps")))[tables.SORT_KEYS]
    old = tables.read_taps(lists).merge(figure, on=tables.SORT_KEYS)
    shutil.rmtree(lists)
    writer = tables.DatasetWriter(lists, "taps")
    for key, part in old.groupby(list(tables.PARTITION_KEYS), sort=True):
        writer.write(tuple(map(str, key)), pa.Table.from_pandas(part, preserve_index=False))
    writer.close()
    assert len(old) == 2  # of the four taps that are the two scenes' own extremes
    wide = fake_run(tmp_path / "wide", {"H1.846_N24_mu0.5": (1.846, 24)}, seed=7)
    done = stored.store_tables(wide, dest)
    after = tables.read_taps(lists)
    assert done.listed_taps == len(after) == 4
    assert after.merge(old, on=tables.SORT_KEYS).heights_x.map(list).tolist() == (
        old.heights.map(list).tolist()
    )
    assert set(after.scene) == {*old.scene, "H1.846_N24_mu0.5"}


def _copy_tables(dest: Path) -> dict[str, pd.DataFrame]:
    return {
        "taps": tables.read_taps(layout.table(dest, "taps")),
        "lists": tables.read_taps(layout.table(dest, "taps_lists")),
        "steps": tables.read_table(layout.table(dest, "steps")),
        "timings": tables.read_table(layout.table(dest, "timings")),
    }


def test_a_scene_stored_in_pieces_of_its_instances_is_the_scene_stored_whole(tmp_path):
    """A long scene runs in pieces of its instances (only_instances, a session each): storing
    them one after the other gives the copy that storing the whole scene gives, chain for
    chain; a piece of a scene whose share of the config changed replaces the whole scene."""
    scene = {"H1.78_N22_mu0.5": (1.78, 22)}
    other = fake_run(tmp_path / "other", {"H1.28_N17_mu0.5": (1.28, 17)}, seed=7)
    whole = fake_run(tmp_path / "whole", scene, seed=1, instances=(0, 1, 2, 3))
    first = fake_run(tmp_path / "first", scene, seed=1, instances=(0, 2))
    second = fake_run(tmp_path / "second", scene, seed=1, instances=(1, 3))
    at_once, in_pieces = tmp_path / "at_once", tmp_path / "in_pieces"
    for dest, pieces in ((at_once, [other, whole]), (in_pieces, [other, second, first, first])):
        for piece in pieces:
            done = stored.store_tables(piece, dest)
    assert done.taps == (2 + 4) * TAPS_PER_CHAIN
    expected, got = _copy_tables(at_once), _copy_tables(in_pieces)
    for name in expected:
        pd.testing.assert_frame_equal(got[name], expected[name], check_exact=True)
    # every partition file keeps one row group per chain, in instance order
    part = layout.table(in_pieces, "taps") / "ramp" / "H1.78_N22_mu0.5" / "ramp"
    groups = [g.instance.unique().tolist() for g in tables.iter_chains(part, ["instance"])]
    assert groups == [[0], [1], [2], [3]]
    # another share of the config: the scene's old chains go, the other scene stays
    changed = fake_run(
        tmp_path / "changed", scene, seed=5, instances=(1,), share="protocol: {seed: 2}"
    )
    stored.store_tables(changed, in_pieces)
    taps = tables.read_taps(layout.table(in_pieces, "taps"))
    assert taps[taps.scene == "H1.78_N22_mu0.5"].instance.unique().tolist() == [1]
    own = tables.read_taps(layout.table(changed, "taps"))
    pd.testing.assert_frame_equal(
        taps[taps.scene == "H1.78_N22_mu0.5"].reset_index(drop=True), own, check_exact=True
    )
    assert (taps.scene == "H1.28_N17_mu0.5").sum() == 2 * TAPS_PER_CHAIN
    steps = tables.read_table(layout.table(in_pieces, "steps"))
    assert sorted(steps[steps.scene == "H1.78_N22_mu0.5"].instance) == [1]


def test_a_run_without_tables_is_an_error_naming_it_and_leaves_the_copy(tmp_path):
    dest = tmp_path / "data"
    stored.store_tables(fake_run(tmp_path / "a", {"H1.846_N24_mu0.5": (1.846, 24)}, 1), dest)
    before = tables.data_digest(layout.table(dest, "taps"))
    with pytest.raises(TapcolumnError, match="empty/taps.parquet"):
        stored.store_tables(tmp_path / "empty", dest)
    with pytest.raises(TapcolumnError, match="final.restart: no such restart"):
        stored.store_tables(tmp_path / "a", dest, restarts=[("H1.846_N24_mu0.5", "ramp", 0, 3)])
    assert tables.data_digest(layout.table(dest, "taps")) == before
    assert not dest.with_name(f".{dest.name}.tmp").exists()


def test_a_scene_stored_without_its_share_is_refused_not_replaced(tmp_path):
    """A copy made before scene shares were kept holds a scene without one: a new piece of it
    could not be told same or different config, and replacing the scene would drop its
    chains, so the store stops naming the share to write; with the share written it merges."""
    dest = tmp_path / "data"
    scene = {"H1.28_N17_mu0.5": (1.28, 17)}
    stored.store_tables(fake_run(tmp_path / "a", scene, 1), dest)
    share = dest / stored.SCENE_SHARES / "H1.28_N17_mu0.5.yaml"
    text = share.read_text()
    share.unlink()
    before = tables.data_digest(layout.table(dest, "taps"))
    piece = fake_run(tmp_path / "b", scene, 2, instances=(2,))
    with pytest.raises(TapcolumnError, match=r"H1.28_N17_mu0.5.yaml: H1.28_N17_mu0.5 is stored "):
        stored.store_tables(piece, dest)
    assert tables.data_digest(layout.table(dest, "taps")) == before
    share.write_text(text)
    stored.store_tables(piece, dest)
    assert stored.contents(dest).instances.tolist() == [3]


def test_a_piece_averaging_other_taps_is_refused_and_leaves_the_copy(tmp_path):
    dest = tmp_path / "data"
    stored.store_tables(fake_run(tmp_path / "a", {"H1.846_N24_mu0.5": (1.846, 24)}, 1), dest)
    before = layout.table(dest, "steps").read_bytes()
    other = fake_run(tmp_path / "b", {"H1.28_N17_mu0.5": (1.28, 17)}, 2, averaged=2)
    with pytest.raises(TapcolumnError, match=r"b/steps.parquet: its steps average 2 taps, .*1"):
        stored.store_tables(other, dest)
    assert layout.table(dest, "steps").read_bytes() == before


def test_restep_rebuilds_the_stored_steps_from_the_stored_taps(tmp_path):
    """The committed reproduction's steps are its taps' (analysis.taps_averaged of
    config/reproduction.yaml): rebuilt with that averaging they are the same file; with another
    they average that many taps, and rebuilt back they are the committed file again."""
    from tapcolumn import config as tc_config

    averaged = tc_config.step_taps(tc_config.load(REPRODUCTION_CONFIG))
    copy = tmp_path / "reproduction"
    shutil.copytree(REPRODUCTION_DATA, copy)
    committed = layout.table(REPRODUCTION_DATA, "steps").read_bytes()
    stored.restep(copy, averaged)
    assert layout.table(copy, "steps").read_bytes() == committed
    stored.restep(copy, averaged + 1)
    assert tables.read_table(layout.table(copy, "steps"))["n"].max() == averaged + 1
    stored.restep(copy, averaged)
    assert layout.table(copy, "steps").read_bytes() == committed


def test_the_copy_records_its_engine_and_refuses_a_piece_of_another(tmp_path):
    dest = tmp_path / "data"
    stored.store_tables(fake_run(tmp_path / "a", {"H1.846_N24_mu0.5": (1.846, 24)}, 1), dest)
    assert stored.read_origin(dest) == {"engine": "liggghts", "preset": "accurate"}
    before = tables.data_digest(layout.table(dest, "taps"))
    other = fake_run(tmp_path / "b", {"H1.28_N17_mu0.5": (1.28, 17)}, 2, engine="box2d")
    with pytest.raises(TapcolumnError, match=r"origin.yaml: the stored tables are .*liggghts"):
        stored.store_tables(other, dest)
    assert tables.data_digest(layout.table(dest, "taps")) == before
    layout.run_config(tmp_path / "a").unlink()
    with pytest.raises(TapcolumnError, match="a/config.yaml: no config snapshot"):
        stored.store_tables(tmp_path / "a", dest)


def test_contents_counts_each_scenes_chains_taps_and_engine_hours(tmp_path):
    dest = tmp_path / "data"
    run = fake_run(
        tmp_path / "a", {"H1.846_N24_mu0.5": (1.846, 24), "H1.28_N17_mu0.5": (1.28, 17)}, 3
    )
    stored.store_tables(run, dest)
    table = stored.contents(dest)
    timings = tables.read_table(layout.table(run, "timings"))
    assert table.scene.tolist() == ["H1.28_N17_mu0.5", "H1.846_N24_mu0.5"]
    assert table.instances.tolist() == [2, 2] and table.taps.tolist() == [12, 12]
    cpu = timings.groupby("scene").cpu_seconds.sum().sort_index().to_numpy() / 3600.0
    np.testing.assert_allclose(table.core_hours, cpu, rtol=1e-12)
    assert set(table.engine) == {"liggghts"} and set(table.preset) == {"accurate"}


REPO = Path(__file__).resolve().parent.parent
REPRODUCTION_DATA = REPO / "data" / "reproduction"
REPRODUCTION_CONFIG = REPO / "config" / "reproduction.yaml"
STORED_RESTARTS = sorted((REPRODUCTION_DATA / stored.RESTARTS).rglob("seg*.restart"))
MACHINE_COLUMNS = ["cpu_seconds"]  # the engine's CPU time: the one column a re-run may change


def test_the_stored_reproduction_keeps_restarts_to_re_run():
    assert STORED_RESTARTS, f"{REPRODUCTION_DATA / stored.RESTARTS}: no stored restart"


@pytest.mark.engine
@pytest.mark.parametrize(
    "restart", STORED_RESTARTS, ids=[str(r.relative_to(REPRODUCTION_DATA)) for r in STORED_RESTARTS]
)
def test_a_stored_segment_re_run_from_its_stored_restart_gives_the_stored_rows(restart, tmp_path):
    """The segment after a stored restart, run again with config/reproduction.yaml (its seed,
    Gammas and preset), gives the stored taps' rows: the data folder holds what this code
    produces."""
    scene, kind, instance = restart.parts[-4], restart.parts[-3], int(restart.parts[-2][1:])
    segment = int(restart.stem.removeprefix("seg")) + 1
    subprocess.run(
        [sys.executable, "-m", "tapcolumn", "segment", "--config", str(REPRODUCTION_CONFIG)]
        + ["--scene", scene, "--kind", kind, "--instance", str(instance)]
        + ["--segment", str(segment), "--out", str(tmp_path), "--restart", str(restart)],
        check=True,
        capture_output=True,
    )
    # a segment's phi and V are the measured ones; the run's tables name them so (tables.py)
    segment_rows = pd.read_parquet(tmp_path / layout.SEGMENT_TAPS)
    rows = segment_rows.rename(columns={"phi": "phi_measured", "V": "V_measured"})
    taps = tables.read_taps(REPRODUCTION_DATA / "taps.parquet", rows={"scene": scene, "kind": kind})
    kept = taps[(taps.instance == instance) & taps.tap.isin(rows.tap)].reset_index(drop=True)
    assert len(kept) == len(rows) > 0
    common = [c for c in kept.columns if c in rows.columns and c not in MACHINE_COLUMNS]
    assert {"phi_measured", "V_rigid", "gap_code", "steps", "settle_time"} <= set(common), common
    # the engine's counts and codes bit for bit; floats to 1e-12, the room numpy's reductions
    # take on another CPU's SIMD width (a changed engine trajectory changes the packing, and
    # with it steps and gap_code, long before it moves a float in its 12th digit)
    exact = [c for c in common if not pd.api.types.is_float_dtype(kept[c])]
    assert {"gap_code", "steps"} <= set(exact)
    pd.testing.assert_frame_equal(rows[exact], kept[exact], check_exact=True)
    pd.testing.assert_frame_equal(rows[common], kept[common], rtol=1e-12)


@pytest.mark.parametrize(
    ("run", "setting"), [("reproduction", "accurate"), ("reproduction_box2d", "box2d")]
)
def test_make_paper_reads_fig5s_steady_states_of_the_runs_own_engine(run, setting):
    """`make paper [PAPER_RUN=reproduction_box2d]` takes Fig. 5's claims from the setting of
    data/studies/fig5_pours.csv its run's engine made: LIGGGHTS' preset, or Box2D's (the box2d
    copy records the engine that made it, origin.yaml). The claims depend on their code."""
    recipe = subprocess.run(
        ["make", "--no-print-directory", "-n", "paper", f"PAPER_RUN={run}"],
        cwd=REPO,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    command = recipe[recipe.index(".venv/bin/snakemake") :].strip()
    plan = subprocess.run(
        ["bash", "-c", f"{command} --dry-run --printshellcmds --forcerun paper_claims"],
        cwd=REPO,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    claims = [line for line in plan.splitlines() if "tapcolumn claims" in line]
    assert claims and f"--setting {setting}" in claims[0], plan[-2000:]
    # and made anew when the code that computes them changes (its files are the rule's input)
    job = plan[plan.index("rule paper_claims:") :]
    inputs = job[job.index("input:") : job.index("output:")]
    assert str(REPO / "analysis" / "paper_claims.py") in inputs, inputs


def test_docs_tables_are_the_stored_copies_tables():
    """docs/reproduction.md's stored-scenes table is `tapcolumn stored-contents` of the stored
    copies as committed, its tables of what is left and the budget follow from them, the pour
    studies' stored runs and the configs, and its
    claims table is what `make paper` measures on them (their ramps and Fig. 5's stored steady
    states), side by side: no number of any is one the stored data no longer gives."""
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(REPO)
        tables = reproduction_doc.generated_tables()
        page = reproduction_doc.DOC.read_text()
    contents, left, studies_left, budget, claims_table = tables
    assert contents.startswith("| stored copy | engine | scene |")
    assert left.startswith("| stored copy | scene | configured | stored |")
    assert studies_left.startswith("| study | setting | cells | pours per cell |")
    assert budget.startswith("| part of the reproduction | engine CPU spent (core-h) |")
    assert claims_table.startswith("| claim | scene | LIGGGHTS accurate | Box2D")
    for table in tables:
        assert table in page, f"stale {table[:40]!r}... in docs/reproduction.md: make docs-tables"


def test_docs_tables_replaces_each_table_and_nothing_else(tmp_path):
    """`tapcolumn docs-tables` rewrites each generated table (found by its first line) in place,
    leaves the prose around it as it was, and names the page when a table is missing."""
    old_a = "| a | b |\n| --- | --- |\n| 1 | 2 |\n"
    old_b = "| c |\n| --- |\n| 3 |\n| 4 |\n"
    page = f"# t\n\nprose\n\n{old_a}\nmiddle\n\n{old_b}\nend\n"
    new_a = "| a | b |\n| --- | --- |\n| 5 | 6 |\n| 7 | 8 |\n"
    new_b = "| c |\n| --- |\n| 9 |\n"
    text = reproduction_doc.replace_tables(page, [new_a, new_b])
    assert text == f"# t\n\nprose\n\n{new_a}\nmiddle\n\n{new_b}\nend\n"
    assert reproduction_doc.stale_tables(text, [new_a, new_b]) == []
    assert reproduction_doc.stale_tables(page, [new_a, old_b]) == ["| a | b |"]
    with pytest.raises(TapcolumnError, match=r"page\.md: no table starting with '\| x \|'"):
        reproduction_doc.replace_tables(page, ["| x |\n| --- |\n"], Path("page.md"))
    # the command on a page: rewritten, then --check passes; a changed cell fails --check
    doc = tmp_path / "page.md"
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(REPO)
        tables = reproduction_doc.generated_tables()
    # the claims table's last cell changed: its first line (how it is found) stays
    stale = "\n".join([*tables[:-1], tables[-1][:-1] + " 0\n"])
    doc.write_text(f"# r\n\n{stale}\nafter\n")
    run = [sys.executable, "-m", "tapcolumn", "docs-tables", "--doc", str(doc)]
    fail = subprocess.run([*run, "--check"], cwd=REPO, capture_output=True, text=True)
    assert fail.returncode != 0 and "stale tables" in fail.stderr, fail.stderr
    subprocess.run(run, cwd=REPO, check=True, capture_output=True)
    assert doc.read_text() == "# r\n\n" + "\n".join(tables) + "\nafter\n"
    subprocess.run([*run, "--check"], cwd=REPO, check=True, capture_output=True)
