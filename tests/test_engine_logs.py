"""The engine log a finished segment keeps (outputs.engine_logs) and what the reduced decks write:
real LIGGGHTS runs of three taps (H = 1.846, N = 24, mu = 0.5, `fast`, a fresh pour, Gamma 5, 2, 5).

The settle checks' runs go to the screen only (the log is closed around the settle loop); the log
keeps the records and each flight's run, and the rows are those of a deck that logs everything."""

from __future__ import annotations

import dataclasses
import gzip
import io
import math
import shutil
from pathlib import Path

import pandas as pd
import pytest

from tapcolumn import config as cfg
from tapcolumn import render, scene
from tapcolumn import segment as segment_module
from tapcolumn.engine_log import SCREEN_FILE, parse_log
from tapcolumn.errors import EngineError
from tapcolumn.segment import run_segment

REPO = Path(__file__).resolve().parent.parent
pytestmark = pytest.mark.engine
GAMMAS = [5.0, 2.0, 5.0]
# bytes of engine log kept per tap, gzipped, its fixed start (banner, warnings) included; the
# decks that logged every settle check kept 1.2-1.5 KB per tap at this scene
KEPT_LOG_PER_TAP = 500
# bytes of the log written per tap after TAPCOLUMN_START (the flight's run block and the record,
# about 0.45 KB); 13-18 KB when every settle check was logged
RAW_LOG_PER_TAP = 700


@pytest.fixture(scope="module")
def physics():
    if shutil.which("liggghts") is None:
        pytest.fail("liggghts not on PATH: install it with `make engine`", pytrace=False)
    config = cfg.load(REPO / "config" / "smoke.yaml")
    return scene.deck_physics(config["scenes"][0], config, seed=3)


@pytest.mark.parametrize("mode", ["keep", "compress", "failed_only"])
def test_kept_log_follows_the_switch_and_holds_the_rows_records(physics, mode, tmp_path):
    table = run_segment(physics, GAMMAS, tmp_path, engine_log=mode)
    names = sorted(p.name for p in tmp_path.iterdir())
    assert ("log.liggghts" in names) == (mode == "keep")
    assert ("log.liggghts.gz" in names) == (mode == "compress")
    assert not any(n.startswith(".segment-") for n in names)
    if mode == "failed_only":
        return
    log = tmp_path / "log.liggghts"
    if mode == "compress":
        log.write_bytes(gzip.decompress((tmp_path / "log.liggghts.gz").read_bytes()))
    _, records = parse_log(log)
    assert [r["tap"] for r in records] == table.tap.tolist()
    assert [r["sleeps"] for r in records] == table.sleeps.tolist()
    text = log.read_text()
    # no command is echoed; one run block per tap, its flight (the settle checks' are not here)
    assert "\nrun " not in text and "\nvariable " not in text
    assert text.count("Loop time of") == len(records)
    assert sum(r["settle_checks"] for r in records) >= len(records)
    after_start = len(text) - text.index("TAPCOLUMN_START")
    assert after_start / len(records) < RAW_LOG_PER_TAP, after_start / len(records)
    if mode == "compress":
        kept = (tmp_path / "log.liggghts.gz").stat().st_size / len(records)
        assert kept < KEPT_LOG_PER_TAP, kept
    # alone, without the screen it was timed from, the log times no tap rather than a wrong one
    assert all(math.isnan(r["cpu_seconds"]) for r in records)
    assert (table.cpu_seconds > 0).all()


def physics_bytes(table: pd.DataFrame) -> bytes:
    """The rows without the engine-time column, serialised: equal bytes = equal rows."""
    buf = io.BytesIO()
    table.drop(columns=["cpu_seconds"]).to_parquet(buf, index=False)
    return buf.getvalue()


def test_rows_are_those_of_a_deck_logging_every_settle_check(physics, tmp_path, monkeypatch):
    quiet = run_segment(physics, GAMMAS, tmp_path / "quiet", engine_log="keep")

    def full_log_deck(params, path, files=None, engine="liggghts"):
        values = render.template_values(params, files)
        path.write_text(render.render_template(render.TAP_DECK, engine, p=values, full_log=True))

    monkeypatch.setattr(segment_module, "write_deck", full_log_deck)
    full = run_segment(physics, GAMMAS, tmp_path / "full", engine_log="keep")
    assert physics_bytes(full) == physics_bytes(quiet)
    assert (tmp_path / "full" / "settled.dump").read_bytes() == (
        tmp_path / "quiet" / "settled.dump"
    ).read_bytes()
    assert (full.cpu_seconds > 0).all() and (quiet.cpu_seconds > 0).all()
    full_text = (tmp_path / "full" / "log.liggghts").read_text()
    quiet_text = (tmp_path / "quiet" / "log.liggghts").read_text()
    assert "TAPCOLUMN_LOG" not in full_text and "TAPCOLUMN_LOG" in quiet_text
    # every settle check is a run in the full log (and the pour's checks), one per tap here
    _, records = parse_log(tmp_path / "full" / "log.liggghts")
    checks = sum(r["settle_checks"] for r in records)
    assert full_text.count("Loop time of") > checks + len(records)
    assert quiet_text.count("Loop time of") == len(records)
    # the full log times its taps by itself; the quiet one from the screen beside it
    assert all(r["cpu_seconds"] > 0 for r in records)
    # the quiet log with the full run's engine CPU, and the full run's output as its screen
    cpu = next(ln for ln in full_text.splitlines() if ln.startswith("TAPCOLUMN_CPU "))
    body = [ln for ln in quiet_text.splitlines() if not ln.startswith("TAPCOLUMN_CPU ")]
    (tmp_path / "log.liggghts").write_text("\n".join([*body, cpu, ""]))
    (tmp_path / SCREEN_FILE).write_text(full_text)
    _, timed = parse_log(tmp_path / "log.liggghts")
    assert [r["cpu_seconds"] for r in timed] == [r["cpu_seconds"] for r in records]
    assert len(quiet_text) * 20 < len(full_text), (len(quiet_text), len(full_text))


def test_failed_segment_keeps_its_log_even_when_only_failed_are_kept(physics, tmp_path):
    with pytest.raises(EngineError, match="gamma must be finite"):
        run_segment(physics, [float("nan")], tmp_path, engine_log="failed_only")
    bad = dataclasses.replace(physics, settle_max_checks=1)
    with pytest.raises(EngineError, match="not settled"):
        run_segment(bad, GAMMAS, tmp_path, engine_log="failed_only")
    log = (tmp_path / "failed" / "log.liggghts").read_text()
    # the log, closed during the settle checks, is reopened to say why the engine stopped
    engine = [ln for ln in log.splitlines() if ln.strip() and not ln.startswith("TAPCOLUMN_CPU")]
    last = engine[-1]
    assert last.startswith("TAPCOLUMN_ERROR pour: not settled after"), last
    # the unsettled check's run is on the screen, kept beside it, not in the log
    assert "Loop time of" in (tmp_path / "failed" / SCREEN_FILE).read_text()
    assert "Loop time of" not in log
    assert not (tmp_path / "taps.parquet").exists()


def test_unknown_setting_is_refused_before_the_engine_starts(physics, tmp_path):
    with pytest.raises(EngineError, match="outputs.engine_logs = 'zip'"):
        run_segment(physics, GAMMAS, tmp_path / "x", engine_log="zip")
    assert not (tmp_path / "x").exists()
