"""Shared fixtures: the compiled plant models and the controller's Pinocchio model."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from ddarm.dynamics import ArmModel
from ddarm.plant import EnvironmentSpec, compose_model


@pytest.fixture(scope="session")
def arm_only_model() -> mujoco.MjModel:
    return compose_model("ddarm2", EnvironmentSpec("none"))


@pytest.fixture(scope="session")
def arm_model() -> ArmModel:
    return ArmModel("ddarm2")


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)
