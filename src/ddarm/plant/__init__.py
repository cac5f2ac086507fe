"""The simulated plant: MuJoCo model composition, stepping, torque limits, instability."""

from ddarm.plant.compose import (
    ArmLayout,
    EnvironmentSpec,
    available_models,
    compose_model,
    model_path,
)
from ddarm.plant.environments import (
    CoarseTimestepWarning,
    DdarmWarning,
    EnvironmentInfo,
    EnvironmentMismatchWarning,
    available_environments,
    environment,
)
from ddarm.plant.plant import Plant

__all__ = [
    "ArmLayout",
    "CoarseTimestepWarning",
    "DdarmWarning",
    "EnvironmentInfo",
    "EnvironmentMismatchWarning",
    "EnvironmentSpec",
    "Plant",
    "available_environments",
    "available_models",
    "compose_model",
    "environment",
    "model_path",
]
