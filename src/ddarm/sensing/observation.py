"""The controller's view of the arm: one :class:`Observation` per control tick."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from ddarm.dynamics import ArmModel, Kinematics
from ddarm.sensing.force_sensor import ForceSensor
from ddarm.sensing.resolver import Resolvers
from ddarm.sensing.tick import read_joints, read_tool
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


@dataclass(frozen=True)
class SensorColumns:
    """What the sensors reported at every tick of a run: one row per tick, written by
    :meth:`SensorSuite.observe`. The observation of tick k holds views of row k."""

    q: np.ndarray  # (n, 6) resolver readings
    qd: np.ndarray  # (n, 6) averaged joint velocities
    x_tool_world_m: np.ndarray  # (n, 3)
    xd_tool_world_m_s: np.ndarray  # (n, 3)
    f_world_N: np.ndarray  # (n, 3)
    force_age_s: np.ndarray  # (n,)
    gravity_Nm: np.ndarray  # (n, 6) the model's gravity torques at the readings

    @classmethod
    def zeros(cls, n: int) -> SensorColumns:
        z = np.zeros
        return cls(z((n, 6)), z((n, 6)), z((n, 3)), z((n, 3)), z((n, 3)), z(n), z((n, 6)))


class SensorSuite:
    """Resolvers, averaged velocity and force sensor, read through the controller's model.

    A run calls :meth:`start` with views of the plant's joint positions and sensor deflection,
    then :meth:`observe` once per tick and :meth:`sample_force` at each force sample. The
    per-tick arithmetic is compiled (:mod:`ddarm.sensing.tick`); Pinocchio supplies the pose,
    Jacobian and gravity torques at the readings. They are a function of the readings alone,
    so a tick whose readings equal the last tick's (quantized resolvers on a still arm) reuses
    them: the same values, bit for bit, without calling Pinocchio.
    """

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
        self._deflection = np.zeros(3)
        self._bound: tuple[Any, ...] = ()
        #: Reuse Pinocchio's values on a tick whose readings equal the last tick's (the same
        #: bits either way; False calls Pinocchio every tick, for benchmarks and tests).
        self.reuse_unchanged = True
        # Pinocchio's J and H at the last readings, for a tick that reads the same (its g is
        # the last row of the gravity column)
        self._model_at_reading = (np.zeros((6, 6)), np.eye(4))

    def reset(self, q_true: np.ndarray, deflection_m: np.ndarray) -> None:
        """Start of run: the arm at rest at ``q_true``, a first force sample taken at t = 0."""
        self.velocity.reset(self.resolvers.read(q_true))
        self.force.reset(deflection_m, 0.0)

    def start(self, q_true: np.ndarray, deflection_m: np.ndarray, n_ticks: int) -> SensorColumns:
        """Read from now on the views ``q_true`` (6,) and ``deflection_m`` (3,) of the plant's
        state, into fresh columns of ``n_ticks`` rows, which are returned."""
        self._deflection = deflection_m
        c = SensorColumns.zeros(n_ticks)
        res, vel = self.resolvers, self.velocity
        # Everything observe() reads, looked up once: the 300 Hz path unpacks one tuple.
        self._bound = (
            (q_true, res.inv_resolution, res.resolution, vel.ring, vel.past_slot, vel.inv_span_s),
            (c.q, c.qd),
            self.arm.evaluate,
            self.force,
            self.weight_compensation_N,
            (c.x_tool_world_m, c.xd_tool_world_m_s, c.f_world_N, c.gravity_Nm),
            c.force_age_s,
        )
        return c

    def observe(self, k: int, t_s: float) -> Observation:
        """Read all sensors at tick ``k``, time ``t_s``; the readings go to row k of the
        columns :meth:`start` returned, and the observation holds views of that row."""
        (
            (q_true, inv_res, res, ring, past, inv_span),
            (q_all, qd_all),
            evaluate,
            force,
            weight,
            (x_all, xd_all, f_all, g_all),
            age_all,
        ) = self._bound
        changed = read_joints(q_true, inv_res, res, ring, past, inv_span, k, q_all, qd_all)
        q, qd = q_all[k], qd_all[k]
        if changed or not k or not self.reuse_unchanged:
            J, g, H = evaluate(q)
            self._model_at_reading = J, H
        else:  # the same readings as last tick: the model's values are those of last tick
            J, H = self._model_at_reading
            g = g_all[k - 1]
        read_tool(H, J, qd, force.held_N, weight, g, k, x_all, xd_all, f_all, g_all)
        x = x_all[k]
        age = age_all[k] = t_s - force.held_time_s
        return Observation(
            t_s, q, qd, x, xd_all[k], f_all[k], age, Kinematics(x, H[:3, :3], J, g_all[k])
        )

    def sample_force(self, t_s: float) -> None:
        """Take a force sample at ``t_s`` from the bound deflection view."""
        self.force.sample(self._deflection, t_s)

    def true_force_world_N(self, R_tool_world: np.ndarray, deflection_m: np.ndarray) -> np.ndarray:
        """What a perfect sensor would read now: no noise, no sampling (3,) [N]."""
        k = self.force.params.stiffness_N_per_m
        return R_tool_world @ (-k * deflection_m) + self.weight_compensation_N
