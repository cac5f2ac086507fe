"""The controller interface: gains in a frozen dataclass, state inside, ``compute`` per tick."""

from __future__ import annotations

from abc import ABC, abstractmethod
from enum import IntEnum
from typing import ClassVar, NamedTuple

import numpy as np

from ddarm.reference import ReferenceSample
from ddarm.sensing import Observation


class Mode(IntEnum):
    """Controller modes as logged in ``run.npz`` (``mode``) and ``summary.json``."""

    POSITION = 0
    IMPACT = 1
    TRANSITION = 2
    FORCE = 3


class Command(NamedTuple):
    """A controller's output: a Cartesian force at the tool and extra joint torques.

    The loop applies τ = J_vᵀ ``force_world_N`` + ``tau_joint_Nm`` + g(q).
    """

    force_world_N: np.ndarray  # (3,) force the arm applies at the tool tip [N]
    tau_joint_Nm: np.ndarray  # (6,) joint-space torques added to it [N·m or N]


class Controller(ABC):
    """One control law. Subclasses name their law (``law``) and gains class (``Gains``)."""

    law: ClassVar[str]
    description: ClassVar[str]
    mode: Mode = Mode.POSITION

    def reset(self) -> None:  # noqa: B027 - laws without state keep this no-op
        """Clear internal state (integrators, filters)."""

    @abstractmethod
    def compute(self, obs: Observation, ref: ReferenceSample) -> Command:
        """The command for this tick."""


def vector3(values: tuple[float, float, float], name: str, *, minimum: float = 0.0) -> None:
    """Validate a three-vector of gains: three finite numbers, each >= ``minimum``."""
    if len(values) != 3:
        raise ValueError(f"{name} needs 3 values (x, y, z), got {len(values)}")
    for v in values:
        if not np.isfinite(v) or v < minimum:
            raise ValueError(f"{name} values must be finite and >= {minimum}, got {list(values)}")
