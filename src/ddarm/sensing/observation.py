"""The controller's view of the arm: one :class:`Observation` per control tick."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ddarm.dynamics import Kinematics


class Observation(NamedTuple):
    """Everything the controller may know at one tick, all from sensors and its own model.

    ``f_world_N`` is the force the tool applies on the environment in the world frame, with the
    tool weight compensated (zero in free space at rest, up to noise).
    """

    t_s: float
    q: np.ndarray  # (joints,) resolver readings [rad, rad, m, rad, rad, rad]
    qd: np.ndarray  # (joints,) averaged joint velocities (eq. 6.11)
    x_tool_world_m: np.ndarray  # (3,) from the model's kinematics at q
    xd_tool_world_m_s: np.ndarray  # (3,) J_v(q) qd
    f_world_N: np.ndarray  # (3,) held force sample, rotated to world, weight-compensated
    force_age_s: float  # how old the held force sample is
    kin: Kinematics  # Jacobian, orientation and gravity torques at q
    #: (3,) the accelerometer's reading (the tool's acceleration, gravity removed), None
    #: without one (``sensors.accelerometer``)
    xdd_tool_world_m_s2: np.ndarray | None = None
    #: (3,) the force sensor's moment about the tool tip, of the forces the tool applies on
    #: the environment, in world [N·m] (:mod:`ddarm.sensing.moment`); None unless
    #: ``sensors.moment``
    m_world_Nm: np.ndarray | None = None


@dataclass(frozen=True)
class SensorColumns:
    """What the sensors reported at every tick of a run: one row per tick, written by
    the sensors' ``observe``. The observation of tick k holds views of row k."""

    q: np.ndarray  # (n, joints) resolver readings
    qd: np.ndarray  # (n, joints) averaged joint velocities
    x_tool_world_m: np.ndarray  # (n, 3)
    xd_tool_world_m_s: np.ndarray  # (n, 3)
    f_world_N: np.ndarray  # (n, 3)
    force_age_s: np.ndarray  # (n,)
    gravity_Nm: np.ndarray  # (n, joints) the model's gravity torques at the readings
    #: (n, 3) the accelerometer's readings (zeros without one)
    xdd_tool_world_m_s2: np.ndarray | None = None
    #: (n, 3) the moment readings [N·m] (zeros without the torque channels)
    m_world_Nm: np.ndarray | None = None

    @classmethod
    def zeros(cls, n: int, n_arm: int = 6) -> SensorColumns:
        """Columns of ``n`` ticks for an arm of ``n_arm`` joints."""
        z = np.zeros
        return cls(z((n, n_arm)), z((n, n_arm)), z((n, 3)), z((n, 3)), z((n, 3)), z(n),
                   z((n, n_arm)), z((n, 3)), z((n, 3)))  # fmt: skip
