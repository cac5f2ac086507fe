"""Control laws behind one contract (:class:`Controller`), the supervisor, and the registry that
finds a law by its spec (:mod:`ddarm.control.registry`)."""

from __future__ import annotations

from typing import Any

from ddarm.control.accommodation import AccommodationController, AccommodationGains
from ddarm.control.controller import Command, Controller, Mode
from ddarm.control.hybrid import ExplicitForceLaw, HybridController
from ddarm.control.impedance import ImpedanceController, ImpedanceGains
from ddarm.control.impedance_acceleration import (
    AccelerationImpedanceController,
    AccelerationImpedanceGains,
)
from ddarm.control.impedance_dynamics import ImpedanceDynamicsController, ImpedanceDynamicsGains
from ddarm.control.integral import IntegralForceController, IntegralGains
from ddarm.control.low_pass import LowPassForceController, LowPassGains
from ddarm.control.open_loop_force import OpenLoopForceController, OpenLoopForceGains
from ddarm.control.pd import PDForceController, PDGains
from ddarm.control.pd_filtered import PDFilteredForceController, PDFilteredGains
from ddarm.control.position import PositionController, PositionGains
from ddarm.control.position_dynamics import (
    PositionDynamicsController,
    PositionDynamicsGains,
)
from ddarm.control.potential_field import PotentialFieldController, PotentialFieldGains
from ddarm.control.proportional import ProportionalForceController, ProportionalGains
from ddarm.control.proportional_integral import (
    ProportionalIntegralForceController,
    ProportionalIntegralGains,
)
from ddarm.control.registry import (
    ENTRY_POINT_GROUP,
    SHIPPED,
    LawError,
    LawRef,
    available_laws,
    check_contract,
    ref_of,
    resolve_law,
)
from ddarm.control.stiffness import StiffnessController, StiffnessGains
from ddarm.control.supervisor import Phase, Supervisor, SupervisorGains, Switch
from ddarm.dynamics import ArmModel


def make_controller(
    law: type[Controller], gains: Any, period_s: float, arm: ArmModel | None
) -> Controller:
    """Build ``law`` the one way every law is built: with its gains, the loop period and the
    controller's model of the arm (passed only to laws that declare ``needs_arm``)."""
    return law(gains, period_s, arm if law.needs_arm else None)


__all__ = [
    "ENTRY_POINT_GROUP",
    "SHIPPED",
    "AccelerationImpedanceController",
    "AccelerationImpedanceGains",
    "AccommodationController",
    "AccommodationGains",
    "ArmModel",
    "Command",
    "Controller",
    "ExplicitForceLaw",
    "HybridController",
    "ImpedanceController",
    "ImpedanceDynamicsController",
    "ImpedanceDynamicsGains",
    "ImpedanceGains",
    "IntegralForceController",
    "IntegralGains",
    "LawError",
    "LawRef",
    "LowPassForceController",
    "LowPassGains",
    "Mode",
    "OpenLoopForceController",
    "OpenLoopForceGains",
    "PDFilteredForceController",
    "PDFilteredGains",
    "PDForceController",
    "PDGains",
    "Phase",
    "PositionController",
    "PositionDynamicsController",
    "PositionDynamicsGains",
    "PositionGains",
    "PotentialFieldController",
    "PotentialFieldGains",
    "ProportionalForceController",
    "ProportionalGains",
    "ProportionalIntegralForceController",
    "ProportionalIntegralGains",
    "StiffnessController",
    "StiffnessGains",
    "Supervisor",
    "SupervisorGains",
    "Switch",
    "available_laws",
    "check_contract",
    "make_controller",
    "ref_of",
    "resolve_law",
]
