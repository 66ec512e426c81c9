"""Engine faults give one clear line, and nothing finished is lost or faked (issue 7).

A two-segment chain of a tiny scene (H = 1.846, N = 8, mu = 0.5, fast preset, 3 taps per
segment) is run once uninterrupted; every test then breaks one thing: no engine on PATH, the
engine killed or crashing mid-segment, a truncated or corrupted restart, a damaged settled
dump or log, a violated invariant. Each checks the message (one line, naming the engine or the
file, with the engine's last log lines when it died), that the segment directory holds no
finished-looking output (taps.parquet, final.restart, ...), that the previous segment's restart
is intact, and that rerunning the segment gives the rows of the uninterrupted run.
"""

from __future__ import annotations

import hashlib
import io
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
import pytest
import yaml

from tapcolumn import observables, restarts, segment
from tapcolumn.chain import segment as segment_of_chain
from tapcolumn.errors import DumpError, EngineError, TapcolumnError

REPO = Path(__file__).resolve().parent.parent
TAPCOLUMN = Path(sys.executable).parent / "tapcolumn"
SCENE = "H1.846_N8_mu0.5"
CHAIN_CONFIG = {
    "preset": "fast",
    "scenes": [{"H": 1.846, "mu": 0.5, "N": 8}],
    # ramp 5, 3, 1, 1, 3, 5: six taps, two segments of three
    "protocol": {
        "gamma_max": 5.0,
        "gamma_min": 1.0,
        "gamma_step": 2.0,
        "taps_per_step": 1,
        "taps_averaged": 1,
        "taps_per_job": 3,
    },
    # the damage tests re-parse a finished segment's log as the engine wrote it
    "outputs": {"engine_logs": "keep"},
}
FINISHED = (
    "taps.parquet",
    "final.restart",
    "final.restart.check",
    "settled.dump",
    "log.liggghts",
    "in.tap",
)


@dataclass(frozen=True)
class Chain:
    config: Path
    seg0: Path  # finished first segment (fresh pour)
    seg1: Path  # finished second segment, uninterrupted: the reference


def segment_cmd(config: Path, segment: int, out: Path, restart: Path | None = None) -> list[str]:
    cmd = [
        str(TAPCOLUMN),
        "segment",
        "--config",
        str(config),
        "--scene",
        SCENE,
        "--kind",
        "ramp",
        "--instance",
        "0",
        "--segment",
        str(segment),
        "--out",
        str(out),
    ]
    return cmd + (["--restart", str(restart)] if restart else [])


