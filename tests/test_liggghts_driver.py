"""The in-process LIGGGHTS driver (engine_driver: library): the same taps as `liggghts -in` to the
byte with every lever off, the same one-line errors, and the free-flight lever's exactness."""

from __future__ import annotations

import dataclasses
import io
import os
import pickle
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from tapcolumn import config as cfg
from tapcolumn import engines, liggghts_driver, liggghts_library, scene
from tapcolumn.config import ConfigError
from tapcolumn.deck import DeckFiles
from tapcolumn.errors import EngineError, TapcolumnError
from tapcolumn.render import write_deck
from tapcolumn.segment import run_segment

REPO = Path(__file__).resolve().parent.parent
GAMMAS = [5.0, 2.0, 5.0]
MORE = [3.0, 1.0]


def _physics(index: int, driver: str = "process", levers: tuple[str, ...] = ()):
    if shutil.which("liggghts") is None:
        pytest.fail("liggghts not on PATH: install it with `make engine`", pytrace=False)
    config = cfg.load(REPO / "config" / "smoke.yaml")
    physics = scene.deck_physics(config["scenes"][index], config, seed=3)
    return dataclasses.replace(physics, engine_driver=driver, driver_levers=levers)


def _rows_bytes(table: pd.DataFrame) -> bytes:
    """The rows as parquet bytes without the one column that varies run to run (cpu_seconds)."""
    buf = io.BytesIO()
    data = table.drop(columns=["cpu_seconds"]).reset_index(drop=True)
    pq.write_table(pa.Table.from_pandas(data, preserve_index=False), buf)
    return buf.getvalue()


@pytest.mark.engine
@pytest.mark.parametrize("index", [0, 1], ids=["frictional", "frictionless"])
def test_library_driver_gives_the_executables_taps_to_the_byte(index, tmp_path):
    """A fresh pour and a segment continued from its restart, both ways: equal rows, dumps,
    restarts (a deck replayed line by line with LIGGGHTS' own jumps is the `-in` run)."""
    out: dict[str, dict[str, bytes]] = {}
    for driver in ("process", "library"):
        physics = _physics(index, driver)
        first, second = tmp_path / driver / "0", tmp_path / driver / "1"
        rows = run_segment(physics, GAMMAS, first)
        more = run_segment(physics, MORE, second, restart_in=first / "final.restart", first_tap=3)
        out[driver] = {
            "rows": _rows_bytes(rows),
            "more": _rows_bytes(more),
            "dump": (second / "settled.dump").read_bytes(),
            "restart": (second / "final.restart").read_bytes(),
        }
        assert len(rows) == len(GAMMAS) and len(more) == len(MORE)
    for name in out["process"]:
        assert out["library"][name] == out["process"][name], name


@pytest.mark.engine
def test_a_failing_deck_gives_the_same_one_line_error_both_ways(tmp_path):
    messages = []
    for driver in ("process", "library"):
        bad = dataclasses.replace(_physics(1, driver), settle_max_checks=1)
        with pytest.raises(EngineError, match="not settled") as err:
            run_segment(bad, GAMMAS, tmp_path / driver)
        messages.append(str(err.value))
        assert "\n" not in str(err.value)
        assert (tmp_path / driver / "failed" / "log.liggghts").stat().st_size > 0
    assert messages[0] == messages[1]


@pytest.mark.engine
def test_free_flight_lever_ends_the_flight_where_stepping_does(tmp_path):
    """Frictionless, Gamma = 5: the lever advances most of the flight analytically and the
    state at its end matches the stepped flight's to 1e-3 sigma (measured 2e-5: the residue
    is the extra run boundaries during the launch cascade, not the analytic advance)."""
    physics = _physics(1)
    states, logs = {}, {}
    for name, driver, levers in (
        ("stepped", "process", ()),
        ("lever", "library", ("skip_free_flight",)),
    ):
        work = tmp_path / name
        work.mkdir()
        (work / "gammas.txt").write_text("5\n")
        write_deck(physics, work / "in.tap", DeckFiles(flight_end_dump="end.dump"))
        cmd = engines.command("liggghts", "in.tap", "log.liggghts", driver, levers)
        with open(work / "screen.txt", "w") as screen:
            subprocess.run(cmd, cwd=work, stdout=screen, stderr=subprocess.STDOUT, timeout=300)
        states[name] = np.loadtxt(work / "end.dump", skiprows=9)
        logs[name] = (work / "log.liggghts").read_text()
    m = re.search(r"TAPCOLUMN_FLIGHT (\d+) stepped (\d+) skipped (\d+)", logs["lever"])
    assert m, "the lever wrote no TAPCOLUMN_FLIGHT record"
    total, stepped, skipped = map(int, m.groups())
    assert stepped + skipped == total
    assert skipped > 0.5 * total, (stepped, skipped)
    stepped_runs = sum(int(n) for n in re.findall(r"for (\d+) steps", logs["lever"]))
    plain_runs = sum(int(n) for n in re.findall(r"for (\d+) steps", logs["stepped"]))
    assert plain_runs - stepped_runs == skipped  # the skipped steps are the only ones not run
    a, b = states["stepped"], states["lever"]
    assert (a[:, 0] == b[:, 0]).all()
    assert np.abs(a[:, 1:3] - b[:, 1:3]).max() < 1e-3
    assert np.abs(a[:, 3:5] - b[:, 3:5]).max() < 1e-3


