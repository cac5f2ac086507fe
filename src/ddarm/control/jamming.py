"""Whitney's quasi-static conditions for a round peg in a round hole (Whitney, "Quasi-static
assembly of compliantly supported rigid parts", 1982): when two-point contact wedges the peg,
when it jams, told from the force and moment that support it.

**The plane of the contact.** The peg's tip is O, its axis n points into the hole, its radius
is r (diameter D = 2r), and it is l deep in the bore. In two-point contact it touches the bore
at the corner of its tip, on one side (B, at r from the axis), and the bore's edge touches its
side l up the axis, on the other (A). The force and moment the arm applies to the peg, reduced
to O, are F_z along n (pushing in), F_x across it toward B, and M about the axis n × x̂; the
quasi-static balance with the walls' normal forces N_A, N_B and their friction μN_A, μN_B
(resisting the motion in) gives::

    N_A = (M + μ r F_x) / l,        N_B = F_x + N_A

and the peg moves in only while F_z exceeds the friction, μ (N_A + N_B). In Whitney's ratios,
f = F_x / F_z, m = M / (r F_z) and λ = l / (μ D)::

    two-point contact:  m + μ f ≥ 0            (N_A ≥ 0; else one-point contact at B)
    it jams when:       m + μ (1 + λ) f ≥ λ    (the friction can hold all of F_z)

The line m + μ(1 + λ) f = λ is one jamming edge of Whitney's parallelogram; with the contacts on
the other sides (x̂ → −x̂, so f → −f and m → −m) its mirror m + μ(1 + λ) f = −λ is the other.
Between them the peg slides in; on or beyond either the applied force is held by friction and
the peg is **jammed**, which a different ratio of F_x and M to F_z (a more compliant support)
would undo:

    jammed:  |m + μ (1 + λ) f| ≥ λ

**Wedging** is geometric: two-point contact at a depth where the line between the two contacts
lies inside both friction cones. The contact forces can then balance each other, with no
applied force at all, and the peg is stuck whatever the arm does. That is possible while the
contacts' lever, l, is shorter than μD: λ < 1. A peg that stalls in two-point contact with λ < 1
is **wedged**.

**Crossing the chamfer.** Before the bore, the peg's corner slides down the chamfer (its face at
α from the axis) while the support's lateral spring K, stretched by how far the chamfer has
moved the peg toward the axis, δ, pulls it back. The corner slides down only while the push
along the face beats friction on it, F_z (cos α − μ sin α) > K δ (sin α + μ cos α)::

    K δ / F_z < cot(α + φ),     tan φ = μ

so a peg misaligned by e crosses into the bore where K e < F_z cot(α + φ)
(:func:`chamfer_crossing_limit_m`), and a stiffer support stops it on the chamfer.

:func:`jamming_ratios` gives f, m, λ from a measured force and moment (the force sensor's
torque channels, :mod:`ddarm.sensing.moment`), and :func:`classify` tells wedged, jammed, or
neither.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: The outcomes of a stall in the bore.
WEDGED, JAMMED, STALLED = "wedged", "jammed", "stalled"


@dataclass(frozen=True)
class JammingRatios:
    """Whitney's ratios at one instant: f = F_x/F_z, m = M/(r F_z), λ = l/(μ D), and F_z [N]."""

    f: float
    m: float
    lam: float
    axial_N: float

    def jam_margin(self, friction: float) -> float:
        """λ − |m + μ (1 + λ) f|: positive between the two jamming lines of Whitney's
        parallelogram (the peg slides in), zero or negative on or beyond one (it jams)."""
        return self.lam - abs(self.m + friction * (1.0 + self.lam) * self.f)


def jamming_ratios(
    force_world_N: np.ndarray,
    moment_world_Nm: np.ndarray,
    axis_world: np.ndarray,
    depth_m: float,
    diameter_m: float,
    friction: float,
) -> JammingRatios:
    """Whitney's ratios from the force and moment (3,) the peg applies on the part at its tip
    (quasi-statically, the arm's on the peg), the hole's axis n (3,) into it, the depth l in
    the bore [m], the peg's diameter D [m] and μ.

    The contact plane is the one the moment turns in: its x̂ = M̂ × n, with M̂ the moment's part
    across n (so that M = m_world · (n × x̂) ≥ 0, and f = F · x̂ is signed), or, where there is
    next to no moment, the lateral force's direction."""
    n = np.asarray(axis_world, dtype=float)
    n = n / np.linalg.norm(n)
    f_world = np.asarray(force_world_N, dtype=float)
    m_world = np.asarray(moment_world_Nm, dtype=float)
    axial = float(f_world @ n)
    lam = depth_m / (friction * diameter_m)
    if axial <= 1e-9:
        return JammingRatios(np.inf, np.inf, lam, axial)
    radius = diameter_m / 2
    m_across = m_world - float(m_world @ n) * n
    lateral = f_world - axial * n
    if float(np.linalg.norm(m_across)) > 1e-3 * radius * axial:
        x_hat = np.cross(m_across, n)
    else:  # next to no moment: the plane the lateral force acts in
        x_hat = lateral
    size = float(np.linalg.norm(x_hat))
    if size < 1e-12:
        return JammingRatios(0.0, 0.0, lam, axial)
    x_hat = x_hat / size
    moment = float(m_world @ np.cross(n, x_hat))
    return JammingRatios(float(lateral @ x_hat) / axial, moment / (radius * axial), lam, axial)


def classify(ratios: JammingRatios, friction: float) -> str:
    """A stall in the bore: :data:`WEDGED` where two-point contact is possible with λ < 1,
    :data:`JAMMED` where the ratios are on or beyond Whitney's jamming line, else
    :data:`STALLED` (the peg stopped for another reason: too little force, creep)."""
    if ratios.lam < 1.0:
        return WEDGED
    if ratios.jam_margin(friction) <= 0.0:
        return JAMMED
    return STALLED


def chamfer_crossing_limit_m(
    lateral_stiffness_N_per_m: float,
    axial_force_N: float,
    chamfer_angle_deg: float,
    friction: float,
) -> float:
    """The largest misalignment [m] a peg pressed with F_z on a support of lateral stiffness K
    crosses a chamfer at α with: F_z cot(α + atan μ) / K (inf for K = 0, 0 where α + atan μ
    reaches 90°: the chamfer cannot move it)."""
    angle = np.radians(chamfer_angle_deg) + np.arctan(friction)
    if angle >= np.pi / 2:
        return 0.0
    if lateral_stiffness_N_per_m <= 0:
        return float("inf")
    return float(axial_force_N / np.tan(angle) / lateral_stiffness_N_per_m)
