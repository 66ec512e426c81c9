"""What an engine segment will cost, so a cluster job asks for the time and memory it needs.

The cost of a tap is the measured engine CPU time of docs/accuracy.md's engine-speed table
(`make bench`, H = 1.846, N = 24): seconds per tap at Gamma = 1, 5 and 20 for the three preset
stiffnesses, frictional and frictionless. Between those points the cost is interpolated linearly
in Gamma (above 20 extended with the last slope: the flight's steps grow linearly in Gamma) and
in log E (log-log extended beyond the table's stiffnesses), and scaled to the column size as
measured by `cost_vs_n` (frictional N^0.99, frictionless N^1.57) and to the time step (steps are
proportional to 1 / dt_fraction). A segment's cost is the sum over its scheduled taps.

The table's taps were stepped at the config's ceiling time step (`time_step: ceiling`, the
default). Under `time_step: segment` a deck segment steps at the dt of its own largest Gamma
(tapcolumn.scene.time_step_gamma), and a tap's steps, flight and settling alike (the settle
budget and checks are in time units), scale as 1 / dt: each of the segment's taps costs
dt_ceiling / dt_segment of the table's (0.62 at Gamma = 1, 0.78 at Gamma = 5 under Gamma_max =
20; measured 0.67 and 0.84 of the CPU per tap in data/benchmarks/time_step_lever.csv, the rest
within RUNTIME_MARGIN).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from tapcolumn import contact, protocol
from tapcolumn.deck import RADIUS
from tapcolumn.scene import gamma_ceiling, time_step_gamma

# docs/accuracy.md, "Engine speed": CPU seconds per tap (tests/test_resources.py checks these
# against the document, so the two cannot drift apart)
SPEED_GAMMAS = (1.0, 5.0, 20.0)
SPEED_YOUNGS = (1.0e7, 1.0e8, 4.0e8)  # fast, standard, accurate
SPEED_DT_FRACTION = 0.05
SPEED_N = 24
SPEED_TABLE = {
    # frictional (mu = 0.5): rows fast, standard, accurate; columns Gamma = 1, 5, 20
    True: ((0.14, 0.42, 1.26), (0.24, 0.72, 2.66), (0.33, 1.18, 4.01)),
    # frictionless (mu = 1e-5)
    False: ((0.47, 0.66, 1.07), (0.53, 0.98, 1.92), (0.62, 1.13, 3.36)),
}
SIZE_EXPONENT = {True: 0.99, False: 1.57}  # docs/accuracy.md, "Cost vs column size"

# A job's wall time beyond its engine CPU time: queue-side start, Python and Snakemake start-up,
# the engine's start-up and deck parsing (0.1-0.4 s), parsing the rows at the end.
STARTUP_SECONDS = 120.0
# The table was measured on a quiet machine (cpu/wall 0.7-0.98); a loaded or slower node, and
# the jittered taps, cost more: ask for this multiple of the predicted engine time.
RUNTIME_MARGIN = 1.5
# Measured peak RSS of one engine run by `tapcolumn tap` (Python, pandas, pyarrow, the engine,
# the parsed rows), H = 1.846, N = 24: 184 MB for 10 taps, 191 MB for 200, i.e. ~1.5 KB per disk
# per tap. Asked: about twice the start-up footprint (a cgroup also counts the page cache of the
# files the job writes) plus 2 KB per disk per tap.
BASE_MEM_MB = 400.0
MEM_BYTES_PER_DISK_TAP = 2000.0
# time_step segment: a segment's dt is chosen for its largest jittered tap, Gamma (1 + eps xi),
# which depends on the chain's instance; a job is sized for every instance at once by the
# nominal largest Gamma x (1 + JITTER_SIGMAS eps): xi > 5 in 0.03 % of 1040-tap segments (xi > 4
# in 3 %), and past the bound dt shrinks only as the impact speed^(-1/5)
JITTER_SIGMAS = 5.0


def _interp_gamma(costs: Sequence[float], gamma: np.ndarray) -> np.ndarray:
    g = np.asarray(gamma, dtype=float)
    inside = np.interp(g, SPEED_GAMMAS, costs)
    slope = (costs[-1] - costs[-2]) / (SPEED_GAMMAS[-1] - SPEED_GAMMAS[-2])
    return np.where(g > SPEED_GAMMAS[-1], costs[-1] + slope * (g - SPEED_GAMMAS[-1]), inside)


def tap_seconds(
    gamma: float | np.ndarray,
    *,
    youngs_modulus: float,
    frictional: bool,
    n_disks: int = SPEED_N,
    dt_fraction: float = SPEED_DT_FRACTION,
) -> np.ndarray:
    """Predicted engine CPU seconds of a tap (or of each tap of an array of Gamma values)."""
    rows = np.array([_interp_gamma(r, gamma) for r in SPEED_TABLE[bool(frictional)]])
    log_e = np.log(SPEED_YOUNGS)
    x = math.log(youngs_modulus)
    log_rows = np.log(rows)
    # log-log in E between the measured stiffnesses, extended with the end segments' slopes
    i = 0 if x < log_e[1] else 1
    frac = (x - log_e[i]) / (log_e[i + 1] - log_e[i])
    cost = np.exp(log_rows[i] + frac * (log_rows[i + 1] - log_rows[i]))
    size = (n_disks / SPEED_N) ** SIZE_EXPONENT[bool(frictional)]
    return cost * size * (SPEED_DT_FRACTION / dt_fraction)


def time_step_factor(
    gamma_segment: float,
    gamma_ceiling: float,
    *,
    mass: float,
    youngs_modulus: float,
    poisson: float,
    gravity: float,
) -> float:
    """dt_ceiling / dt_segment: the time steps that tapcolumn.scene.deck_physics chooses (a
    fraction of the Hertz collision time at the largest impact speed) for the config's ceiling
    Gamma and for the segment's, i.e. the segment's steps per tap over the ceiling's."""

    def collision_time(gamma: float) -> float:
        speed = contact.largest_impact_speed(gamma, gravity)
        return contact.shortest_collision_time(mass, youngs_modulus, poisson, speed)

    return collision_time(gamma_ceiling) / collision_time(gamma_segment)


