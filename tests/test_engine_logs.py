"""The engine log a finished segment keeps (outputs.engine_logs) and what the reduced decks write:
real LIGGGHTS runs of three taps."""

from __future__ import annotations

import dataclasses
import gzip
import shutil
from pathlib import Path

import pytest

from tapcolumn import config as cfg
from tapcolumn import scene
from tapcolumn.engine_log import parse_log
from tapcolumn.errors import EngineError
from tapcolumn.segment import run_segment

REPO = Path(__file__).resolve().parent.parent
pytestmark = pytest.mark.engine
GAMMAS = [5.0, 2.0, 5.0]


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
    # no command is echoed: the log is the engine's output, one run block per settle check
    assert "\nrun " not in text and "\nvariable " not in text
    runs = text.count("Loop time of")
    assert runs >= sum(r["settle_checks"] for r in records)
    assert len(text) / runs < 450, len(text) / runs  # bytes per run; 1.2 KB with echo


def test_failed_segment_keeps_its_log_even_when_only_failed_are_kept(physics, tmp_path):
    with pytest.raises(EngineError, match="gamma must be finite"):
        run_segment(physics, [float("nan")], tmp_path, engine_log="failed_only")
    bad = dataclasses.replace(physics, settle_max_checks=1)
    with pytest.raises(EngineError, match="not settled"):
        run_segment(bad, GAMMAS, tmp_path, engine_log="failed_only")
    assert (tmp_path / "failed" / "log.liggghts").stat().st_size > 0
    assert not (tmp_path / "taps.parquet").exists()


def test_unknown_setting_is_refused_before_the_engine_starts(physics, tmp_path):
    with pytest.raises(EngineError, match="outputs.engine_logs = 'zip'"):
        run_segment(physics, GAMMAS, tmp_path / "x", engine_log="zip")
    assert not (tmp_path / "x").exists()
