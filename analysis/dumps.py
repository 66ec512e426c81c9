"""Read settled-state dumps written by the engines (LAMMPS dump custom: id type x y z vx vy radius).

MDAnalysis reads the frames; two of its habits matter here. It shifts coordinates so the box's
lower corner is the origin, so the box lower bounds are added back; and it stores positions as
float32 (about 1e-6 sigma at column heights of 10-100, far below the 1e-3 gap tolerance).
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from analysis.errors import DumpError


@dataclass(frozen=True)
class Frame:
    timestep: int
    ids: NDArray[np.int64]
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    vx: NDArray[np.float64]
    vy: NDArray[np.float64]
    radius: NDArray[np.float64]


def _box_lower_bounds(path: Path) -> list[tuple[float, float]]:
    """Lower x and y box bounds of every frame, read from the headers (MDAnalysis drops them)."""
    lows: list[tuple[float, float]] = []
    with open(path) as fh:
        for line in fh:
            if line.startswith("ITEM: BOX BOUNDS"):
                xlo = float(next(fh).split()[0])
                ylo = float(next(fh).split()[0])
                lows.append((xlo, ylo))
    return lows


def _quiet(trajectory):  # noqa: ANN001, ANN202
    """Iterate frames without MDAnalysis' per-frame 'no dt information' warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield from trajectory


def read_frames(path: str | Path, n_atoms: int | None = None) -> Iterator[Frame]:
    """Yield every frame of a dump; DumpError names the file if it is missing or malformed."""
    import MDAnalysis as mda

    path = Path(path)
    if not path.is_file() or path.stat().st_size == 0:
        raise DumpError(f"{path}: dump file is missing or empty")
    try:
        lows = _box_lower_bounds(path)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "no dt information": our frames are taps, not times
            u = mda.Universe(
                str(path),
                format="LAMMPSDUMP",
                topology_format="LAMMPSDUMP",
                additional_columns=["vx", "vy", "radius"],
            )
        if n_atoms is not None and len(u.atoms) != n_atoms:
            raise DumpError(f"{path}: has {len(u.atoms)} disks, expected {n_atoms}")
        if len(u.trajectory) != len(lows):
            raise DumpError(f"{path}: {len(lows)} frame headers but {len(u.trajectory)} frames")
        ids = u.atoms.ids.astype(np.int64)
        for ts, (xlo, ylo) in zip(_quiet(u.trajectory), lows, strict=True):
            pos = ts.positions.astype(np.float64)
            data = ts.data
            frame = Frame(
                timestep=int(ts.data.get("step", ts.frame)),
                ids=ids,
                x=pos[:, 0] + xlo,
                y=pos[:, 1] + ylo,
                vx=np.asarray(data["vx"], dtype=np.float64),
                vy=np.asarray(data["vy"], dtype=np.float64),
                radius=np.asarray(data["radius"], dtype=np.float64),
            )
            if not (np.isfinite(frame.x).all() and np.isfinite(frame.y).all()):
                raise DumpError(f"{path}: frame {ts.frame} has non-finite positions")
            yield frame
    except DumpError:
        raise
    except Exception as exc:  # MDAnalysis raises many types on a damaged file
        raise DumpError(
            f"{path}: malformed dump ({type(exc).__name__}: {exc})".splitlines()[0]
        ) from None
