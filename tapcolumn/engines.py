"""The engines tapcolumn can run: one record per engine with every fact that is its own.

Everything engine-specific lives in `ENGINES`: which executable to look for and where else it
may be, its command line and the environment it needs, the folder of its effect macros (the
deck skeletons in templates/common are shared), the name of the log it writes, how its restart
files start and the lowest restitution it accepts. Every launcher (segments, calibration,
studies) starts an engine through `command`, so none builds its own command line. The records
the decks print are the same for every engine, so tapcolumn.engine_log parses them without
knowing which engine ran.

* liggghts: LIGGGHTS 3.8.0, Debian package `liggghts` (`make engine`). Two ways to run a deck
  (config `engine_driver`): `process`, the executable `liggghts -in`, or `library`, the same deck
  run by tapcolumn.liggghts_driver in a child Python process through Debian's libliggghts.so.3
  (package `libliggghts3`, a dependency of `liggghts`), started and supervised like the
  executable, writing the same files; with no `driver_levers` it gives the same per-tap table to
  the byte, and each lever (e.g. `skip_free_flight`) replaces one phase of the tap cycle.
* lammps: LAMMPS from the PyPI wheel `lammps[mpi]` pinned in requirements.txt (`make venv`).
  Debian's `lammps` (2021) lacks `damping coeff_restitution` and cannot run the decks. The
  wheel's `lmp` in the venv's bin/ is a Python launcher that puts the `mpich` wheel's libmpi on
  LD_LIBRARY_PATH and then runs the real binary as a child process. `command` skips the launcher
  and runs the real binary itself, so that killing the engine process kills the engine (a
  killed launcher would leave its child running).
* box2d: the paper's hard-disk method, Box2D 2.3.10 from the PyPI wheel `Box2D` pinned in
  requirements.txt (a manylinux wheel: no C++ build step). It has no deck and no executable: it
  runs in this process (`module`, tapcolumn.box2d_engine.run_chain), from the same DeckPhysics,
  with the solver choices of the config's `box2d:` section (`settings_section`).
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import sys
import sysconfig
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

from tapcolumn.errors import EngineError


@dataclass(frozen=True)
class Engine:
    name: str
    executable: str  # looked up on PATH, then in this interpreter's scripts directory
    flags: tuple[str, ...]  # added to every command line
    install: str  # how to get it, for the error message
    title: str  # as the decks' header names it
    templates: str  # folder of its effect macros under templates/
    log_name: str = "log.engine"  # the engine's own log (commands echoed, loop times, records)
    # bytes found in the first 256 bytes of its restart files (None: not checked)
    restart_signature: bytes | None = None
    # restitution coefficients the engine accepts are > this (LIGGGHTS 3.8 refuses e <= 0.05)
    min_restitution: float = 0.0
    # the module of tapcolumn whose run_chain runs it in this process ("" : an executable)
    module: str = ""
    python_package: str = ""  # the package that module needs, for find()
    # engine_driver: library - the engine's C library and the module that runs a deck through it
    library: str = ""
    library_package: str = ""  # the package that ships it, for the error message
    driver: str = ""
    # the config section of that module's own solver choices ("": none)
    settings_section: str = ""


ENGINES = {
    "liggghts": Engine(
        "liggghts",
        "liggghts",
        (),
        "`make engine`, i.e. apt-get install liggghts",
        title="LIGGGHTS 3.8",
        templates="liggghts",
        log_name="log.liggghts",
        restart_signature=b"Version LIGGGHTS",
        min_restitution=0.05,
        library="/usr/lib/x86_64-linux-gnu/libliggghts.so.3",
        library_package="libliggghts3",
        driver="tapcolumn.liggghts_driver",
    ),
    "lammps": Engine(
        "lammps",
        "lmp",
        ("-nocite",),
        "`make venv`, i.e. pip install -r requirements.txt",
        title="LAMMPS (22 Jul 2025)",
        templates="lammps",
        log_name="log.lammps",
    ),
    "box2d": Engine(
        "box2d",
        "",
        (),
        "`make venv`, i.e. pip install -r requirements.txt (the Box2D==2.3.10 wheel)",
        title="Box2D 2.3.10",
        templates="",
        log_name="log.box2d",
        restart_signature=b"tapcolumn-box2d-restart",
        module="tapcolumn.box2d_engine",
        python_package="Box2D",
        settings_section="box2d",
    ),
}


def spec(engine: str) -> Engine:
    """The record of `engine`; EngineError naming the known engines for any other name."""
    try:
        return ENGINES[engine]
    except KeyError:
        known = ", ".join(sorted(ENGINES))
        raise EngineError(f"engine = {engine!r} is not one of {known}") from None


def config_settings(engine: str, config: Mapping[str, Any]) -> dict[str, Any] | None:
    """The section of a validated config holding `engine`'s solver choices (box2d: `box2d:`),
    for tapcolumn.segment.run_segment; None for an engine that has none (the deck engines)."""
    section = spec(engine).settings_section
    return dict(config.get(section, {})) if section else None


def find(engine: str = "liggghts") -> str:
    """Path of an executable that runs `engine` as it is, or the module of an in-process engine.

    EngineError when there is none.
    """
    e = spec(engine)
    if e.module:
        if importlib.util.find_spec(e.python_package) is None:
            raise EngineError(
                f"{engine}: Python package {e.python_package} not installed (install it with "
                f"{e.install})"
            )
        return e.module
    binary = shutil.which(e.executable)
    if binary is None:
        local = Path(sysconfig.get_path("scripts")) / e.executable
        if local.is_file() and os.access(local, os.X_OK):
            binary = str(local)
    if binary is None:
        raise EngineError(f"{engine}: engine not found on PATH (install it with {e.install})")
    return binary


DRIVERS = ("process", "library")  # config engine_driver


def check_driver(engine: str, driver: str, levers: tuple[str, ...] = ()) -> None:
    """Refuse an engine_driver the engine has not, or levers without the library driver."""
    if driver not in DRIVERS:
        raise EngineError(f"engine_driver = {driver!r} is not one of {', '.join(DRIVERS)}")
    e = spec(engine)
    if driver == "library":
        if not e.driver:
            raise EngineError(f"engine_driver = library: {engine} has no library driver (liggghts)")
        if not Path(e.library).is_file():
            raise EngineError(
                f"{e.library}: LIGGGHTS library not found (install the Debian package "
                f"{e.library_package})"
            )
    elif levers:
        raise EngineError(
            f"driver_levers = {list(levers)} need engine_driver: library (now {driver})"
        )


def _wheel_file(dist: str, suffix: str) -> Path | None:
    """A file of an installed distribution whose path ends with `suffix`, if there is one."""
    try:
        files = metadata.files(dist) or []
    except metadata.PackageNotFoundError:
        return None
    for f in files:
        if str(f).endswith(suffix):
            path = Path(str(f.locate()))
            if path.exists():
                return path.resolve()
    return None


def _lammps_wheel_binary(launcher: str) -> tuple[str, dict[str, str]] | None:
    """The wheel's real lmp and its LD_LIBRARY_PATH, when `launcher` is the wheel's launcher."""
    scripts = Path(sysconfig.get_path("scripts")).resolve()
    if Path(launcher).resolve() != scripts / "lmp":
        return None  # some other lmp (a system build, a test's stub): run it as it is
    real = _wheel_file("lammps", "lammps/lmp")
    libmpi = _wheel_file("mpich", "libmpi.so.12") or _wheel_file("mpich", "libmpi.so")
    if real is None or libmpi is None:
        return None
    path = os.pathsep.join(p for p in (str(libmpi.parent), os.environ.get("LD_LIBRARY_PATH")) if p)
    return str(real), {"LD_LIBRARY_PATH": path}


def command(
    engine: str,
    deck: str,
    log: str,
    driver: str = "process",
    levers: tuple[str, ...] = (),
) -> list[str]:
    """Command line running `deck` with `engine`, writing its log to `log`, screen unbuffered.

    Environment variables the engine needs go in front through env(1), so the caller starts the
    command like any other and a kill reaches the engine process itself. driver = library runs
    the deck through the engine's C library in a child of this interpreter, importing this copy
    of tapcolumn (PYTHONPATH), with `levers` switched on.
    """
    if spec(engine).module:
        raise EngineError(f"{engine}: runs in this process (tapcolumn.segment), not as a command")
    check_driver(engine, driver, levers)
    if driver == "library":
        root = str(Path(__file__).resolve().parent.parent)
        path = os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p)
        flags = [f for lever in levers for f in ("--lever", lever)]
        return [
            "env",
            f"PYTHONPATH={path}",
            "stdbuf",
            "-o0",
            sys.executable,
            "-m",
            spec(engine).driver,
            deck,
            log,
            *flags,
        ]
    binary = find(engine)
    prefix: list[str] = []
    if spec(engine).name == "lammps" and (direct := _lammps_wheel_binary(binary)):
        binary, env = direct
        prefix = ["env", *(f"{k}={v}" for k, v in env.items())]
    return [*prefix, "stdbuf", "-o0", binary, *spec(engine).flags, "-in", deck, "-log", log]
