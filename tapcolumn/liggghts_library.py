"""A thin ctypes binding of Debian's libliggghts.so.3 (LIGGGHTS 3.8, the LAMMPS-2013 C library API).

Only what the in-process driver (tapcolumn.liggghts_driver) uses. Debian ships no header: the
prototypes are those of LIGGGHTS 3.8's src/library.h. Every call runs in this process, so an
engine error (`ERROR: ...` then exit) or a crash ends this process: run it as the engine's child
process (the driver), never inside the runner.
"""

from __future__ import annotations

import ctypes
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from tapcolumn.engines import ENGINES
from tapcolumn.errors import EngineError

LIBRARY = Path(ENGINES["liggghts"].library)
PACKAGE = ENGINES["liggghts"].library_package  # ships LIBRARY; a dependency of `liggghts`

_c = ctypes.c_void_p
_PROTOTYPES: dict[str, tuple[object, list[object]]] = {
    # void lammps_open_no_mpi(int, char **, void **)
    "lammps_open_no_mpi": (
        None,
        [ctypes.c_int, ctypes.POINTER(ctypes.c_char_p), ctypes.POINTER(_c)],
    ),
    "lammps_close": (None, [_c]),
    "lammps_file": (None, [_c, ctypes.c_char_p]),
    # returns the command's name, or NULL for a blank line or one skipped while scanning for a label
    "lammps_command": (ctypes.c_char_p, [_c, ctypes.c_char_p]),
    "lammps_free": (None, [_c]),
    "lammps_extract_global": (_c, [_c, ctypes.c_char_p]),
    "lammps_extract_atom": (_c, [_c, ctypes.c_char_p]),
    "lammps_extract_compute": (_c, [_c, ctypes.c_char_p, ctypes.c_int, ctypes.c_int]),
    "lammps_extract_variable": (_c, [_c, ctypes.c_char_p, ctypes.c_char_p]),
    "lammps_get_natoms": (ctypes.c_int, [_c]),
    # void lammps_gather_atoms(void *, char *name, int type, int count, void *data), type 1 = double
    "lammps_gather_atoms": (None, [_c, ctypes.c_char_p, ctypes.c_int, ctypes.c_int, _c]),
    "lammps_scatter_atoms": (None, [_c, ctypes.c_char_p, ctypes.c_int, ctypes.c_int, _c]),
}


def load(path: Path = LIBRARY) -> ctypes.CDLL:
    """The library with its prototypes set; EngineError naming the file and package if missing."""
    if not path.is_file():
        raise EngineError(
            f"{path}: LIGGGHTS library not found (install the Debian package {PACKAGE})"
        )
    # RTLD_GLOBAL: Open MPI, which the library links, loads its own plugins that need its symbols
    lib = ctypes.CDLL(str(path), mode=os.RTLD_NOW | ctypes.RTLD_GLOBAL)
    for name, (restype, argtypes) in _PROTOTYPES.items():
        try:
            fn = getattr(lib, name)
        except AttributeError:
            raise EngineError(
                f"{path}: has no function {name} (not LIGGGHTS 3.8's library?)"
            ) from None
        fn.restype = restype
        fn.argtypes = argtypes
    return lib


class Liggghts:
    """One LIGGGHTS instance of this process, opened with command-line `args` (as `liggghts`'s)."""

    def __init__(self, args: Sequence[str], path: Path = LIBRARY) -> None:
        self.lib = load(path)
        argv = [b"liggghts", *(a.encode() for a in args)]
        self._argv = (ctypes.c_char_p * len(argv))(*argv)  # kept alive: LAMMPS keeps pointers
        handle = _c()
        self.lib.lammps_open_no_mpi(len(argv), self._argv, ctypes.byref(handle))
        if not handle.value:
            raise EngineError(f"{path}: lammps_open_no_mpi returned no instance")
        self.handle = handle

    def close(self) -> None:
        if self.handle:
            self.lib.lammps_close(self.handle)
            self.handle = _c()

    def file(self, path: str) -> None:
        """Run a whole input file as `-in` does (its label/jump loops included)."""
        self.lib.lammps_file(self.handle, path.encode())

    def command(self, line: str) -> str | None:
        """Run one input line; the command's name, or None when it was blank or skipped."""
        name = self.lib.lammps_command(self.handle, line.encode())
        return None if name is None else name.decode()

    def _global(self, name: str, ctype: type) -> ctypes._Pointer:  # type: ignore[type-arg]
        ptr = self.lib.lammps_extract_global(self.handle, name.encode())
        if not ptr:
            raise EngineError(f"LIGGGHTS library: no global {name!r}")
        return ctypes.cast(ptr, ctypes.POINTER(ctype))

    @property
    def step(self) -> int:
        """update->ntimestep (bigint)."""
        return int(self._global("ntimestep", ctypes.c_int64)[0])

    @step.setter
    def step(self, value: int) -> None:
        self._global("ntimestep", ctypes.c_int64)[0] = value

    @property
    def dt(self) -> float:
        return float(self._global("dt", ctypes.c_double)[0])

    @property
    def atime(self) -> float:
        """update->atime: the simulated time at update->atimestep (`time` in variables)."""
        return float(self._global("atime", ctypes.c_double)[0])

    @property
    def natoms(self) -> int:
        return int(self.lib.lammps_get_natoms(self.handle))

    def gather(self, name: str, count: int) -> np.ndarray:
        """Per-atom doubles `name` (x, v, omega, ...) ordered by atom id, shape (natoms, count)."""
        out = np.zeros((self.natoms, count), dtype=np.float64)
        self.lib.lammps_gather_atoms(self.handle, name.encode(), 1, count, out.ctypes.data)
        return out

    def scatter(self, name: str, values: np.ndarray) -> None:
        """Set per-atom doubles `name` from an array ordered by atom id, shape (natoms, count)."""
        data = np.ascontiguousarray(values, dtype=np.float64)
        count = data.shape[1]
        self.lib.lammps_scatter_atoms(self.handle, name.encode(), 1, count, data.ctypes.data)

    def variable(self, name: str) -> float:
        """An equal-style variable evaluated now."""
        ptr = self.lib.lammps_extract_variable(self.handle, name.encode(), None)
        if not ptr:
            raise EngineError(f"LIGGGHTS library: no equal-style variable {name!r}")
        value = float(ctypes.cast(ptr, ctypes.POINTER(ctypes.c_double))[0])
        self.lib.lammps_free(ptr)
        return value
