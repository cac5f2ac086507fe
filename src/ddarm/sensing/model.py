"""The sensor-model protocol: what the loop asks of the sensors, shipped or a user's.

A run's sensors are built by a factory, ``(SensorSetup) -> SensorModel``: the shipped
:func:`~ddarm.sensing.suite.dd_arm_sensors` (resolvers, averaged velocity, the sampled and
noisy force sensor: what the real controller saw, §6.7) and
:func:`~ddarm.sensing.ideal.ideal_sensors` (the true state, the true force, every tick),
chosen by the scenario key ``sensors.model``, or a user's factory passed to
``ddarm.Simulation(scenario, sensors=...)``. The factory is called again when a run is reset
with another seed, so the noise is drawn anew.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import mujoco
import numpy as np

from ddarm.dynamics import ArmModel

if TYPE_CHECKING:
    from ddarm.sensing.observation import Observation, SensorColumns


@dataclass(frozen=True)
class SensorSetup:
    """What a sensor factory may use: the controller's model of the arm, the compiled plant
    model and its layout (indices of the arm joints, the sensor slides and the tool), the loop
    period, the scenario's ``[sensors]`` table, the run's seed and duration, and its faults."""

    arm: ArmModel
    model: mujoco.MjModel
    layout: Any  # ddarm.plant.ArmLayout
    period_s: float
    config: Any  # ddarm.scenario.schema.SensorConfig
    seed: int
    duration_s: float
    #: the scenario's ``[faults]`` (ddarm.scenario.schema.FaultConfig; None: no fault) and
    #: the world direction its force bias and drift act along
    faults: Any = None
    fault_direction_world: tuple[float, float, float] = (0.0, 0.0, -1.0)
    #: the plant's ``mujoco.MjData``, for a sensor that reads the contacts (the torque
    #: channels, :mod:`ddarm.sensing.moment`); None where there is no plant
    data: Any = None


class SensorModel(Protocol):
    """The loop's sensors. Per run: :meth:`reset` at the start state, :meth:`start` with
    views of the plant's true state; per tick k: :meth:`observe` writes the readings to row k
    of the columns and returns the controller's :class:`Observation` of them; within a tick
    the loop splits the physics at the force sample :meth:`force_schedule` gives and calls
    :meth:`sample_force` there.

    ``force_gain_N_per_m`` (k_s) and ``weight_compensation_N`` (3,) define the run log's true
    force: k_s × deflection in the true tool frame plus the compensated weight.
    """

    force_gain_N_per_m: float
    weight_compensation_N: np.ndarray

    def reset(self, q_true: np.ndarray, deflection_m: np.ndarray) -> None: ...

    def start(
        self, q_true: np.ndarray, qd_true: np.ndarray, deflection_m: np.ndarray, n_ticks: int
    ) -> SensorColumns: ...

    def observe(self, k: int, t_s: float) -> Observation: ...

    def force_schedule(
        self, n_ticks: int, period_s: float, dt_s: float
    ) -> tuple[list[int], list[float]]: ...

    def sample_force(self, t_s: float) -> None: ...


def slide_spans(model: mujoco.MjModel, layout: Any) -> np.ndarray:
    """Each arm joint's resolver span (joints,): one turn for a hinge, the travel for a slide."""
    return np.array(
        [
            (model.jnt_range[j, 1] - model.jnt_range[j, 0])
            if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE
            else 2 * np.pi
            for j in model.dof_jntid[layout.arm_dof]
        ]
    )
