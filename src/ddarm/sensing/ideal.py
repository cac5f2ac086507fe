"""Ideal sensors: the controller sees the true state and the true force at every tick.

No quantization, no velocity window, no sampling, age or noise: the continuous law of the
thesis' analysis, closed on the simulated arm. ``sensors.model = "ideal"`` in a scenario;
:meth:`IdealSensors.read` is also the linearization's view of a perturbed state
(:mod:`ddarm.studies.linearize`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ddarm.dynamics import ArmModel, Kinematics
from ddarm.sensing.accelerometer import Accelerometer
from ddarm.sensing.model import SensorSetup
from ddarm.sensing.observation import Observation, SensorColumns
from ddarm.sensing.tick import read_tool


class IdealSensors:
    """The true joint positions and velocities and the sensor spring's true force (rotated
    to world through the model, the weight compensated): a
    :class:`~ddarm.sensing.model.SensorModel`."""

    def __init__(
        self,
        arm: ArmModel,
        force_gain_N_per_m: float,
        tool_mass_kg: float,
        gravity_world_m_s2: np.ndarray,
    ) -> None:
        self.arm = arm
        self.force_gain_N_per_m = force_gain_N_per_m
        self.weight_compensation_N = tool_mass_kg * np.asarray(gravity_world_m_s2)
        self._views: tuple[Any, ...] = ()
        self._columns = SensorColumns.zeros(0)
        #: an accelerometer at the tool (``sensors.accelerometer``; ideal: no noise), or None
        self.accelerometer: Accelerometer | None = None

    def reset(self, q_true: np.ndarray, deflection_m: np.ndarray) -> None:
        """Nothing to reset: an ideal sensor has no history."""

    def start(
        self, q_true: np.ndarray, qd_true: np.ndarray, deflection_m: np.ndarray, n_ticks: int
    ) -> SensorColumns:
        self._views = (q_true, qd_true, deflection_m)
        self._columns = SensorColumns.zeros(n_ticks, len(q_true))
        if self.accelerometer is not None:
            assert self._columns.xdd_tool_world_m_s2 is not None
            self.accelerometer.bind(q_true, qd_true, self._columns.xdd_tool_world_m_s2)
        return self._columns

    def read(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        deflection_m: np.ndarray,
        t_s: float,
        columns: SensorColumns | None = None,
        k: int = 0,
    ) -> Observation:
        """The observation of the state (``q``, ``qd``, ``deflection_m``); into row ``k`` of
        ``columns`` (or of scratch columns)."""
        c = columns if columns is not None else SensorColumns.zeros(1, len(q))
        if columns is None:
            k = 0
        c.q[k] = q
        c.qd[k] = qd
        J, g, H = self.arm.evaluate(c.q[k])
        held = -self.force_gain_N_per_m * np.asarray(deflection_m)
        read_tool(
            H, J, c.qd[k], held, self.weight_compensation_N, g, k,
            c.x_tool_world_m, c.xd_tool_world_m_s, c.f_world_N, c.gravity_Nm,
        )  # fmt: skip
        c.force_age_s[k] = 0.0
        x = c.x_tool_world_m[k]
        kin = Kinematics(x, H[:3, :3].copy(), J.copy(), c.gravity_Nm[k])
        return Observation(
            t_s, c.q[k], c.qd[k], x, c.xd_tool_world_m_s[k], c.f_world_N[k], 0.0, kin
        )

    def observe(self, k: int, t_s: float) -> Observation:
        q_true, qd_true, deflection = self._views
        if self.accelerometer is None:
            return self.read(q_true, qd_true, deflection, t_s, self._columns, k)
        xdd = self.accelerometer.tick(k)
        obs = self.read(q_true, qd_true, deflection, t_s, self._columns, k)
        return obs._replace(xdd_tool_world_m_s2=xdd)

    def force_schedule(
        self, n_ticks: int, period_s: float, dt_s: float
    ) -> tuple[list[int], list[float]]:
        """No samples: the force is read continuously at each tick."""
        return [-1] * n_ticks, [0.0] * n_ticks

    def sample_force(self, t_s: float) -> None:
        """Never called (no samples)."""


def ideal_sensors(setup: SensorSetup) -> IdealSensors:
    """Ideal sensors for a run: the plant's own sensor stiffness and tool mass (the scenario's
    ``sensors.force_stiffness_N_per_m`` and ``sensors.tool_mass_kg`` where set)."""
    s, lay = setup.config, setup.layout
    sensors = IdealSensors(
        setup.arm,
        s.force_stiffness_N_per_m or lay.sensor_stiffness_N_per_m,
        lay.tool_mass_kg if s.tool_mass_kg is None else s.tool_mass_kg,
        setup.model.opt.gravity.copy(),
    )
    if s.accelerometer:
        sensors.accelerometer = Accelerometer(setup.arm, setup.period_s, 0.0, setup.seed)
    return sensors