def run(cmd: list[str], env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(cmd, capture_output=True, text=True, cwd=REPO, env=env, timeout=300)


PROGRESS = re.compile(r": \d+/\d+ taps$")  # the runner's progress lines on stderr


def one_line(proc: subprocess.CompletedProcess[str]) -> str:
    """The single error line (exit status 2), after at most some progress lines."""
    assert proc.returncode == 2, (proc.returncode, proc.stderr[-2000:])
    *before, last = proc.stderr.strip().splitlines()
    assert all(PROGRESS.search(ln) for ln in before), proc.stderr
    assert last.startswith("tapcolumn ") and ": error: " in last, last
    return last


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def physics_bytes(path: Path) -> bytes:
    """taps.parquet without the engine-time column, serialised: equal bytes = equal rows."""
    buf = io.BytesIO()
    pd.read_parquet(path).drop(columns=["cpu_seconds"]).to_parquet(buf, index=False)
    return buf.getvalue()


def assert_nothing_finished(seg_dir: Path) -> None:
    present = [n for n in FINISHED if (seg_dir / n).exists()]
    assert not present, f"finished-looking outputs after a failure: {present}"
    assert not list(seg_dir.glob(".segment-*")), "scratch directory left behind"


def params_of(chain: Chain, segment: int):
    seg = segment_of_chain(chain.config, SCENE, "ramp", 0, segment)
    return seg.physics, seg.schedule


@pytest.fixture(scope="module")
def chain(tmp_path_factory: pytest.TempPathFactory) -> Chain:
    root = tmp_path_factory.mktemp("chain")
    config = root / "chain.yaml"
    config.write_text(yaml.safe_dump(CHAIN_CONFIG))
    seg0, seg1 = root / "seg0", root / "seg1"
    for cmd in (segment_cmd(config, 0, seg0), segment_cmd(config, 1, seg1, seg0 / "final.restart")):
        proc = run(cmd)
        assert proc.returncode == 0, proc.stderr
    return Chain(config, seg0, seg1)


@pytest.fixture()
def prev(chain: Chain, tmp_path: Path) -> Path:
    """A private copy of the finished first segment (its restart and record)."""
    return Path(shutil.copytree(chain.seg0, tmp_path / "seg0"))


def trap_env(tmp_path: Path) -> tuple[dict[str, str], Path]:
    """PATH whose `liggghts` only leaves a marker: proves no engine was started."""
    bindir = tmp_path / "trap"
    bindir.mkdir(exist_ok=True)
    marker = tmp_path / "engine-started"
    (bindir / "liggghts").write_text(f"#!/bin/sh\ntouch {marker}\nexit 1\n")
    (bindir / "liggghts").chmod(0o755)
    return {**os.environ, "PATH": f"{bindir}{os.pathsep}{os.environ['PATH']}"}, marker


# --- no engine ----------------------------------------------------------------------------------


def test_missing_engine_is_one_line_naming_it_before_any_run(tmp_path, monkeypatch):
    empty = tmp_path / "empty-bin"
    empty.mkdir()
    env = {**os.environ, "PATH": str(empty)}
    out = tmp_path / "out"
    proc = run(
        [
            str(TAPCOLUMN),
            "tap",
            "--H",
            "1.846",
            "--N",
            "8",
            "--mu",
            "0.5",
            "--gamma",
            "5",
            "--taps",
            "2",
            "--out",
            str(out),
        ],
        env=env,
    )
    line = one_line(proc)
    assert "liggghts: engine not found on PATH" in line and "make engine" in line, line
    assert not out.exists()
    # the runner itself, as the workflow calls it
    config = tmp_path / "chain.yaml"
    config.write_text(yaml.safe_dump(CHAIN_CONFIG))
    line = one_line(run(segment_cmd(config, 0, out), env=env))
    assert "liggghts: engine not found on PATH" in line, line
    assert not out.exists()
    monkeypatch.setenv("PATH", str(empty))
    params, part = params_of(Chain(config, out, out), 0)
    with pytest.raises(EngineError, match="liggghts: engine not found on PATH"):
        segment.run_segment(params, part.gamma_applied.tolist(), out)
    assert not out.exists()


# --- the engine dies mid-segment ----------------------------------------------------------------


def _children(pid: int) -> list[int]:
    out = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            out += [int(c) for c in (task / "children").read_text().split()]
        except OSError:
            pass
    return out


def _engine_process(root: int) -> int | None:
    """The liggghts process among the descendants of `root` (stdbuf execs into it)."""
    todo = _children(root)
    while todo:
        pid = todo.pop()
        try:
            if Path(f"/proc/{pid}/comm").read_text().strip() == "liggghts":
                return pid
        except OSError:
            continue
        todo += _children(pid)
    return None


TAP_RECORD = re.compile(r"^TAPCOLUMN_TAP ", re.M)  # the record, not the echoed print command


def _first_tap_logged(seg_dir: Path) -> bool:
    logs = seg_dir.glob(".segment-*/log.liggghts")
    return any(TAP_RECORD.search(log.read_text(errors="replace")) for log in logs)


def assert_died_mid_segment(seg_dir: Path, line: str) -> None:
    """The message carries the engine's last log lines; the log shows a segment cut short."""
    log = seg_dir / "failed" / "log.liggghts"
    text = log.read_text(errors="replace")
    assert not re.search(r"^TAPCOLUMN_DONE", text, re.M)
    assert 1 <= len(TAP_RECORD.findall(text)) < 3, "not killed mid-segment"
    last = [ln.strip() for ln in text.splitlines() if ln.strip()][-1]
    assert "last lines of log.liggghts: " in line and last in line, (last, line)


def test_engine_killed_mid_segment_keeps_nothing_and_resumes_identically(chain, prev, tmp_path):
    before = sha256(prev / "final.restart")
    seg1 = tmp_path / "seg1"
    proc = subprocess.Popen(
        segment_cmd(chain.config, 1, seg1, prev / "final.restart"),
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 120
    while not _first_tap_logged(seg1) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.02)
    victim = _engine_process(proc.pid)
    assert victim is not None, "no liggghts child to kill (segment already over?)"
    os.kill(victim, signal.SIGKILL)  # like the OOM killer or a lost node: no cleanup
    _, stderr = proc.communicate(timeout=120)
    line = one_line(subprocess.CompletedProcess(proc.args, proc.returncode, "", stderr))
    assert "engine stopped (killed by signal 9)" in line and SCENE in line, line
    assert_died_mid_segment(seg1, line)
    assert_nothing_finished(seg1)
    assert sha256(prev / "final.restart") == before
    restarts.validate_restart(prev / "final.restart")  # still matches its record
    # resume: the same command again, in the same directory
    again = run(segment_cmd(chain.config, 1, seg1, prev / "final.restart"))
    assert again.returncode == 0, again.stderr
    assert physics_bytes(seg1 / "taps.parquet") == physics_bytes(chain.seg1 / "taps.parquet")
    assert sha256(seg1 / "final.restart") == sha256(chain.seg1 / "final.restart")


def test_engine_crash_mid_segment_names_exit_status_and_log(chain, prev, tmp_path, monkeypatch):
    """A `liggghts` first on PATH runs the real engine and crashes it (SIGSEGV) after its
    first tap, exiting as a segfaulting engine does (status 139)."""
    real = shutil.which("liggghts")
    assert real, "LIGGGHTS missing: make engine"
    bindir = tmp_path / "crashing-bin"
    bindir.mkdir()
    wrapper = bindir / "liggghts"
    wrapper.write_text(
        "#!/bin/sh\n"
        f'"{real}" "$@" &\n'
        "pid=$!\n"
        "until grep -q '^TAPCOLUMN_TAP' log.liggghts 2>/dev/null || ! kill -0 $pid 2>/dev/null\n"
        "do sleep 0.02; done\n"
        "kill -SEGV $pid\n"
        "wait $pid\n"
        "exit $?\n"
    )
    wrapper.chmod(0o755)
    params, part = params_of(chain, 1)
    gammas, first = part.gamma_applied.tolist(), int(part.tap.iloc[0])
    before = sha256(prev / "final.restart")
    seg1 = tmp_path / "seg1"
    monkeypatch.setenv("PATH", f"{bindir}{os.pathsep}{os.environ['PATH']}")
    with pytest.raises(EngineError) as info:
        segment.run_segment(
            params, gammas, seg1, restart_in=prev / "final.restart", first_tap=first
        )
    line = str(info.value)
    assert "\n" not in line
    assert "taps 3-5: engine stopped (exit status 139)" in line, line
    assert_died_mid_segment(seg1, line)
    assert_nothing_finished(seg1)
    assert sha256(prev / "final.restart") == before
    monkeypatch.undo()
    seg = segment_of_chain(chain.config, SCENE, "ramp", 0, 1)
    table = segment.run_segment(
        params,
        gammas,
        seg1,
        restart_in=prev / "final.restart",
        first_tap=first,
        annotate=seg.chain_columns,
    )
    assert table.tap.tolist() == [3, 4, 5]
    assert physics_bytes(seg1 / "taps.parquet") == physics_bytes(chain.seg1 / "taps.parquet")


# --- damaged restart files ----------------------------------------------------------------------


def _segment1(chain: Chain, restart: Path, out: Path, env=None):
    return run(segment_cmd(chain.config, 1, out, restart), env=env)


def test_truncated_restart_refused_before_the_engine_naming_the_file(chain, prev, tmp_path):
    env, marker = trap_env(tmp_path)
    restart = prev / "final.restart"
    data = restart.read_bytes()
    out = tmp_path / "seg1"
    for cut in (8, len(data) // 2, len(data) - 100):
        restart.write_bytes(data[:-cut])
        line = one_line(_segment1(chain, restart, out, env))
        assert (
            f"{restart}: restart file is truncated ({len(data) - cut} of the {len(data)} bytes"
            in line
        ), line
    assert not marker.exists() and not out.exists()


def test_corrupted_restart_refused_before_the_engine_naming_the_file(chain, prev, tmp_path):
    env, marker = trap_env(tmp_path)
    restart = prev / "final.restart"
    data = bytearray(restart.read_bytes())
    data[len(data) // 2 : len(data) // 2 + 8] = b"\xff" * 8  # same size, 8 bytes overwritten
    restart.write_bytes(bytes(data))
    out = tmp_path / "seg1"
    line = one_line(_segment1(chain, restart, out, env))
    assert f"{restart}: restart file is corrupted ({len(data)} bytes; its sha256 differs" in line
    restart.write_bytes(bytes(data) + b"\0")  # longer than recorded
    assert "restart file is corrupted" in one_line(_segment1(chain, restart, out, env))
    record = restarts.restart_record(restart)
    record.write_text("not a record\n")
    line = one_line(_segment1(chain, restart, out, env))
    assert f"{record}: malformed restart record" in line, line
    assert not marker.exists() and not out.exists()


def test_restart_without_record_checked_for_the_header_and_by_the_engine(chain, prev, tmp_path):
    """Restarts not written by the runner (no .check record): a non-restart file is refused
    before the engine; a heavily truncated one is refused by LIGGGHTS, and the message names
    the file (LIGGGHTS' own 'Did not assign all atoms correctly' does not)."""
    restart = prev / "final.restart"
    restarts.restart_record(restart).unlink()
    data = restart.read_bytes()
    env, marker = trap_env(tmp_path)
    restart.write_bytes(b"\x00" * len(data))
    out = tmp_path / "seg1"
    line = one_line(_segment1(chain, restart, out, env))
    assert f"{restart}: not a liggghts restart file" in line, line
    assert not marker.exists() and not out.exists()
    restart.write_bytes(data[: len(data) // 2])
    line = one_line(_segment1(chain, restart, out))
    assert f"{restart}: the engine cannot read this restart file" in line, line
    assert "read_restart" in line
    assert_nothing_finished(out)


def test_liggghts_reads_a_restart_missing_its_last_bytes_without_complaint(chain, prev, tmp_path):
    """Why restarts carry a record: LIGGGHTS 3.8 restarts have no footer, and the engine runs
    from a file cut short by a few bytes as if it were whole. (Documents engine behaviour: if
    this starts failing, LIGGGHTS checks more than it did.)"""
    restart = prev / "final.restart"
    restarts.restart_record(restart).unlink()
    restart.write_bytes(restart.read_bytes()[:-8])
    out = tmp_path / "seg1"
    proc = _segment1(chain, restart, out)
    assert proc.returncode == 0, proc.stderr
    assert (out / "taps.parquet").exists()


# --- damaged dumps and logs ---------------------------------------------------------------------


def _damaged_copy(chain: Chain, tmp_path: Path) -> Path:
    run_dir = Path(shutil.copytree(chain.seg1, tmp_path / "run"))
    return run_dir


def _frame_starts(text: str) -> list[int]:
    return [i for i in range(len(text)) if text.startswith("ITEM: TIMESTEP", i)]


@pytest.mark.parametrize(
    ("damage", "expected"),
    [
        ("truncate_mid_frame", "settled.dump: "),
        ("drop_last_frame", "settled.dump: 2 settled frames for 3 taps"),
        ("garbage_coordinate", "settled.dump: malformed dump"),
        ("nan_coordinate", "settled.dump: frame 2 has non-finite positions"),
        ("missing_atom_line", "settled.dump: 3 frame headers but 2 frames"),
        ("empty", "settled.dump: dump file is missing or empty"),
        ("log_without_start", "log.liggghts: no TAPCOLUMN_START line"),
        ("log_cut_after_first_tap", "settled.dump: 3 settled frames for 1 taps"),
        ("log_missing", "log.liggghts: engine log is missing"),
    ],
)
def test_damaged_dump_or_log_gives_dump_error_naming_the_file(chain, tmp_path, damage, expected):
    run_dir = _damaged_copy(chain, tmp_path)
    dump, log = run_dir / "settled.dump", run_dir / "log.liggghts"
    text = dump.read_text()
    starts = _frame_starts(text)
    lines = text.splitlines(keepends=True)
    if damage == "truncate_mid_frame":
        dump.write_text(text[: starts[-1] + (len(text) - starts[-1]) // 2])
    elif damage == "drop_last_frame":
        dump.write_text(text[: starts[-1]])
    elif damage in ("garbage_coordinate", "nan_coordinate"):
        last_atom = len(lines) - 1  # the last line of the last frame is an atom line
        words = lines[last_atom].split()
        words[2] = "12.3.4x" if damage == "garbage_coordinate" else "nan"
        lines[last_atom] = " ".join(words) + "\n"
        dump.write_text("".join(lines))
    elif damage == "missing_atom_line":
        dump.write_text("".join(lines[:-1]))
    elif damage == "empty":
        dump.write_text("")
    elif damage == "log_without_start":
        log.write_text(log.read_text().split("TAPCOLUMN_START")[0])
    elif damage == "log_cut_after_first_tap":
        body = log.read_text()
        cut = TAP_RECORD.search(body).start()
        log.write_text(body[: body.index("\n", cut) + 1])
    elif damage == "log_missing":
        log.unlink()
    params, _ = params_of(chain, 1)
    with pytest.raises(DumpError) as info:
        observables.parse_run_dir(params, run_dir)
    message = str(info.value)
    assert "\n" not in message and str(run_dir) in message
    assert expected in message, message


def test_no_truncation_of_the_dump_changes_the_rows_silently(chain, tmp_path):
    """Cut the settled dump anywhere in its last frame: parse_run_dir either raises DumpError
    naming the file or returns exactly the rows of the whole dump. (Cutting only the last
    characters of the last line - the radius column, which the rows do not use - is read.)"""
    params, _ = params_of(chain, 1)
    reference = observables.parse_run_dir(params, chain.seg1).drop(columns=["cpu_seconds"])
    run_dir = _damaged_copy(chain, tmp_path)
    text = (run_dir / "settled.dump").read_text()
    start = _frame_starts(text)[-1]
    outcomes = {"refused": 0, "same": 0}
    for end in range(start, len(text), 5):
        (run_dir / "settled.dump").write_text(text[:end])
        try:
            table = observables.parse_run_dir(params, run_dir)
        except DumpError as exc:
            assert "settled.dump" in str(exc) and "\n" not in str(exc)
            outcomes["refused"] += 1
            continue
        pd.testing.assert_frame_equal(table.drop(columns=["cpu_seconds"]), reference)
        outcomes["same"] += 1
    assert outcomes["refused"] > 0


def test_damaged_and_unfinished_run_dirs_are_refused_with_one_line(chain, tmp_path):
    """The job that ran a segment computes its rows once: a damaged dump is refused naming the
    file, and a run cut short (log and dump agree, one tap) is not the slice the schedule asks."""
    params, _ = params_of(chain, 1)
    run_dir = _damaged_copy(chain, tmp_path)
    text = (run_dir / "settled.dump").read_text()
    (run_dir / "settled.dump").write_text(text[: len(text) * 2 // 3])
    with pytest.raises(DumpError) as info:
        observables.parse_run_dir(params, run_dir)
    assert f"{run_dir}/settled.dump" in str(info.value) and "\n" not in str(info.value)
    short = Path(shutil.copytree(chain.seg1, tmp_path / "short"))
    body = (short / "log.liggghts").read_text()
    cut = TAP_RECORD.search(body).start()
    (short / "log.liggghts").write_text(body[: body.index("\n", cut) + 1])
    dump = (short / "settled.dump").read_text()
    (short / "settled.dump").write_text(dump[: _frame_starts(dump)[1]])
    rows = observables.parse_run_dir(params, short)
    seg = segment_of_chain(chain.config, SCENE, "ramp", 0, 1)
    with pytest.raises(TapcolumnError, match="taps 3-3 do not match the schedule"):
        seg.chain_columns(rows)


# --- a violated invariant -------------------------------------------------------------------------


def test_violated_invariant_stops_with_one_line_and_keeps_only_evidence(
    chain, prev, tmp_path, monkeypatch
):
    params, part = params_of(chain, 1)
    monkeypatch.setattr(observables, "SETTLED_OVERLAP_BOUND", 1e-9)  # any real contact violates it
    seg1 = tmp_path / "seg1"
    with pytest.raises(EngineError) as info:
        segment.run_segment(
            params,
            part.gamma_applied.tolist(),
            seg1,
            restart_in=prev / "final.restart",
            first_tap=3,
        )
    message = str(info.value)
    assert message.startswith(f"scene {SCENE}, tap 3: invariant 'overlap < 1e-09' violated")
    assert_nothing_finished(seg1)
    failed = seg1 / "failed"
    assert (failed / "log.liggghts").exists() and (failed / "settled.dump").exists()
    assert not (failed / "taps.parquet").exists()


# --- determinism ------------------------------------------------------------------------------


def test_same_config_and_seed_give_byte_identical_segments(chain, tmp_path):
    """A fresh pour and a restart segment rerun from scratch: the same taps.parquet bytes
    (engine time aside) and the same restart bytes. (test_workflow checks the workflow's
    results/<run>/taps.parquet; test_engine_physics a short frictional run.)"""
    seg0 = tmp_path / "seg0"
    assert run(segment_cmd(chain.config, 0, seg0)).returncode == 0
    assert physics_bytes(seg0 / "taps.parquet") == physics_bytes(chain.seg0 / "taps.parquet")
    assert sha256(seg0 / "final.restart") == sha256(chain.seg0 / "final.restart")
    assert (seg0 / "final.restart.check").read_text() == (
        chain.seg0 / "final.restart.check"
    ).read_text()
    cpu = pd.read_parquet(seg0 / "taps.parquet").cpu_seconds
    assert (cpu > 0).all()  # the one column allowed to differ is really there
