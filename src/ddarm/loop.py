"""The fixed-rate control loop: sensors → controller → torques → physics, one row per tick."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from ddarm.control import Controller
from ddarm.dynamics import ArmModel
from ddarm.errors import RunFailedError, ScenarioError
from ddarm.plant import EnvironmentSpec, Plant, compose_model
from ddarm.plant.actuation import command_torque
from ddarm.reference import DIRECTIONS, ForceProfile, PositionPath, References
from ddarm.runlog import Recorder, RunLog
from ddarm.scenario import ResolvedScenario
from ddarm.sensing import AveragedVelocity, ForceSensor, ForceSensorParams, Resolvers, SensorSuite


@dataclass
class Simulation:
    """Everything one run needs, built from a resolved scenario by :func:`build`."""

    resolved: ResolvedScenario
    plant: Plant
    arm: ArmModel
    sensors: SensorSuite
    controller: Controller
    references: References
    n_ticks: int
    substeps: int
    period_s: float
    disturbance_ticks: list[tuple[int, int, int, np.ndarray]]  # (first, last+1, body, force)


def build(resolved: ResolvedScenario) -> Simulation:
    """Compose the plant, the controller's model, the sensors and the references."""
    sc = resolved.scenario
    ideal = sc.plant.ideal
    imp = sc.plant.imperfections
    ep = sc.plant.environment_params
    model = compose_model(
        sc.plant.model,
        EnvironmentSpec(
            sc.plant.environment, ep.stiffness_N_per_m, ep.damping_Ns_per_m, ep.mass_kg
        ),
        timestep_s=sc.plant.timestep_s,
        integrator=sc.plant.integrator,
        torque_scale=1.0 if ideal else imp.torque_scale,
    )
    plant = Plant(model)
    arm = ArmModel(
        sc.plant.model, tool_mass_error_kg=0.0 if ideal else imp.model_tool_mass_error_kg
    )
    try:
        q0 = arm.inverse_kinematics(np.array(sc.start.tool_world_m), np.array(sc.start.wrist_rad))
    except ValueError as exc:
        raise ScenarioError(resolved.source, [("start.tool_world_m", str(exc))]) from None
    plant.set_arm(q0)

    period = 1.0 / sc.loop.rate_hz
    substeps = round(period / sc.plant.timestep_s)
    n_ticks = round(sc.duration_s / period)
    rng = np.random.default_rng(np.random.SeedSequence(sc.seed))
    s = sc.sensors
    phase = (
        s.force_phase_s
        if s.force_phase_s is not None
        else float(rng.uniform(0, 1 / s.force_rate_hz))
    )
    n_samples = int(np.ceil(sc.duration_s * s.force_rate_hz)) + 2
    noise = rng.normal(0.0, s.force_noise_N, size=(n_samples, 3))
    lay = plant.layout
    fparams = ForceSensorParams(
        stiffness_N_per_m=s.force_stiffness_N_per_m or lay.sensor_stiffness_N_per_m,
        rate_hz=s.force_rate_hz,
        phase_s=phase,
        noise_N=s.force_noise_N,
        tool_mass_kg=lay.tool_mass_kg if s.tool_mass_kg is None else s.tool_mass_kg,
    )
    spans = np.array(
        [
            (model.jnt_range[j, 1] - model.jnt_range[j, 0])
            if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE
            else 2 * np.pi
            for j in model.dof_jntid[lay.arm_dof]
        ]
    )
    sensors = SensorSuite(
        arm,
        Resolvers(spans, s.resolver_bits),
        AveragedVelocity(s.velocity_cycles, period),
        ForceSensor(fparams, noise),
        model.opt.gravity.copy(),
    )
    sensors.reset(plant.data.qpos[lay.arm_qpos], plant.sensor_deflection_m())

    x0 = arm.tool_position(q0)
    r = sc.reference
    waypoints = np.array([x0, *r.path.waypoints_world_m], dtype=float)
    force = None
    if r.force is not None:
        seg = r.force.segments
        force = ForceProfile(
            tuple(x.start_s for x in seg),
            tuple(x.force_N for x in seg),
            tuple(x.rate_N_per_s for x in seg),
            DIRECTIONS[r.force.direction],
        )
    refs = References(
        force,
        PositionPath(waypoints, r.path.speed_m_per_s, r.path.accel_m_per_s2),
        np.array(sc.start.wrist_rad),
        r.force.axes if r.force is not None else None,
    )

    dist = []
    for dd in sc.disturbances:
        body = lay.env_body if dd.body == "surface" else lay.tool_body
        if body < 0:
            raise ScenarioError(
                resolved.source,
                [("disturbances.body", "'surface' needs an environment other than 'none'")],
            )
        first = int(np.ceil(dd.start_s / period - 1e-9))
        last = int(np.ceil((dd.start_s + dd.duration_s) / period - 1e-9))
        dist.append((first, max(last, first + 1), body, np.array(dd.force_N, dtype=float)))

    controller = resolved.make_controller(arm)
    controller.reset()
    return Simulation(
        resolved, plant, arm, sensors, controller, refs, n_ticks, substeps, period, dist
    )


