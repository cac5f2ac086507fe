"""MuJoCo's soft contact made a calibrated spring-damper: the mapping from a surface's physical
stiffness k_e [N/m] and damping c_e [N·s/m] to the contact pair's ``solref`` and ``solimp``,
and back.

One contact row (the normal of a contact between the tool tip and the surface) obeys
(MuJoCo's computation chapter, "soft constraints")::

    f = (a_ref − J a₀) / (R + A),     a_ref = −B v − K d r,     R = Â (1 − d) / d

with r the penetration (negative inside), v its rate, a₀ the unconstrained acceleration, A =
J M⁻¹ Jᵀ the row's true inverse inertia, Â MuJoCo's approximation of it (``efc_diagApprox``:
for a contact, the two bodies' ``body_invweight0``, fixed when the model compiles), and d the
impedance (``solimp``). ``solref``'s direct form (both entries negative, ``−k``, ``−b``) sets
K = k / d_max² and B = b / d_max. With the impedance fixed (d_min = d_max = d, so that it does
not depend on depth), that gives::

    f = −m* (k r + b v) − d m* J a₀,     m* = 1 / (Â (1 − d) + d A)

a spring k_e = m* k and a damper c_e = m* b, and a share d of a rigid constraint (the last
term). ddarm renders with d = :data:`IMPEDANCE`, small, so that the rigid share is negligible and
m* is MuJoCo's approximated mass of the tool, m* ≈ 1 / Â: a number fixed at compile time, the
same in every posture, which is why the calibration is exact where the arm moves. (With
MuJoCo's default d ≈ 0.9-0.95 the rigid share dominates and the stiffness a controller meets
depends on the arm's posture through A.)

Friction (condim 3) uses the elliptic cone, whose friction rows have their own reference
(``solreffriction``, a damping only) and whose impedance ``impratio`` times the normal's. Below
the cone the soft friction is a viscous slope, f_t ≈ c_f v (c_f = b_f m* impratio), so that under
a tangential load below μ f_n the tool still slips: MuJoCo's creep, v ≈ f_t / c_f. Two limits
set c_f = :data:`FRICTION_SLOPE_N_S_PER_M`:

- the friction rows act explicitly in the velocity: a slope much over 2 m* / h (h the physics
  step) chatters instead of holding (measured: a steeper slope creeps no slower);
- while sliding, the cone's middle zone projects the unbounded viscous force back onto the
  cone, which raises the normal force above the spring's by about μ c_f v / impratio: a large
  :data:`IMPRATIO` keeps that share small (0.4 % at 0.1 m/s), so the normal force stays the
  calibrated spring's while the tool slides.

docs/guide/contact.md gives the measurements.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

#: The contact rows' impedance d (solimp's d_min = d_max): small, so that the contact is a
#: spring-damper (a share d of it is a rigid constraint) and its mass MuJoCo's fixed one.
IMPEDANCE = 1e-3
#: solimp's width, mid and power (unused with d_min = d_max: the impedance does not depend on
#: the penetration)
SOLIMP_SHAPE = (0.001, 0.5, 2.0)
#: The friction's viscous slope below the cone [N·s/m]: the creep under a tangential load f_t
#: below μ f_n is about f_t / this.
FRICTION_SLOPE_N_S_PER_M = 2000.0
#: MuJoCo's impratio: the friction rows' impedance over the normal's (elliptic cones); large,
#: so that sliding does not raise the normal force (module docstring).
IMPRATIO = 1000.0
#: Torsional and rolling friction of a condim 6 pair, as a length [m] (a 1 mm patch) times μ.
TORSION_LENGTH_M = 1e-3


@dataclass(frozen=True)
class Rendering:
    """What a contact pair renders: k_e, c_e along its normal, friction μ, and m*."""

    stiffness_N_per_m: float
    damping_Ns_per_m: float
    friction: float
    mass_kg: float  # m*, the mass that maps solref to N/m (module docstring)
    impedance: float  # d


def contact_mass_kg(
    model: mujoco.MjModel,
    body: int,
    impedance: float = IMPEDANCE,
    true_inverse_inertia: float | None = None,
) -> float:
    """m* of a contact between ``body`` and the fixed world: 1 / (Â (1 − d) + d A), with Â
    MuJoCo's ``body_invweight0`` of the body (translation) and A the row's true inverse
    inertia (Â where not given; the difference weighs d)."""
    a_hat = float(model.body_invweight0[body, 0])
    a = a_hat if true_inverse_inertia is None else float(true_inverse_inertia)
    return 1.0 / (a_hat * (1.0 - impedance) + impedance * a)


def solref_for(stiffness_N_per_m: float, damping_Ns_per_m: float, mass_kg: float) -> np.ndarray:
    """``solref``'s direct form (−k, −b) that renders k_e, c_e on a contact of mass m*."""
    return np.array([-stiffness_N_per_m / mass_kg, -damping_Ns_per_m / mass_kg])


def calibrate(
    model: mujoco.MjModel,
    pairs: list[int],
    body: int,
    stiffness_N_per_m: float,
    damping_Ns_per_m: float,
) -> float:
    """Set the solref, solimp and solreffriction of contact pairs ``pairs`` (between ``body``,
    the tool, and fixed geometry) to render k_e and c_e; returns m*."""
    mass = contact_mass_kg(model, body)
    for p in pairs:
        model.pair_solref[p] = solref_for(stiffness_N_per_m, damping_Ns_per_m, mass)
        model.pair_solimp[p] = (IMPEDANCE, IMPEDANCE, *SOLIMP_SHAPE)
        damping = FRICTION_SLOPE_N_S_PER_M / (mass * float(model.opt.impratio))
        model.pair_solreffriction[p] = (0.0, -damping)
    return mass


def rendered(model: mujoco.MjModel, pair: int, body: int) -> Rendering:
    """What contact pair ``pair`` (``body`` against fixed geometry) renders: k_e and c_e read
    back from its solref and solimp (the inverse of :func:`calibrate`, for any pair whose
    solref is in the direct form and whose impedance is fixed)."""
    solref = model.pair_solref[pair]
    solimp = model.pair_solimp[pair]
    d = float(np.clip(solimp[1], mujoco.mjMINIMP, mujoco.mjMAXIMP))
    if solref[0] >= 0 or solref[1] > 0:
        raise ValueError("the pair's solref is a time constant and damping ratio, not the "
                         "direct form (−k, −b) that renders N/m")  # fmt: skip
    mass = contact_mass_kg(model, body, d)
    return Rendering(-float(solref[0]) * mass, -float(solref[1]) * mass,
                     float(model.pair_friction[pair, 0]), mass, d)  # fmt: skip


def depth_dependent(solimp: np.ndarray) -> bool:
    """Whether a ``solimp`` makes the contact's stiffness depend on its depth: d_min ≠ d_max
    with a width over which it changes."""
    return bool(abs(solimp[0] - solimp[1]) > 1e-12 and solimp[2] > 0)
