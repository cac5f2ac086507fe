"""Scenario files: schema, loading, validation, overrides."""

from ddarm.scenario.load import (
    ControllerPreset,
    ResolvedScenario,
    apply_overrides,
    available_controllers,
    available_scenarios,
    load_controller_preset,
    load_planar_scenario,
    load_scenario,
    scenario_kind,
    validate_scenario,
)
from ddarm.scenario.planar import PlanarScenario
from ddarm.scenario.schema import Scenario

__all__ = [
    "ControllerPreset",
    "PlanarScenario",
    "ResolvedScenario",
    "Scenario",
    "apply_overrides",
    "available_controllers",
    "available_scenarios",
    "load_controller_preset",
    "load_planar_scenario",
    "load_scenario",
    "scenario_kind",
    "validate_scenario",
]
