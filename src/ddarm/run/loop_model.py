"""The sampled-data loop model of a built simulation (:class:`~ddarm.analysis.sampled.
SampledLoop`, the mathematics): its plant's fourth-order parameters, its loop rate, its force
sensor's schedule, its velocity window and its law's filters, read off the simulation; and
the :class:`~ddarm.control.loop_model.LoopModel` the run hands a law that schedules on it."""

from __future__ import annotations

from math import gcd

import numpy as np

from ddarm.analysis.sampled import SampledLoop, stiffness_schedule
from ddarm.control.filters import DiscreteFilter
from ddarm.run.plant_params import BuiltSimulation, fourth_order_of, plant_arm_inertia
from ddarm.sensing.velocity import velocity_cycles


def loop_model(sim: BuiltSimulation) -> SampledLoop:
    """The sampled-data loop of a built simulation (see :func:`ddarm.run.models.sampled_loop`):
    what a law that schedules its gains on the model is handed (:class:`SimulationLoopModel`)."""

    rs = sim.resolved
    sc = rs.scenario
    params = fourth_order_of(sim)
    m, lay = sim.plant.model, sim.plant.layout
    T = sim.period_s
    # the pattern: the ticks over which the sample times repeat (3 at 300 / 400 Hz)
    loop_hz, sensor_hz = round(sc.loop.rate_hz), round(sc.sensors.force_rate_hz)
    ticks = loop_hz // gcd(loop_hz, sensor_hz) if loop_hz == sc.loop.rate_hz else 1
    steps, _times = sim.sensors.force_schedule(ticks, T, sim.plant.dt_s)
    offsets = tuple(None if j < 0 else j * sim.plant.dt_s for j in steps)
    kv = getattr(rs.gains, "kv_Ns_per_m", 10.0)
    core = getattr(sim.controller, "core", None)  # an explicit force law's: its own filter
    cycles = velocity_cycles(sc.sensors.velocity_cycles, lay)
    # The joint whose window the force axis' velocity has: the DD Arm II's z slide (joint 3);
    # on an arm whose force drives every joint, its longest window among them (the slowest
    # lag: the same on all seven of the Panda's scenarios)
    z = 2 if lay.held_joints else int(np.argmax(cycles[: lay.force_joints]))
    n = int(cycles[z])
    # the plant's viscous damping along the force: the DD Arm II's z slide's; on an arm whose
    # force drives every joint, its joints' damping D seen at the tool along n, through the
    # inertia-weighted inverse of m_A's (presets.arm_mass_along_force): nᵀ J̄ᵀ D J̄ n with
    # J̄ = M⁻¹ J_vᵀ (J_v M⁻¹ J_vᵀ)⁻¹ (the Panda's is zero: its joints have Coulomb friction,
    # which no linear model holds)
    if lay.held_joints:
        c1_plant = float(m.dof_damping[lay.arm_dof.start + 2])
    else:
        M, Jv = plant_arm_inertia(sim)
        MinvJt = np.linalg.solve(M, Jv.T)
        u = MinvJt @ np.linalg.solve(Jv @ MinvJt, sim.references.at(0.0).force_direction_world)
        c1_plant = float(u @ (m.dof_damping[lay.arm_dof] * u))
    # the sensors' own 1 / (n T) per joint; a model without a window: 1 / (n T)
    inv_span = getattr(getattr(sim.sensors, "velocity", None), "inv_span_s", None)
    integrator = getattr(core, "_integrator", None) or DiscreteFilter([1.0], [1.0, 0.0], T)
    return SampledLoop(
        plant=params,
        c1_plant_Ns_per_m=c1_plant,
        period_s=T,
        sample_offsets_s=offsets,
        velocity_cycles=n,
        torque_scale=1.0 if sc.plant.ideal else sc.plant.imperfections.torque_scale,
        kv_Ns_per_m=float(kv),
        integrator_b=tuple(float(v) for v in integrator.b),
        integrator_a=tuple(float(v) for v in integrator.a),
        velocity_gain_per_s=float(inv_span[z]) if inv_span is not None else 1.0 / (n * T),
        k_fd_s=float(getattr(rs.gains, "k_fd", 0.0)),
        filter_a_rad_s=float(getattr(rs.gains, "filter_a_rad_s", 10.0)),
    )


class SimulationLoopModel:
    """The :class:`~ddarm.control.loop_model.LoopModel` of a built simulation, built when a law
    first asks (at its reset, before the first tick)."""

    def __init__(self, sim: BuiltSimulation) -> None:
        self._sim = sim
        self._model: SampledLoop | None = None

    @property
    def model(self) -> SampledLoop:
        if self._model is None:
            self._model = loop_model(self._sim)
        return self._model

    @property
    def sensor_stiffness_N_per_m(self) -> float:
        return self.model.plant.k2

    def stability_limits(
        self, law: str, stiffnesses_N_per_m: tuple[float, ...]
    ) -> tuple[float | None, ...]:
        return stiffness_schedule(self.model, law, stiffnesses_N_per_m)
