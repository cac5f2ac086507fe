"""Motion through free space under artificial potentials (thesis §7.6.1, §7.7): the tool is
pushed by f = −∇U(x) − D ẋ of a field of superquadric obstacles and a well around the goal."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from pydantic import ConfigDict

from ddarm.control.controller import Command, Controller, Mode, vector3
from ddarm.control.gains import check_positive, check_range
from ddarm.control.position import PositionGains, PositionLaw
from ddarm.reference import ReferenceSample
from ddarm.sensing import Observation

if TYPE_CHECKING:
    from ddarm.potentials import Field, Obstacle


@dataclass(frozen=True)
class ObstacleSpec:
    """One obstacle of the field: a 3D shape (``box``, ``wedge``, ``pyramid``, ``cone``,
    ``ellipsoid``) or a 2D one acting in the horizontal plane (``rectangle``, ``trapezoid``,
    ``triangle``: a prism along z, as in the DD Arm II experiments of §7.7), with its
    dimensions [m], centre [m] (x, y for a 2D shape), orientation [rad] (x-y-z Euler angles;
    a 2D shape uses the z angle), energy (``avoidance``, ``approach`` or ``firas``), A [J]
    and α."""

    __pydantic_config__ = ConfigDict(extra="forbid")

    shape: str
    centre: tuple[float, ...]
    dimensions: dict[str, Any]
    orientation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    energy: str = "avoidance"
    A: float = 0.1
    alpha: float = 7.0
    r0: float = 1.5

    def __post_init__(self) -> None:
        if self.shape not in _SHAPES:
            raise ValueError(f"shape must be one of {', '.join(_SHAPES)}, got {self.shape!r}")
        from ddarm.potentials.energies import ENERGIES

        if self.energy not in ENERGIES:
            raise ValueError(f"energy must be avoidance, approach or firas, got {self.energy!r}")
        check_positive("alpha", self.alpha, 100.0)
        check_range("A", self.A, 0.0, 1e4)
        dim = 2 if self.shape in _SHAPES_2D else 3
        if len(self.centre) != dim:
            raise ValueError(f"centre of a {self.shape} needs {dim} values, got {self.centre}")

    @property
    def planar(self) -> bool:
        return self.shape in _SHAPES_2D


_SHAPES_3D = ("box", "wedge", "pyramid", "cone", "ellipsoid")
_SHAPES_2D = ("rectangle", "trapezoid", "triangle")
_SHAPES = _SHAPES_3D + _SHAPES_2D


@dataclass(frozen=True)
class PotentialFieldGains:
    """A conical (or quadratic) well, obstacles, and damping. The well's centre is
    ``goal_world_m`` where given, else the reference position; ``well = "none"`` is
    teleoperation: the damping then tracks the reference velocity (the operator's command),
    f = D (ẋ_ref − ẋ) − ∇U_obstacles in x and y, with z held at the reference by the
    position gains."""

    __pydantic_config__ = ConfigDict(extra="forbid")

    well: str = "conical"
    goal_world_m: tuple[float, float, float] | None = None
    well_k_N_per_m: float = 150.0
    well_s_m: float = 0.1
    damping_Ns_per_m: tuple[float, float, float] = (150.0, 150.0, 150.0)
    max_force_N: float = 60.0
    obstacles: tuple[ObstacleSpec, ...] = ()
    position: PositionGains = field(default_factory=PositionGains)

    def __post_init__(self) -> None:
        if self.well not in ("conical", "quadratic", "none"):
            raise ValueError(f"well must be conical, quadratic or none, got {self.well!r}")
        check_positive("well_k_N_per_m", self.well_k_N_per_m, 1e5)
        check_positive("well_s_m", self.well_s_m, 10.0)
        vector3(self.damping_Ns_per_m, "damping_Ns_per_m")
        check_positive("max_force_N", self.max_force_N, 1e4)


class PotentialFieldController(Controller):
    """f = −∇U(x) − D ẋ [N], U = U_well(x − x_ref) + Σ U_obstacle(K(x)) (eqs. 7.8, 7.31, 7.32),
    limited to ``max_force_N``; τ = J_vᵀ f + τ_wrist + g, the wrist held in joint space.

    The well's centre is the scenario's reference position, so a path moves the goal. The
    thesis' DD Arm II experiments used a conical well k = 150 N/m, s = 0.1 m and damping
    150 N·s/m (§7.7).
    """

    law = "potential_field"
    description = "artificial potentials: a well at the reference plus superquadric obstacles"
    mode = Mode.POSITION
    Gains = PotentialFieldGains

    def __init__(self, gains: PotentialFieldGains | None = None, period_s: float = 1 / 300) -> None:
        self.gains = g = gains or PotentialFieldGains()
        self._position = PositionLaw(g.position)

        self.field = obstacle_field([o for o in g.obstacles if not o.planar])
        self.field_xy = obstacle_field([o for o in g.obstacles if o.planar])
        self._damping = np.array(g.damping_Ns_per_m)
        self._goal = None if g.goal_world_m is None else np.array(g.goal_world_m)
        self._teleoperated = g.well == "none"

    def _well_force(self, dx: np.ndarray) -> np.ndarray:
        g = self.gains
        r = float(np.sqrt(dx.dot(dx)))
        if g.well == "quadratic" or r < g.well_s_m:
            k = g.well_k_N_per_m if g.well == "quadratic" else 2.0 * g.well_k_N_per_m
            return -k * dx
        return -2.0 * g.well_k_N_per_m * g.well_s_m * dx / r

    def compute(self, obs: Observation, ref: ReferenceSample) -> Command:
        x = obs.x_tool_world_m
        f_pos, tau = self._position(obs, ref)  # the PD force, and the wrist's torques
        if self._teleoperated:
            f = self._damping * (ref.xd_world_m_s - obs.xd_tool_world_m_s)
            f[2] = f_pos[2]  # the horizontal plane is held: z follows the reference by PD
        else:
            goal = ref.x_world_m if self._goal is None else self._goal
            f = self._well_force(x - goal) - self._damping * obs.xd_tool_world_m_s
        if self.field.obstacles:
            f += self.field.force(x[None, :])[0]
        if self.field_xy.obstacles:
            f[:2] += self.field_xy.force(x[None, :2])[0]
        norm = float(np.sqrt(f.dot(f)))
        if norm > self.gains.max_force_N:
            f *= self.gains.max_force_N / norm
        return Command(f, tau)


def build_obstacle(o: ObstacleSpec) -> Obstacle:
    """The potentials library's obstacle for one spec (a 2D shape in the horizontal plane)."""
    from ddarm import potentials as pot
    from ddarm.potentials.energies import make_energy

    kinds: dict[str, Any] = {
        "box": pot.Box,
        "wedge": pot.Wedge,
        "pyramid": pot.Pyramid,
        "cone": pot.Cone,
        "ellipsoid": pot.Ellipsoid,
        "rectangle": pot.Rectangle,
        "trapezoid": pot.Trapezoid,
        "triangle": pot.Triangle,
    }
    orientation = o.orientation[2] if o.planar else o.orientation
    shape = kinds[o.shape](centre=o.centre, orientation=orientation, **o.dimensions)
    return pot.Obstacle(shape, make_energy(o.energy, o.A, o.r0), alpha=o.alpha)


def obstacle_field(specs: Sequence[ObstacleSpec]) -> Field:
    """A field of the specs' obstacles, no well."""
    from ddarm.potentials import Field

    return Field(tuple(build_obstacle(o) for o in specs))
