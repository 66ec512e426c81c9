"""Hertz contact scales: collision time and overlap, for choosing the time step before a run.

LIGGGHTS' own `fix check/timestep/gran` assumes 3D sphere masses; in 2D the disk mass is
pi r^2 rho, so the collision time is computed here from the disk mass the deck really uses.
Units: sigma = 1, g = 1; E in m g / sigma^2 for m the unit of mass of the config.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

# elastic Hertz impact: t_c = C (m*^2 / (R* E*^2 v))^(1/5), C = 2.868 (Johnson, Contact Mechanics)
HERTZ_TIME_CONSTANT = 2.868
STABILITY_FRACTION = 0.2  # velocity Verlet resolves a Hertz impact only with dt <= t_c / 5


@dataclass(frozen=True)
class Contact:
    """Effective mass, radius and modulus of one contact (pair or disk-wall)."""

    m_eff: float
    r_eff: float
    e_eff: float  # E* = E / (2 (1 - nu^2)) for two bodies of the same material


def effective_modulus(youngs: float, poisson: float) -> float:
    return youngs / (2.0 * (1.0 - poisson**2))


def disk_contacts(mass: float, radius: float, youngs: float, poisson: float) -> list[Contact]:
    """The two contacts of the scene: disk-disk and disk-wall (wall of the same material)."""
    e_star = effective_modulus(youngs, poisson)
    return [
        Contact(m_eff=mass / 2.0, r_eff=radius / 2.0, e_eff=e_star),
        Contact(m_eff=mass, r_eff=radius, e_eff=e_star),
    ]


def collision_time(contact: Contact, speed: float) -> float:
    """Duration of an elastic Hertz impact at relative normal speed `speed` (sqrt(sigma g))."""
    speed = max(speed, 1e-12)
    return (
        HERTZ_TIME_CONSTANT * (contact.m_eff**2 / (contact.r_eff * contact.e_eff**2 * speed)) ** 0.2
    )


def max_impact_overlap(contact: Contact, speed: float) -> float:
    """Largest overlap of an elastic Hertz impact at `speed` (sigma).

    (15 m* v^2 / (16 E* sqrt(R*)))^(2/5).
    """
    return (
        15.0 * contact.m_eff * speed**2 / (16.0 * contact.e_eff * math.sqrt(contact.r_eff))
    ) ** 0.4


def static_overlap(contact: Contact, force: float) -> float:
    """Overlap under a static normal force (sigma): (3 F / (4 E* sqrt(R*)))^(2/3)."""
    return (3.0 * force / (4.0 * contact.e_eff * math.sqrt(contact.r_eff))) ** (2.0 / 3.0)


def shortest_collision_time(mass: float, youngs: float, poisson: float, speed: float) -> float:
    return min(collision_time(c, speed) for c in disk_contacts(mass, 0.5, youngs, poisson))


def largest_impact_speed(gamma_max: float, gravity: float = 1.0) -> float:
    """Conservative bound on impact speeds in a kick tap of intensity gamma_max.

    In the container frame a disk drifting up at most at gamma_max gets -gamma_max at landing;
    the extra 1 covers free fall of a few sigma under g.
    """
    return 2.0 * gamma_max + math.sqrt(2.0 * gravity * 0.5) + 1.0
