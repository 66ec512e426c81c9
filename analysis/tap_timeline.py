"""The timeline of one simulated tap, for its animation: time since launch, phase, frame choice.

A tap of intensity Gamma (sqrt(sigma g)) is simulated in the frame of the container: at launch
every disk gets -v0 with v0 = Gamma, the column flies freely for 2 v0/g (the container's ballistic
flight), then the container lands dead (-v0 again) and the column settles.  Times are in
sqrt(sigma/g), engine steps converted with the run's time step ``dt`` from the first step of the
tap (the ``TAPCOLUMN_START`` record of the engine log).  No I/O: ``log_facts`` reads the log's
text.
"""

from __future__ import annotations

import re

import numpy as np
from numpy.typing import ArrayLike, NDArray

# the deck's start record carries dt (decks run with `echo none`); older logs echo `timestep`
_TIMESTEP_RE = re.compile(r"^(?:timestep\s+|TAPCOLUMN_START \d+ dt )(\S+)", re.M)
_START_RE = re.compile(r"^TAPCOLUMN_START (\d+)", re.M)


def log_facts(text: str) -> dict[str, float]:
    """dt (sqrt(sigma/g)) and the first step of the tap, the last of each in an engine log's text.

    A ValueError if either line is missing.
    """
    dt, start = _TIMESTEP_RE.findall(text), _START_RE.findall(text)
    if not dt or not start:
        raise ValueError("no timestep or TAPCOLUMN_START line")
    return {"dt": float(dt[-1]), "start_step": float(start[-1])}


def frame_times(timesteps: ArrayLike, dt: float, start_step: float) -> NDArray[np.float64]:
    """Time since launch, (step - start_step) dt, of each frame (sqrt(sigma/g))."""
    return (np.asarray(timesteps, dtype=float) - start_step) * dt


def flight_time(gamma: float, gravity: float = 1.0) -> float:
    """Duration 2 v0 / g of the free flight after launch at v0 = gamma (sqrt(sigma/g))."""
    return 2.0 * gamma / gravity


def phase(t: float, flight: float) -> str:
    """'at rest' before launch (t < 0), 'flight' until ``flight``, then 'landed, settling'."""
    if t < 0:
        return "at rest"
    return "flight" if t <= flight else "landed, settling"


def subsample(n: int, most: int) -> NDArray[np.int64]:
    """Indices of every k-th of ``n`` frames, k = ceil(n / most), plus the last (settled) frame.

    At most ``most`` + 1 indices, uniform in time except the last step.
    """
    if n < 1 or most < 1:
        raise ValueError(f"subsample(n={n}, most={most}): both must be >= 1")
    stride = max(1, int(np.ceil(n / most)))
    keep = np.arange(0, n, stride)
    return keep if keep[-1] == n - 1 else np.append(keep, n - 1)


def spread_frames(n: int, count: int) -> NDArray[np.int64]:
    """At most ``count`` distinct frame indices evenly spread over 0..n-1, both ends included."""
    return np.unique(np.linspace(0, n - 1, count).round().astype(int))
