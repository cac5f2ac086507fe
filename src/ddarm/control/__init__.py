"""Control laws behind one contract (:class:`Controller`), the supervisor, and the registry that
finds a law by its spec (:mod:`ddarm.control.registry`).

Its names are imported when first used (:mod:`ddarm.core.lazy`)."""

from typing import TYPE_CHECKING

from ddarm.core.lazy import exports

if TYPE_CHECKING:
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
        make_controller,
        ref_of,
        resolve_law,
    )
    from ddarm.control.stiffness import StiffnessController, StiffnessGains
    from ddarm.control.supervisor import Phase, Supervisor, SupervisorGains, Switch
    from ddarm.dynamics import ArmModel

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

__getattr__, __dir__ = exports(
    __name__,
    {
        "AccommodationController": "ddarm.control.accommodation",
        "AccommodationGains": "ddarm.control.accommodation",
        "Command": "ddarm.control.controller",
        "Controller": "ddarm.control.controller",
        "Mode": "ddarm.control.controller",
        "ExplicitForceLaw": "ddarm.control.hybrid",
        "HybridController": "ddarm.control.hybrid",
        "ImpedanceController": "ddarm.control.impedance",
        "ImpedanceGains": "ddarm.control.impedance",
        "AccelerationImpedanceController": "ddarm.control.impedance_acceleration",
        "AccelerationImpedanceGains": "ddarm.control.impedance_acceleration",
        "ImpedanceDynamicsController": "ddarm.control.impedance_dynamics",
        "ImpedanceDynamicsGains": "ddarm.control.impedance_dynamics",
        "IntegralForceController": "ddarm.control.integral",
        "IntegralGains": "ddarm.control.integral",
        "LowPassForceController": "ddarm.control.low_pass",
        "LowPassGains": "ddarm.control.low_pass",
        "OpenLoopForceController": "ddarm.control.open_loop_force",
        "OpenLoopForceGains": "ddarm.control.open_loop_force",
        "PDForceController": "ddarm.control.pd",
        "PDGains": "ddarm.control.pd",
        "PDFilteredForceController": "ddarm.control.pd_filtered",
        "PDFilteredGains": "ddarm.control.pd_filtered",
        "PositionController": "ddarm.control.position",
        "PositionGains": "ddarm.control.position",
        "PositionDynamicsController": "ddarm.control.position_dynamics",
        "PositionDynamicsGains": "ddarm.control.position_dynamics",
        "PotentialFieldController": "ddarm.control.potential_field",
        "PotentialFieldGains": "ddarm.control.potential_field",
        "ProportionalForceController": "ddarm.control.proportional",
        "ProportionalGains": "ddarm.control.proportional",
        "ProportionalIntegralForceController": "ddarm.control.proportional_integral",
        "ProportionalIntegralGains": "ddarm.control.proportional_integral",
        "ENTRY_POINT_GROUP": "ddarm.control.catalog",
        "SHIPPED": "ddarm.control.registry",
        "LawError": "ddarm.control.registry",
        "LawRef": "ddarm.control.registry",
        "available_laws": "ddarm.control.registry",
        "check_contract": "ddarm.control.registry",
        "make_controller": "ddarm.control.registry",
        "ref_of": "ddarm.control.registry",
        "resolve_law": "ddarm.control.registry",
        "StiffnessController": "ddarm.control.stiffness",
        "StiffnessGains": "ddarm.control.stiffness",
        "Phase": "ddarm.control.supervisor",
        "Supervisor": "ddarm.control.supervisor",
        "SupervisorGains": "ddarm.control.supervisor",
        "Switch": "ddarm.control.supervisor",
        "ArmModel": "ddarm.dynamics",
    },
)
