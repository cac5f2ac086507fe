"""Scenario files: schema, loading, validation, overrides.

Its names are imported when first used (:mod:`ddarm.core.lazy`)."""

from typing import TYPE_CHECKING, Any

from ddarm.core.lazy import exports
from ddarm.core.moved import moved_names

if TYPE_CHECKING:
    from ddarm.scenario.controllers import ControllerPreset, load_controller_preset
    from ddarm.scenario.files import available_controllers, available_scenarios
    from ddarm.scenario.load import (
        ResolvedScenario,
        load_scenario,
        scenario_kind,
        validate_scenario,
    )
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

_exported, __dir__ = exports(
    __name__,
    {
        "ControllerPreset": "ddarm.scenario.controllers",
        "load_controller_preset": "ddarm.scenario.controllers",
        "available_controllers": "ddarm.scenario.files",
        "available_scenarios": "ddarm.scenario.files",
        "ResolvedScenario": "ddarm.scenario.load",
        "load_scenario": "ddarm.scenario.load",
        "scenario_kind": "ddarm.scenario.load",
        "validate_scenario": "ddarm.scenario.load",
        "apply_overrides": "ddarm.scenario.overrides",
        "Scenario": "ddarm.scenario.schema",
    },
)
# the planar arms' scenarios are read by the planar layer above this one
_moved = moved_names(
    "ddarm.scenario", {"PlanarScenario": "ddarm.planar", "load_planar_scenario": "ddarm.planar"}
)


def __getattr__(name: str) -> Any:
    if name in ("PlanarScenario", "load_planar_scenario"):
        return _moved(name)
    return _exported(name)
