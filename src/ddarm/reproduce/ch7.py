"""Chapter 7: superquadric potentials against FIRAS (Figs. 7.14-7.15).

The thesis moves a two-link arm; here a unit point mass (§7.6.1's second method of end
effector interaction) crosses the same kind of field: a 0.5 × 2 rectangle across the path to a
conical well (k = 1, s = 0.5) 1.5 units behind it, starting 2 units in front, slightly off
the axis. The thesis does not give its obstacle's dimensions; for this one the superquadric
potential needs α ≈ 10 (at α = 7 it still holds an uphill minimum), which is what is run.
"""

from __future__ import annotations

import numpy as np

from ddarm.potentials import Avoidance, ConicalWell, Field, Firas, Obstacle, Rectangle
from ddarm.potentials.minima import local_minima, simulate_point_mass
from ddarm.reproduce.claims import Claim, claim

RECT = Rectangle(centre=(0.0, 0.0), width=0.5, height=2.0)
GOAL = np.array([1.5, 0.0])
START = np.array([-2.0, 0.3])
WELL = ConicalWell(tuple(GOAL), k=1.0, s=0.5)


def firas_field() -> Field:
    return Field((Obstacle(RECT, Firas(A=0.05, r0=1.5), metric="euclidean"),), (WELL,))


def superquadric_field(alpha: float = 10.0) -> Field:
    return Field((Obstacle(RECT, Avoidance(A=0.05), alpha=alpha),), (WELL,))


@claim("firas_trap", "7.14-7.15")
def firas_trap() -> Claim:
    """FIRAS (r0 = 1.5) holds a local minimum uphill of the rectangle that traps the point
    mass; the superquadric avoidance potential, from the same start, lets it reach the goal."""
    minima = local_minima(firas_field(), np.array([-3.0, -3.0]), np.array([3.0, 3.0]), 10)
    uphill = [m for m in minima if m[0] < -RECT.width / 2]
    f_run = simulate_point_mass(firas_field(), START, GOAL, damping=1.0, t_end=120.0)
    s_run = simulate_point_mass(superquadric_field(), START, GOAL, damping=1.0, t_end=120.0)
    ok = bool(uphill) and not f_run.reached and s_run.reached
    return Claim(
        "7.14-7.15",
        "FIRAS traps the arm uphill of the obstacle; the superquadric potential does not",
        "FIRAS r0 = 1.5 settles in a local minimum (7.14); superquadric α = 7 succeeds (7.15)",
        f"FIRAS: uphill minimum at {np.round(uphill[0], 3).tolist() if uphill else None}, stops "
        f"{f_run.final_distance:.2f} from the goal; superquadric α = 10: reaches it "
        f"({s_run.final_distance:.3f})",
        ok,
    )
