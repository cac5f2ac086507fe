"""Control laws behind one interface, the supervisor, and the registry of laws by name."""

from __future__ import annotations

from typing import Any

from ddarm.control.controller import Command, Controller, Mode
from ddarm.control.hybrid import ExplicitForceLaw, HybridController
from ddarm.control.impedance import ImpedanceController, ImpedanceGains
from ddarm.control.impedance_dynamics import ImpedanceDynamicsController, ImpedanceDynamicsGains
from ddarm.control.integral import IntegralForceController, IntegralGains
from ddarm.control.low_pass import LowPassForceController, LowPassGains
from ddarm.control.open_loop_force import OpenLoopForceController, OpenLoopForceGains
from ddarm.control.pd_filtered import FilteredPDForceController, FilteredPDGains
from ddarm.control.position import PositionController, PositionGains
from ddarm.control.position_dynamics import (
    ResolvedAccelerationController,
    ResolvedAccelerationGains,
)
from ddarm.control.potential_field import PotentialFieldController, PotentialFieldGains
from ddarm.control.proportional import ProportionalForceController, ProportionalGains
from ddarm.control.proportional_integral import (
    ProportionalIntegralForceController,
    ProportionalIntegralGains,
)
from ddarm.control.supervisor import Supervisor, SupervisorGains, Switch
from ddarm.dynamics import ArmModel

#: Every control law by the name a controller file gives in ``law``.
LAWS: dict[str, type[Controller]] = {
    c.law: c
    for c in (
        PositionController,
        ResolvedAccelerationController,
        PotentialFieldController,
        OpenLoopForceController,
        ProportionalForceController,
        IntegralForceController,
        ProportionalIntegralForceController,
        FilteredPDForceController,
        LowPassForceController,
        ImpedanceController,
        ImpedanceDynamicsController,
        Supervisor,
    )
}

#: Laws whose constructor takes the controller's model of the arm.
_NEEDS_MODEL = {ImpedanceDynamicsController, ResolvedAccelerationController, Supervisor}


def make_controller(law: str, gains: Any, period_s: float, arm: ArmModel | None) -> Controller:
    """Instantiate ``law`` with its gains at the loop period, with the model if it needs it."""
    cls = LAWS[law]
    if cls in _NEEDS_MODEL:
        return cls(gains, period_s, arm)  # type: ignore[call-arg]
    return cls(gains, period_s)  # type: ignore[call-arg]


__all__ = [
    "LAWS",
    "ArmModel",
    "Command",
    "Controller",
    "ExplicitForceLaw",
    "FilteredPDForceController",
    "FilteredPDGains",
    "HybridController",
    "ImpedanceController",
    "ImpedanceDynamicsController",
    "ImpedanceDynamicsGains",
    "ImpedanceGains",
    "IntegralForceController",
    "IntegralGains",
    "LowPassForceController",
    "LowPassGains",
    "Mode",
    "OpenLoopForceController",
    "OpenLoopForceGains",
    "PositionController",
    "PositionGains",
    "PotentialFieldController",
    "PotentialFieldGains",
    "ProportionalForceController",
    "ProportionalGains",
    "ProportionalIntegralForceController",
    "ProportionalIntegralGains",
    "ResolvedAccelerationController",
    "ResolvedAccelerationGains",
    "Supervisor",
    "SupervisorGains",
    "Switch",
    "make_controller",
]
