"""Planar-arm scenario files (``kind = "planar"``): the potential-field simulations of thesis
§7.6 on ``models/planar2.xml`` or ``models/planar3.xml``.

    kind = "planar"
    name = "ch7_fig7_15_superquadric"
    arm = "planar2"
    start_joints_rad = [1.2, 1.9]
    duration_s = 20.0
    mode = "avoidance"            # or "approach"
    [well]                        # quadratic (k), conical (k, s) or none
    [[obstacles]]                 # a 2D ddarm.potentials.spec.ObstacleSpec, in model units
    shape = "rectangle"
    centre = [0.0, 6.0]
    dimensions = { width = 1.5, height = 1.0 }
    orientation = [0.0, 0.0, 0.0]  # the z angle turns it in the plane [rad]
    A = 1.0
"""

from __future__ import annotations

import os
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, ValidationInfo, field_validator

from ddarm.errors import ScenarioError
from ddarm.potentials.spec import MAX_OBSTACLES, SHAPES_2D, ObstacleSpec
from ddarm.scenario.load import read_scenario
from ddarm.scenario.overrides import Overrides
from ddarm.scenario.problems import validation_problems
from ddarm.scenario.schema import Scenario

_ARM_LINKS = {"planar2": 2, "planar3": 3}


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class WellConfig(_Strict):
    kind: Literal["quadratic", "conical", "none"] = "quadratic"
    goal: tuple[float, float] = (0.0, 0.0)
    k: float = Field(default=1.0, gt=0)
    s: float = Field(default=0.5, gt=0)


class ApproachConfig(_Strict):
    speed: float = Field(default=1.0, gt=0)
    energy_fraction: float = Field(default=0.9, gt=0, lt=1)


class PlanarScenario(_Strict):
    kind: Literal["planar"]
    name: str
    description: str = ""
    arm: Literal["planar2", "planar3"] = "planar2"
    start_joints_rad: tuple[float, ...]
    duration_s: float = Field(default=20.0, gt=0, le=600)
    mode: Literal["avoidance", "approach"] = "avoidance"
    damping: float = Field(default=3.0, ge=0)
    link_interaction: bool = True
    goal_tolerance: float = Field(default=0.25, gt=0)
    well: WellConfig = WellConfig()
    obstacles: tuple[ObstacleSpec, ...] = Field((), max_length=MAX_OBSTACLES)
    approach: ApproachConfig = ApproachConfig()

    @field_validator("name")
    @classmethod
    def _identifier(cls, v: str) -> str:
        return Scenario._identifier(v)

    @field_validator("start_joints_rad")
    @classmethod
    def _one_angle_per_link(cls, v: tuple[float, ...], info: ValidationInfo) -> tuple[float, ...]:
        arm = info.data.get("arm")
        if arm in _ARM_LINKS and len(v) != _ARM_LINKS[arm]:
            raise ValueError(f"expected {_ARM_LINKS[arm]} angles for {arm}, got {len(v)}")
        return v

    @field_validator("obstacles")
    @classmethod
    def _in_the_plane(cls, v: tuple[ObstacleSpec, ...]) -> tuple[ObstacleSpec, ...]:
        for o in v:
            if not o.planar:
                raise ValueError(
                    f"a planar arm's obstacles are 2D ({', '.join(SHAPES_2D)}), got {o.shape}"
                )
        return v


def validate_planar(raw: dict[str, Any], source: str) -> PlanarScenario:
    try:
        sc = PlanarScenario.model_validate(raw)
    except ValidationError as exc:
        raise ScenarioError(source, validation_problems(exc, PlanarScenario)) from None
    if sc.mode == "approach" and not any(o.energy == "approach" for o in sc.obstacles):
        raise ScenarioError(
            source, [("obstacles", "approach mode needs an obstacle with energy = approach")]
        )
    return sc


def load_planar_scenario(
    name_or_path: str | os.PathLike[str], overrides: Overrides = None
) -> PlanarScenario:
    """Read, override and validate a planar-arm scenario file (``kind = "planar"``)."""
    _, raw, source = read_scenario(name_or_path, overrides)
    return validate_planar(raw, source)
