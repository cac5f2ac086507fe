"""The simulated plant: MuJoCo model composition, stepping, torque limits, instability."""

from ddarm.plant.compose import (
    ENVIRONMENTS,
    ArmLayout,
    EnvironmentSpec,
    available_environments,
    available_models,
    compose_model,
)
from ddarm.plant.plant import Plant

__all__ = [
    "ENVIRONMENTS",
    "ArmLayout",
    "EnvironmentSpec",
    "Plant",
    "available_environments",
    "available_models",
    "compose_model",
]
