"""The simulated plant: MuJoCo model composition, stepping, torque limits, instability.

Its names are imported when first used (:mod:`ddarm.core.lazy`)."""

from typing import TYPE_CHECKING

from ddarm.core.lazy import exports

if TYPE_CHECKING:
    from ddarm.plant.compose import (
        ArmLayout,
        EnvironmentSpec,
        ToolSpec,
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
    "ToolSpec",
    "available_environments",
    "available_models",
    "compose_model",
    "environment",
    "model_path",
]

__getattr__, __dir__ = exports(
    __name__,
    {
        **dict.fromkeys(
            [
                "ArmLayout",
                "EnvironmentSpec",
                "ToolSpec",
                "available_models",
                "compose_model",
                "model_path",
            ],
            "ddarm.plant.compose",
        ),
        **dict.fromkeys(
            [
                "CoarseTimestepWarning",
                "DdarmWarning",
                "EnvironmentInfo",
                "EnvironmentMismatchWarning",
                "available_environments",
                "environment",
            ],
            "ddarm.plant.environments",
        ),
        "Plant": "ddarm.plant.plant",
    },
)
