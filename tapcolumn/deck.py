"""What a deck is made of: the frozen physics of a scene, and the files and diagnostics of a run.

`DeckPhysics` holds every number of the simulated system (tapcolumn.scene derives it from the
config); `DeckFiles` holds what one engine run reads and writes and what it records besides the
taps. Both engines' templates render from the same pair, so a LIGGGHTS and a LAMMPS deck of one
scene encode the same physics by construction. Units: sigma = 1, g = 1, masses in the config's
unit (material.total_mass), times in sqrt(sigma / g).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

RADIUS = 0.5  # sigma = 1
POUR_SPACING = 1.1  # initial vertical spacing of the loose stack (sigma)
SKIN = 0.1  # neighbour skin (sigma): disks never move more than this between rebuilds here


@dataclass(frozen=True)
class DeckPhysics:
    """The simulated system of one scene under one accuracy preset (no file names)."""

    name: str
    preset: str
    H: float
    N: int
    mu: float
    frictional: bool
    restitution: float
    restitution_input: float  # what the engine is given for the effective restitution above
    youngs: float
    poisson: float
    density: float
    mass: float
    gravity: float
    dt: float
    dt_fraction: float
    collision_time: float
    impact_speed: float
    settle_ke: float
    settle_ke_abs: float
    settle_check_steps: int
    settle_budget: float
    settle_max_checks: int
    sleep_ke_abs: float
    sleep_after_checks: int
    sleep_calm_checks: int
    tap: str
    sine_frequency: float
    wall_mu: float  # friction of disks on the side walls and base (the scene's mu unless set)
    skin: float = SKIN
    box_xlo: float = -0.25
    box_xhi: float = 0.0
    box_yhi: float = 0.0
    pour_positions: tuple[tuple[float, float], ...] = ()
    # how the engine runs the deck (config engine_driver, driver_levers; tapcolumn.engines): not
    # in any deck's text, and with no lever not in any result either
    engine_driver: str = "process"
    driver_levers: tuple[str, ...] = ()

    @property
    def wall_friction_differs(self) -> bool:
        """Walls get their own material type only when their friction is not the disks'."""
        return self.frictional and self.wall_mu != self.mu


@dataclass(frozen=True)
class DeckFiles:
    """What one engine run reads and writes, and the diagnostics it records besides the taps."""

    restart_in: str = ""
    restart_out: str = "final.restart"
    gamma_file: str = "gammas.txt"
    dump_file: str = "settled.dump"
    overlap_file: str = "overlaps.txt"
    first_tap: int = 0
    # record the largest overlap every this many steps (costly; 0 = off)
    monitor_overlap_every: int = 0
    # every disk every movie_every steps of the taps to movie.dump (figures only; 0 = off)
    movie_every: int = 0
    # the state at the end of the first flight to this file, then stop (flight measurements)
    flight_end_dump: str = ""


def template_values(physics: DeckPhysics, files: DeckFiles | None = None) -> dict[str, Any]:
    """The `p` a template renders from: the physics and the run's files in one mapping."""
    values = asdict(physics)
    values["wall_friction_differs"] = physics.wall_friction_differs
    values.update(asdict(files or DeckFiles()))
    return values
