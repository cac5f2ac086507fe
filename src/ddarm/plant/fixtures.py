"""Assembly fixtures built into a contact-rendered environment when the model is composed: a
chamfered round hole for a peg (the task a SCARA, a Selective Compliance Assembly Robot Arm, was
built for).

MuJoCo collides convex shapes only, so a hole is a ring of boxes. Around the hole's axis (the
surface body's z axis, its origin at the centre of the hole's mouth, the top face at z = 0) the
fixture has ``segments`` sectors, and in each:

- a **wall**: a box whose inner face is a tangent plane of the bore, a cylinder of diameter D
  (the peg's diameter d plus the diametral clearance), from the hole's floor up to the chamfer;
- a **chamfer**: a box whose inner face is a tangent plane of the cone that widens the mouth by
  the chamfer's width w (radially) at its angle α from the hole's axis, over a height w / tan α;
- a **top**: a box whose top face is the fixture's face at z = 0, from the chamfer's rim out to
  the fixture's edge;

and a **floor** box closes the hole at its depth (the environment file's own geom). The inner
faces form a regular polygon with ``segments`` sides circumscribing the bore's circle: the
clearance is its nominal value at the middle of each face and grows by D/2 (1/cos(π/N) − 1)
at the seams (0.1 % of the radius with the default 48 sectors, 5 µm for a 10 mm hole).

Every box is a geom of the surface body with ``conaffinity="1"``, so the composition makes an
explicit contact pair of each with the tool's colliding geom and calibrates it to the file's
stiffness, damping and friction (:mod:`ddarm.plant.contact`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import mujoco

#: The environment file's custom text that names its fixture.
FIXTURE_TEXT = "ddarm_fixture"
#: The fixtures ddarm builds.
CHAMFERED_HOLE = "chamfered_hole"
FIXTURES = (CHAMFERED_HOLE,)
#: A hole fixture's defaults (custom numerics), by the scenario key
#: (``plant.environment_params``) that overrides each.
HOLE_DEFAULTS = {
    "clearance_m": "ddarm_clearance_m",
    "chamfer_width_m": "ddarm_chamfer_width_m",
    "chamfer_angle_deg": "ddarm_chamfer_angle_deg",
    "hole_depth_m": "ddarm_hole_depth_m",
}
#: The geom names the fixture adds (``hole_wall_3``, ...) and the file's own floor geom.
WALL, CHAMFER, TOP, FLOOR = "hole_wall", "hole_chamfer", "hole_top", "hole_floor"
#: Sectors of the ring.
SEGMENTS = 48
#: The boxes' thickness behind their inner faces [m] and the fixture's outer radius [m].
THICKNESS_M = 0.01
OUTER_RADIUS_M = 0.04


@dataclass(frozen=True)
class Hole:
    """A chamfered round hole: the bore's diameter D [m] (the peg's d plus the diametral
    clearance), its depth [m] below the top face, and the chamfer's radial width w [m] and
    angle α [deg] from the hole's axis (w = 0: a sharp edge)."""

    diameter_m: float
    depth_m: float
    chamfer_width_m: float
    chamfer_angle_deg: float
    segments: int = SEGMENTS

    def __post_init__(self) -> None:
        if not 0 < self.diameter_m < 2 * (OUTER_RADIUS_M - THICKNESS_M):
            largest = 2 * (OUTER_RADIUS_M - THICKNESS_M)
            raise ValueError(
                f"the hole's diameter must be in (0, {largest:g}) m, got {self.diameter_m:g}"
            )
        if not 0 < self.chamfer_angle_deg < 90:
            raise ValueError(
                f"the chamfer's angle must be in (0, 90) deg, got {self.chamfer_angle_deg:g}"
            )
        if self.chamfer_height_m >= self.depth_m:
            raise ValueError(
                f"the chamfer ({self.chamfer_width_m:g} m wide at {self.chamfer_angle_deg:g}°, "
                f"{self.chamfer_height_m:g} m high) must end above the hole's floor "
                f"({self.depth_m:g} m deep)"
            )
        if self.diameter_m / 2 + self.chamfer_width_m >= OUTER_RADIUS_M - 1e-3:
            raise ValueError(
                f"the chamfer's rim must stay within the fixture's {OUTER_RADIUS_M:g} m radius"
            )

    @property
    def chamfer_height_m(self) -> float:
        """The chamfer's depth along the hole's axis [m]: w / tan α."""
        return self.chamfer_width_m / math.tan(math.radians(self.chamfer_angle_deg))

    @property
    def mouth_radius_m(self) -> float:
        """The chamfer's rim radius at the top face [m]."""
        return self.diameter_m / 2 + self.chamfer_width_m


def _quat_about(axis: tuple[float, float, float], angle_rad: float) -> np.ndarray:
    import mujoco  # lazy: mujoco only to build; the listing reads this module's names

    q = np.zeros(4)
    mujoco.mju_axisAngle2Quat(q, np.array(axis, dtype=float), angle_rad)
    return q


def build_hole(body: mujoco.MjsBody, hole: Hole) -> list[str]:
    """Add the hole's walls, chamfers and top faces to ``body`` (the surface body, its origin at
    the centre of the hole's mouth); returns the names of the geoms added."""
    import mujoco  # lazy: mujoco only to build; the listing reads this module's names

    R, w, h_c, t, n = (
        hole.diameter_m / 2,
        hole.chamfer_width_m,
        hole.chamfer_height_m,
        THICKNESS_M,
        hole.segments,
    )
    alpha = math.radians(hole.chamfer_angle_deg)
    face_m = math.hypot(w, h_c)  # the chamfer face's length in a sector's (radial, z) plane
    wall_half_m = (hole.depth_m - h_c) / 2
    rim_m = hole.mouth_radius_m
    names: list[str] = []

    def half_width(radius: float) -> float:
        # a sector's tangential half-width at the outer face of a box whose inner face is at
        # ``radius``, a little over, so that neighbouring boxes overlap (no seam to catch in)
        return (radius + t) * math.tan(math.pi / n) * 1.02

    def box(name: str, size: list[float], phi: float, radial_m: float, z_m: float,
            quat: np.ndarray) -> None:  # fmt: skip
        body.add_geom(
            name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=size,
            pos=[radial_m * math.cos(phi), radial_m * math.sin(phi), z_m], quat=list(quat),
            contype=0, conaffinity=1, rgba=[0.55, 0.55, 0.6, 1],
        )  # fmt: skip
        names.append(name)

    for i in range(n):
        phi = 2 * math.pi * i / n
        q_sector = _quat_about((0, 0, 1), phi)  # local x radial, y tangential, z the axis
        box(f"{WALL}_{i}", [t / 2, half_width(R), wall_half_m], phi, R + t / 2,
            -h_c - wall_half_m, q_sector)  # fmt: skip
        if w > 0:
            # turned about the sector's tangential axis by α, the box's z runs up the face,
            # (w, h_c)/|.|, and its x, the thickness, points out of the hole and down
            q = np.zeros(4)
            mujoco.mju_mulQuat(q, q_sector, _quat_about((0, 1, 0), alpha))
            radial = R + w / 2 + (h_c / face_m) * t / 2
            z = -h_c / 2 - (w / face_m) * t / 2
            box(f"{CHAMFER}_{i}", [t / 2, half_width(R + w), face_m / 2], phi, radial, z, q)
        top_m = OUTER_RADIUS_M - rim_m
        box(f"{TOP}_{i}", [top_m / 2, OUTER_RADIUS_M * math.tan(math.pi / n) * 1.02, t / 2],
            phi, rim_m + top_m / 2, -t / 2, q_sector)  # fmt: skip
    return names
