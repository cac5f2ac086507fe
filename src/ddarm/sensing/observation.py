"""The controller's view of the arm: one :class:`Observation` per control tick."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ddarm.dynamics import ArmModel, Kinematics
from ddarm.sensing.force_sensor import ForceSensor
from ddarm.sensing.resolver import Resolvers
from ddarm.sensing.velocity import AveragedVelocity


class Observation(NamedTuple):
    """Everything the controller may know at one tick, all from sensors and its own model.

    ``f_world_N`` is the force the tool applies on the environment in the world frame, with the
    tool weight compensated (zero in free space at rest, up to noise).
    """

    t_s: float
    q: np.ndarray  # (6,) resolver readings [rad, rad, m, rad, rad, rad]
    qd: np.ndarray  # (6,) averaged joint velocities (eq. 6.11)
    x_tool_world_m: np.ndarray  # (3,) from the model's kinematics at q
    xd_tool_world_m_s: np.ndarray  # (3,) J_v(q) qd
    f_world_N: np.ndarray  # (3,) held force sample, rotated to world, weight-compensated
    force_age_s: float  # how old the held force sample is
    kin: Kinematics  # Jacobian, orientation and gravity torques at q


class SensorSuite:
    """Resolvers, averaged velocity and force sensor, read through the controller's model."""

    def __init__(
        self,
        arm: ArmModel,
        resolvers: Resolvers,
        velocity: AveragedVelocity,
        force: ForceSensor,
        gravity_world_m_s2: np.ndarray,
    ) -> None:
        self.arm = arm
        self.resolvers = resolvers
        self.velocity = velocity
        self.force = force
        # (3,) [N] added to the rotated reading: the tool weight, as the force it applies
        self.weight_compensation_N = force.params.tool_mass_kg * np.asarray(gravity_world_m_s2)

    def reset(self, q_true: np.ndarray, deflection_m: np.ndarray) -> None:
        """Start of run: the arm at rest at ``q_true``, a first force sample taken at t = 0."""
        self.velocity.reset(self.resolvers.read(q_true))
        self.force.reset(deflection_m, 0.0)

    def observe(self, t_s: float, q_true: np.ndarray) -> Observation:
        """Read all sensors at tick time ``t_s`` with the arm at ``q_true`` (6,)."""
        q = self.resolvers.read(q_true)
        qd = self.velocity.update(q)
        kin = self.arm.kinematics(q)
        f = kin.R_tool_world.dot(self.force.held_N)
        f += self.weight_compensation_N
        return Observation(
            t_s=t_s,
            q=q,
            qd=qd,
            x_tool_world_m=kin.x_tool_world_m,
            xd_tool_world_m_s=kin.J_tool_world[:3].dot(qd),
            f_world_N=f,
            force_age_s=t_s - self.force.held_time_s,
            kin=kin,
        )

    def true_force_world_N(self, R_tool_world: np.ndarray, deflection_m: np.ndarray) -> np.ndarray:
        """What a perfect sensor would read now: no noise, no sampling (3,) [N]."""
        k = self.force.params.stiffness_N_per_m
        return R_tool_world @ (-k * deflection_m) + self.weight_compensation_N