def test_first_contact_of_straight_lines():
    """Two disks closing at speed 1 from a gap of 0.5 touch at t = 0.5; a disk 0.25 from a
    wall moving at it at 0.5 touches it at 0.5; none closing: never; overlapping: now."""
    r = np.array([0.5, 0.5])
    walls = liggghts_driver.Walls([(0, 0.0), (0, 10.0), (1, 0.0)])
    x = np.array([[2.0, 5.0, 0.0], [3.5, 5.0, 0.0]])
    v = np.array([[0.5, 0.0, 0.0], [-0.5, 0.0, 0.0]])
    assert liggghts_driver.first_contact(x, v, r, walls) == pytest.approx(0.5, abs=1e-12)
    x2 = np.array([[0.75, 5.0, 0.0], [5.0, 5.0, 0.0]])
    v2 = np.array([[-0.5, 0.0, 0.0], [0.0, 0.0, 0.0]])
    assert liggghts_driver.first_contact(x2, v2, r, walls) == pytest.approx(0.5, abs=1e-12)
    up = np.array([[0.0, 1.0, 0.0], [0.0, 2.0, 0.0]])  # apart, and away from every wall
    assert liggghts_driver.first_contact(x, up, r, walls) == np.inf
    # apart: the left disk reaches the wall x = 0 first, at (2 - 0.5) / 0.5
    assert liggghts_driver.first_contact(x, -v, r, walls) == pytest.approx(3.0, abs=1e-12)
    x3 = np.array([[2.0, 5.0, 0.0], [2.9, 5.0, 0.0]])
    assert liggghts_driver.first_contact(x3, -v, r, walls) == 0.0


def test_missing_library_is_one_line_naming_file_and_package(tmp_path, monkeypatch):
    missing = tmp_path / "libliggghts.so.3"
    with pytest.raises(EngineError, match=f"{missing}: .*not found.*libliggghts3"):
        liggghts_library.load(missing)
    record = dataclasses.replace(engines.ENGINES["liggghts"], library=str(missing))
    monkeypatch.setitem(engines.ENGINES, "liggghts", record)
    with pytest.raises(EngineError, match=f"{missing}: .*libliggghts3"):
        engines.check_driver("liggghts", "library")


def test_driver_settings_are_refused_in_one_line():
    with pytest.raises(EngineError, match="lammps has no library driver"):
        engines.check_driver("lammps", "library")
    with pytest.raises(EngineError, match="need engine_driver: library"):
        engines.check_driver("liggghts", "process", ("skip_free_flight",))
    with pytest.raises(ConfigError, match="engine_driver"):
        cfg.validate({"scenes": [{"H": 1.846, "mu": 0.5}], "engine_driver": "threads"})
    with pytest.raises(ConfigError, match="driver_levers"):
        cfg.validate({"scenes": [{"H": 1.846, "mu": 0.5}], "driver_levers": ["skip_settling"]})


def test_driver_refuses_a_deck_it_cannot_replay(tmp_path, capsys):
    deck = tmp_path / "in.tap"
    deck.write_text("label a\nrun 1\nlabel a\n")
    assert liggghts_driver.main([str(deck), str(tmp_path / "log")]) == 1
    assert re.fullmatch(r"ERROR: \S+:3: label a also on line 1: .*\n", capsys.readouterr().out)
    with pytest.raises(TapcolumnError, match="not one of skip_free_flight"):
        liggghts_driver.Driver(deck, tmp_path / "log", ("skip_settling",))


def _driver_process(root: int) -> int | None:
    """The driver's Python process among the descendants of `root` (env and stdbuf exec)."""
    todo = [root]
    while todo:
        pid = todo.pop()
        try:
            if b"tapcolumn.liggghts_driver" in Path(f"/proc/{pid}/cmdline").read_bytes():
                return pid
            for task in Path(f"/proc/{pid}/task").glob("*"):
                todo += [int(c) for c in (task / "children").read_text().split()]
        except OSError:
            continue
    return None


def _wait_for(predicate, seconds: float = 120.0):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if value := predicate():
            return value
        time.sleep(0.02)
    return None


@pytest.mark.engine
def test_crashed_driver_is_one_line_and_the_driver_dies_with_its_runner(tmp_path):
    """SIGSEGV in the driver after its first tap: the runner's one-line error names the signal
    and the log's last lines, as for the executable; a killed runner takes the driver along."""
    physics = _physics(1, "library")
    errors: list[BaseException] = []

    def segment() -> None:
        try:
            run_segment(physics, GAMMAS, tmp_path / "crash")
        except BaseException as exc:  # noqa: BLE001 - handed to the test thread
            errors.append(exc)

    worker = threading.Thread(target=segment)
    worker.start()
    logs = lambda: [p for p in (tmp_path / "crash").glob(".segment-*/log.liggghts")]  # noqa: E731
    tapped = _wait_for(lambda: any("\nTAPCOLUMN_TAP " in p.read_text() for p in logs()))
    victim = _driver_process(os.getpid())
    assert tapped and victim, "no driver process mid-segment (segment already over?)"
    os.kill(victim, signal.SIGSEGV)
    worker.join(120)
    assert len(errors) == 1 and isinstance(errors[0], EngineError), errors
    line = str(errors[0])
    assert "\n" not in line
    assert "taps 0-2: engine stopped (killed by signal 11); last lines of log.liggghts" in line
    assert not (tmp_path / "crash" / "taps.parquet").exists()

    runner = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import pickle, sys; from tapcolumn.segment import run_segment; "
            "run_segment(pickle.loads(sys.stdin.buffer.read()), [20.0] * 5, sys.argv[1])",
            str(tmp_path / "orphan"),
        ],
        stdin=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
    )
    runner.stdin.write(pickle.dumps(physics))
    runner.stdin.close()
    child = _wait_for(lambda: _driver_process(runner.pid))
    assert child, "the runner started no driver"
    runner.kill()
    runner.wait()
    assert _wait_for(lambda: not Path(f"/proc/{child}").exists() or _zombie(child), 10.0)


def _zombie(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(") ")[1].startswith("Z")
    except OSError:
        return True
