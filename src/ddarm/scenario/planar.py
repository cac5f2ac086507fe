"""Planar-arm scenario files (``kind = "planar"``): the potential-field simulations of thesis
§7.6 on ``models/planar2.xml`` or ``models/planar3.xml``.

    kind = "planar"
    name = "ch7_fig7_15_superquadric"
    arm = "planar2"
    start_joints_rad = [1.2, 1.9]
    duration_s = 20.0
    mode = "avoidance"            # or "approach"
    [well]                        # quadratic (k), conical (k, s) or none
    [[obstacles]]                 # rectangle / trapezoid / triangle with its energy
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from ddarm.errors import ScenarioError


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ObstacleConfig(_Strict):
    """A 2D obstacle (units of the arm's model). ``metric`` defaults to the superquadric
    pseudo-distance, and to the true (flat-sided) distance for ``firas``."""

    shape: Literal["rectangle", "trapezoid", "triangle"]
    centre: tuple[float, float]
    orientation_rad: float = 0.0
    width: float = Field(gt=0)
    height: float | None = Field(default=None, gt=0)
    height_left: float | None = Field(default=None, gt=0)
    height_right: float | None = Field(default=None, ge=0)
    energy: Literal["avoidance", "approach", "firas"] = "avoidance"
    A: float = Field(default=1.0, gt=0)
    alpha: float = Field(default=7.0, gt=0, le=100)
    r0: float = Field(default=1.5, gt=0)
    metric: Literal["superquadric", "euclidean"] | None = None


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
    obstacles: tuple[ObstacleConfig, ...] = ()
    approach: ApproachConfig = ApproachConfig()


def validate_planar(raw: dict[str, Any], source: str) -> PlanarScenario:
    from ddarm.scenario.load import _problems

    try:
        sc = PlanarScenario.model_validate(raw)
    except ValidationError as exc:
        raise ScenarioError(source, _problems(exc, PlanarScenario)) from None
    n = {"planar2": 2, "planar3": 3}[sc.arm]
    problems = []
    if len(sc.start_joints_rad) != n:
        problems.append(("start_joints_rad", f"expected {n} angles for {sc.arm}"))
    for i, o in enumerate(sc.obstacles):
        need = {"rectangle": ("height",), "trapezoid": ("height_left", "height_right")}
        for key in need.get(o.shape, ("height_left",)):
            if getattr(o, key) is None:
                problems.append((f"obstacles.{i}.{key}", f"required for a {o.shape}"))
    if sc.mode == "approach" and not any(o.energy == "approach" for o in sc.obstacles):
        problems.append(("obstacles", "approach mode needs an obstacle with energy = approach"))
    if problems:
        raise ScenarioError(source, problems)
    return sc
