"""Motion through free space under artificial potentials (thesis §7.6.1, §7.7): the tool is
pushed by f = −∇U(x) − D ẋ of a field of superquadric obstacles and a well around the goal."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pydantic import ConfigDict

from ddarm.control.controller import Command, Controller, Mode, vector3
from ddarm.control.gains import check_positive, check_range
from ddarm.control.position import PositionGains, PositionLaw
from ddarm.reference import ReferenceSample
from ddarm.sensing import Observation


@dataclass(frozen=True)
class ObstacleSpec:
    """One obstacle of the field: a 3D shape (``box``, ``wedge``, ``pyramid``, ``cone``,
    ``ellipsoid``) with its dimensions [m], centre [m], orientation [rad], energy
    (``avoidance``, ``approach`` or ``firas``), A [J] and α."""

    __pydantic_config__ = ConfigDict(extra="forbid")

    shape: str
    centre: tuple[float, float, float]
    dimensions: dict[str, Any]
    orientation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    energy: str = "avoidance"
    A: float = 0.1
    alpha: float = 7.0
    r0: float = 1.5

    def __post_init__(self) -> None:
        if self.shape not in _SHAPES:
            raise ValueError(f"shape must be one of {', '.join(_SHAPES)}, got {self.shape!r}")
        if self.energy not in ("avoidance", "approach", "firas"):
            raise ValueError(f"energy must be avoidance, approach or firas, got {self.energy!r}")
        check_positive("alpha", self.alpha, 100.0)
        check_range("A", self.A, 0.0, 1e4)


_SHAPES = ("box", "wedge", "pyramid", "cone", "ellipsoid")


@dataclass(frozen=True)
class PotentialFieldGains:
    """A conical (or quadratic) well at the reference position, obstacles, and damping."""

    __pydantic_config__ = ConfigDict(extra="forbid")

    well: str = "conical"
    well_k_N_per_m: float = 150.0
    well_s_m: float = 0.1
    damping_Ns_per_m: tuple[float, float, float] = (150.0, 150.0, 150.0)
    max_force_N: float = 60.0
    obstacles: tuple[ObstacleSpec, ...] = ()
    position: PositionGains = field(default_factory=PositionGains)

    def __post_init__(self) -> None:
        if self.well not in ("conical", "quadratic"):
            raise ValueError(f"well must be conical or quadratic, got {self.well!r}")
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
        from ddarm.potentials import Field, Obstacle

        self.gains = g = gains or PotentialFieldGains()
        self._wrist = PositionLaw(g.position)
        self.field = Field(tuple(Obstacle(*_build(o), alpha=o.alpha) for o in g.obstacles))
        self._damping = np.array(g.damping_Ns_per_m)

    def _well_force(self, dx: np.ndarray) -> np.ndarray:
        g = self.gains
        r = float(np.sqrt(dx.dot(dx)))
        if g.well == "quadratic" or r < g.well_s_m:
            k = g.well_k_N_per_m if g.well == "quadratic" else 2.0 * g.well_k_N_per_m
            return -k * dx
        return -2.0 * g.well_k_N_per_m * g.well_s_m * dx / r

    def compute(self, obs: Observation, ref: ReferenceSample) -> Command:
        x = obs.x_tool_world_m
        f = self._well_force(x - ref.x_world_m) - self._damping * obs.xd_tool_world_m_s
        if self.field.obstacles:
            f += self.field.force(x[None, :])[0]
        norm = float(np.sqrt(f.dot(f)))
        if norm > self.gains.max_force_N:
            f *= self.gains.max_force_N / norm
        _, tau = self._wrist(obs, ref)
        return Command(f, tau)


def _build(o: ObstacleSpec) -> tuple[Any, Any]:
    from ddarm import potentials as pot

    kinds = {
        "box": pot.Box,
        "wedge": pot.Wedge,
        "pyramid": pot.Pyramid,
        "cone": pot.Cone,
        "ellipsoid": pot.Ellipsoid,
    }
    shape = kinds[o.shape](centre=o.centre, orientation=o.orientation, **o.dimensions)
    energy = {
        "avoidance": pot.Avoidance(o.A),
        "approach": pot.Approach(o.A),
        "firas": pot.Firas(o.A, o.r0),
    }[o.energy]
    return shape, energy