class SegmentCosts:
    """Predicted engine seconds of every segment of a study; each chain's schedule built once."""

    def __init__(self, config: dict[str, Any]) -> None:
        self.config = config
        self.per_job = config["protocol"]["taps_per_job"]
        self._cumulative: dict[tuple[str, str], np.ndarray] = {}
        self.scenes = {s["name"]: s for s in config["scenes"]}

    def tap_costs(self, scene: str, kind: str) -> np.ndarray:
        """Predicted seconds of each tap of a chain of (scene, kind), in tap order."""
        return np.diff(self.cumulative(scene, kind))

    def cumulative(self, scene: str, kind: str) -> np.ndarray:
        """0, then the predicted seconds of the chain's first 1, 2, ... taps."""
        key = (scene, kind)
        if key not in self._cumulative:
            if scene not in self.scenes:
                raise ValueError(f"scene {scene!r} is not a scene of the config")
            sc = self.scenes[scene]
            preset = self.config["presets"][self.config["preset"]]
            gammas = protocol.schedule(kind, self.config).gamma_nominal.to_numpy()
            # nominal Gamma: the jitter (Gamma (1 + eps xi), xi ~ N(0, 1)) averages out over a
            # segment's taps, the cost being nearly linear in Gamma
            costs = tap_seconds(
                gammas,
                youngs_modulus=preset["youngs_modulus"],
                frictional=sc["frictional"],
                n_disks=sc["N"],
                dt_fraction=preset["dt_fraction"],
            )
            if self.segment_time_step:
                costs = costs * self.time_step_factors(sc, preset, gammas)
            self._cumulative[key] = np.concatenate([[0.0], np.cumsum(costs)])
        return self._cumulative[key]

    @property
    def segment_time_step(self) -> bool:
        """True when each deck segment steps at the dt of its own Gamma (box2d has its own dt)."""
        return (
            self.config.get("time_step", "ceiling") == "segment"
            and self.config.get("engine", "liggghts") != "box2d"
        )

    def time_step_factors(
        self, sc: dict[str, Any], preset: dict[str, Any], gammas: np.ndarray
    ) -> np.ndarray:
        """Per tap of a chain, dt_ceiling / dt of the segment it is in (time_step segment)."""
        material = self.config["material"]
        eps = float(sc.get("gamma_jitter", 0.0))
        ceiling = gamma_ceiling(self.config)
        factors = np.ones(len(gammas))
        for lo in range(0, len(gammas), self.per_job):
            top = float(np.max(gammas[lo : lo + self.per_job])) * (1.0 + JITTER_SIGMAS * eps)
            factors[lo : lo + self.per_job] = time_step_factor(
                time_step_gamma(self.config, [top]),
                ceiling,
                mass=sc["density"] * math.pi * RADIUS**2,
                youngs_modulus=preset["youngs_modulus"],
                poisson=material["poisson_ratio"],
                gravity=material["gravity"],
            )
        return factors

    def n_taps(self, scene: str, kind: str, segment: int) -> int:
        total = len(self.cumulative(scene, kind)) - 1
        return max(0, min(total, (segment + 1) * self.per_job) - segment * self.per_job)

    def seconds(self, scene: str, kind: str, segment: int) -> float:
        """Predicted engine CPU seconds of one segment."""
        cum = self.cumulative(scene, kind)
        lo = min(segment * self.per_job, len(cum) - 1)
        hi = min((segment + 1) * self.per_job, len(cum) - 1)
        return float(cum[hi] - cum[lo])

    def runtime_minutes(self, scene: str, kind: str, segment: int, attempt: int = 1) -> int:
        """Wall time to request (sbatch --time): margin x predicted + start-up, x attempt."""
        seconds = STARTUP_SECONDS + RUNTIME_MARGIN * self.seconds(scene, kind, segment)
        return attempt * max(1, math.ceil(seconds / 60.0))

    def mem_mb(self, scene: str, kind: str, segment: int, attempt: int = 1) -> int:
        """Memory to request (sbatch --mem): start-up footprint plus the rows, +50 % per retry."""
        disk_taps = self.n_taps(scene, kind, segment) * self.scenes[scene]["N"]
        mb = BASE_MEM_MB + MEM_BYTES_PER_DISK_TAP * disk_taps / 1e6
        return math.ceil(mb * (1.0 + 0.5 * (attempt - 1)))
