"""Fault injection (issue 13): what a scenario's ``[faults]`` table
(:class:`~ddarm.scenario.schema.FaultConfig`) does to a run.

The faults act where the real ones would:

- **the force sensor** (:mod:`ddarm.sensing.suite`, :mod:`ddarm.sensing.force_sensor`):
  samples lost with a probability each (the last one held), an extra latency, a bias and a
  drift along the force reference's direction, a noise scale, a calibration error; and
  coarser resolvers;
- **the motors** (:class:`PlantFaults`, here): torque ripple over each joint's coordinate
  and a lower saturation;
- **the controller's model** (:class:`~ddarm.dynamics.ArmModel`): its links' masses and
  inertias scaled, extra tool mass;
- **the environment** (:class:`PlantFaults`): its stiffness drifting over the run.

Each is drawn from the run's seed where it is random (the dropout), so runs stay
deterministic per seed; a run without faults is the same, bit for bit, as before they
existed.
"""

from __future__ import annotations

import math
from typing import Protocol

import mujoco
import numpy as np

from ddarm.plant.plant import Plant


class FaultConfig(Protocol):
    """The plant's faults as the scenario's ``[faults]`` table gives them
    (:class:`ddarm.scenario.schema.FaultConfig` is one)."""

    @property
    def torque_ripple(self) -> float: ...  # relative amplitude
    @property
    def torque_ripple_period_m(self) -> float: ...  # on slides [m]
    @property
    def torque_ripple_period_rad(self) -> float: ...  # on hinges [rad]
    @property
    def torque_limit_scale(self) -> float: ...
    @property
    def environment_stiffness_drift_per_s(self) -> float: ...  # relative, per second
    @property
    def environment_drift_start_s(self) -> float: ...
    @property
    def environment_drift_end_s(self) -> float | None: ...


#: the environment's stiffness never drifts below this [N/m] (the schema's lowest surface)
MIN_STIFFNESS_N_PER_M = 1.0


def drifted_stiffness(k0_N_per_m: float, faults: FaultConfig, t_s: float) -> float:
    """The environment's stiffness at ``t_s`` under ``faults``' drift [N/m]: k0 (1 + drift τ),
    τ the time since the drift started, up to its end; at least MIN_STIFFNESS_N_PER_M."""
    start, end = faults.environment_drift_start_s, faults.environment_drift_end_s
    tau = max(0.0, t_s - start)
    if end is not None:
        tau = min(tau, end - start)
    drifted = k0_N_per_m * (1 + faults.environment_stiffness_drift_per_s * tau)
    return max(MIN_STIFFNESS_N_PER_M, drifted)


class PlantFaults:
    """The motors' and the environment's faults of a run, applied each tick by the loop:
    :meth:`before_step` after the command is written to the motors, before the physics
    steps. ``active`` is False when there is nothing to do each tick (the loop then skips
    the call)."""

    def __init__(self, faults: FaultConfig, plant: Plant) -> None:
        self.faults = faults
        m, lay = plant.model, plant.layout
        self._ctrl = plant.data.ctrl
        self._qpos = plant.data.qpos
        # torque ripple: τ (1 + a sin(2π θ / period)), θ each motor's joint coordinate
        self._ripple = faults.torque_ripple
        joints = [int(m.actuator_trnid[i, 0]) for i in range(m.nu)]
        self._motor_qpos = np.array([m.jnt_qposadr[j] for j in joints])
        slide = np.array([m.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE for j in joints])
        period = np.where(slide, faults.torque_ripple_period_m, faults.torque_ripple_period_rad)
        self._wavenumber = 2 * math.pi / period
        # the environment's drift
        self._drift = faults.environment_stiffness_drift_per_s
        self._env_joint = int(m.dof_jntid[lay.env_dof]) if lay.env_dof >= 0 else -1
        if self._drift and self._env_joint < 0:
            raise ValueError(
                "faults.environment_stiffness_drift_per_s needs a mounted environment (a body on "
                "a spring: soft, steel_z, ...)" + (
                    "; a contact-rendered surface's stiffness is its contact pair's"
                    if lay.contact_rendered else ""
                )
            )  # fmt: skip
        self._k0 = float(m.jnt_stiffness[self._env_joint]) if self._env_joint >= 0 else 0.0
        self._stiffness = m.jnt_stiffness
        # the lower saturation: a property of the motors, set once
        plant.torque_limit_Nm = plant.torque_limit_Nm * faults.torque_limit_scale
        self.active = bool(self._ripple or self._drift)

    def reset(self) -> None:
        """The environment's stiffness back to its own (a run starts again)."""
        if self._env_joint >= 0:
            self._stiffness[self._env_joint] = self._k0

    def stiffness_at(self, t_s: float) -> float:
        """The environment's stiffness at ``t_s`` [N/m] (:func:`drifted_stiffness`)."""
        return drifted_stiffness(self._k0, self.faults, t_s)

    def before_step(self, t_s: float) -> None:
        """Apply the ripple to the torques just written to the motors, and set the
        environment's stiffness for this tick."""
        if self._ripple:
            theta = self._qpos[self._motor_qpos]
            self._ctrl[:] *= 1 + self._ripple * np.sin(self._wavenumber * theta)
        if self._drift:
            self._stiffness[self._env_joint] = self.stiffness_at(t_s)
