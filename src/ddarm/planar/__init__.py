"""Chapter 7's planar arms: their scenario files (:mod:`ddarm.planar.scenario`) and their
simulation among superquadric obstacles (:mod:`ddarm.planar.simulate`)."""

from ddarm.planar.scenario import PlanarScenario, load_planar_scenario, validate_planar
from ddarm.planar.simulate import (
    ApproachRun,
    PlanarArm,
    PlanarRun,
    influence_radius,
    run_scenario,
    save,
    scenario_field,
    simulate_approach,
    simulate_avoidance,
    summary,
    write_into,
)

__all__ = [
    "ApproachRun",
    "PlanarArm",
    "PlanarRun",
    "PlanarScenario",
    "influence_radius",
    "load_planar_scenario",
    "run_scenario",
    "save",
    "scenario_field",
    "simulate_approach",
    "simulate_avoidance",
    "summary",
    "validate_planar",
    "write_into",
]
