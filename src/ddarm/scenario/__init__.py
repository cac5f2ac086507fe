"""Scenario files: schema, loading, validation, overrides."""

from ddarm.core.moved import moved_names
from ddarm.scenario.controllers import ControllerPreset, load_controller_preset
from ddarm.scenario.files import available_controllers, available_scenarios
from ddarm.scenario.load import ResolvedScenario, load_scenario, scenario_kind, validate_scenario
from ddarm.scenario.overrides import apply_overrides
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
    "scenario_kind",
    "validate_scenario",
]

# the planar arms' scenarios are read by the planar layer above this one
__getattr__ = moved_names(
    "ddarm.scenario", {"PlanarScenario": "ddarm.planar", "load_planar_scenario": "ddarm.planar"}
)
