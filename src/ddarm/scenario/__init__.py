"""Scenario files: schema, loading, validation, overrides."""

from ddarm.scenario.load import (
    ControllerPreset,
    ResolvedScenario,
    apply_overrides,
    available_controllers,
    available_scenarios,
    load_controller_preset,
    load_scenario,
    validate_scenario,
)
from ddarm.scenario.schema import Scenario

__all__ = [
    "ControllerPreset",
    "ResolvedScenario",
    "Scenario",
    "apply_overrides",
    "available_controllers",
    "available_scenarios",
    "load_controller_preset",
    "load_scenario",
    "validate_scenario",
]