def run(sim: Simulation, progress: Callable[[int, int], None] | None = None) -> RunLog:
    """Run ``sim`` to the end, or to the tick where it fails.

    Returns the run's log; a failed run's log holds every tick up to the failure and carries
    the error in ``RunLog.error`` (the caller writes it, then reports the failure).

    One tick: the sensors write their readings to row k of their columns and hand the
    controller an :class:`~ddarm.sensing.Observation` of views of that row; the controller's
    command is mapped to torques, clamped and written to the motors by one compiled call,
    which also records it; the physics then steps the tick's substeps, split at the force
    sample when one falls inside the tick.
    """
    plant, sensors, ctrl = sim.plant, sim.sensors, sim.controller
    m, d = plant.model, plant.data
    lay = plant.layout
    # Views of MjData's memory, made once: they follow the state as it is stepped.
    qpos, qvel, xfrc, motors = d.qpos, d.qvel, d.xfrc_applied, d.ctrl
    n, nsub, period = sim.n_ticks, sim.substeps, sim.period_s
    refs = sim.references.schedule(n, period)
    sample_step, sample_time = sensors.force.schedule(n, period, plant.dt_s)
    readings = sensors.start(qpos[lay.arm_qpos], qpos[lay.sensor_qpos], n)
    rec = Recorder(n, m.nq, m.nv, readings)
    rec_qpos, rec_qvel, rec_tau, rec_f = rec.qpos, rec.qvel, rec.tau_Nm, rec.force_cmd_world_N
    rec_mode, rec_contacts = rec.mode.append, rec.contacts.append
    limit = plant.torque_limit_Nm
    # tick -> [(body, force)]: the disturbances switched on or off at that tick
    switches: dict[int, list[tuple[int, np.ndarray]]] = {}
    for first, last, body, f in sim.disturbance_ticks:
        switches.setdefault(first, []).append((body, f))
        switches.setdefault(last, []).append((body, np.zeros(3)))
    error: RunFailedError | None = None
    every = max(1, n // 100)
    observe, sample, compute = sensors.observe, sensors.sample_force, ctrl.compute
    step, check = mujoco.mj_step, plant.check_stable
    wall0 = time.perf_counter()
    try:
        for k in range(n):
            t = k * period
            obs = observe(k, t)
            cmd = compute(obs, refs.sample(k))
            kin = obs.kin
            status = command_torque(
                cmd.tau_joint_Nm, kin.gravity_Nm, cmd.force_world_N, kin.J_tool_world, limit,
                motors, k, rec_tau, rec_f,
            )  # fmt: skip
            if status:  # a clamp, or a non-finite torque (then nothing reached the motors)
                plant.account(
                    status, cmd.tau_joint_Nm, kin.gravity_Nm, cmd.force_world_N, kin.J_tool_world
                )
            if k in switches:
                for body, f in switches[k]:
                    xfrc[body, :3] = f
            rec_qpos[k] = qpos
            rec_qvel[k] = qvel
            rec_contacts(d.ncon)
            rec_mode(ctrl.mode)  # last: the tick is recorded (Recorder.filled)
            j = sample_step[k]
            if j < 0:
                step(m, d, nsub)
            else:  # split the tick at the force sample
                if j:
                    step(m, d, j)
                sample(sample_time[k])
                if j < nsub:
                    step(m, d, nsub - j)
            check(t)
            if progress is not None and k % every == 0:
                progress(k, n)
    except RunFailedError as exc:
        error = exc
    wall = time.perf_counter() - wall0
    if progress is not None:
        progress(rec.filled, n)
    return rec.finish(sim, refs, wall, error)
