"""Control laws behind one interface, and the registry the scenario loader uses."""

from ddarm.control.controller import Command, Controller, Mode
from ddarm.control.open_loop_force import OpenLoopForceController, OpenLoopForceGains
from ddarm.control.position import PositionController, PositionGains

#: Every control law by the name a controller file gives in ``law``.
LAWS: dict[str, type[Controller]] = {
    PositionController.law: PositionController,
    OpenLoopForceController.law: OpenLoopForceController,
}

__all__ = [
    "LAWS",
    "Command",
    "Controller",
    "Mode",
    "OpenLoopForceController",
    "OpenLoopForceGains",
    "PositionController",
    "PositionGains",
]
