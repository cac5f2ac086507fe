"""The DD Arm II's sensors (thesis §6.7): resolvers, averaged velocity and the force sensor,
read through the controller's model of the arm."""

from __future__ import annotations

from typing import Any

import numpy as np

from ddarm.dynamics import ArmModel, Kinematics
from ddarm.sensing.accelerometer import Accelerometer
from ddarm.sensing.force_sensor import ForceSensor, ForceSensorParams
from ddarm.sensing.model import SensorSetup, slide_spans
from ddarm.sensing.moment import TipMomentSensor
from ddarm.sensing.observation import Observation, SensorColumns
from ddarm.sensing.resolver import Resolvers
from ddarm.sensing.tick import read_tool
from ddarm.sensing.velocity import AveragedVelocity, velocity_cycles


class SensorSuite:
    """Resolvers, averaged velocity and force sensor, read through the controller's model: a
    :class:`~ddarm.sensing.model.SensorModel`.

    Each sensor runs its own compiled kernel (:meth:`Resolvers.tick`,
    :meth:`AveragedVelocity.tick`, :meth:`ForceSensor.sample`); Pinocchio supplies the pose,
    Jacobian and gravity torques at the readings, and :func:`~ddarm.sensing.tick.read_tool`
    turns them into the tool's position, velocity and world-frame force. Those are a function
    of the readings alone, so a tick whose readings equal the last tick's (quantized resolvers
    on a still arm) reuses them: the same values, bit for bit, without calling Pinocchio.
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
        self.force_gain_N_per_m = force.params.stiffness_N_per_m
        # (3,) [N] added to the rotated reading: the tool weight, as the force it applies
        self.weight_compensation_N = force.params.tool_mass_kg * np.asarray(gravity_world_m_s2)
        self._deflection = np.zeros(3)
        self._bound: tuple[Any, ...] = ()
        #: a bias and drift fault on the world-frame reading: (direction (3,), bias [N],
        #: drift [N/s]), or None
        self.force_offset: tuple[np.ndarray, float, float] | None = None
        #: Reuse Pinocchio's values on a tick whose readings equal the last tick's (the same
        #: bits either way; False calls Pinocchio every tick, for benchmarks and tests).
        self.reuse_unchanged = True
        #: Pinocchio's J and H at the last readings, for a tick that reads the same (its g is
        #: the last row of the gravity column)
        self.model_at_reading = (np.zeros((6, 6)), np.eye(4))
        #: the columns :meth:`start` returned (None before it)
        self.columns: SensorColumns | None = None
        #: an accelerometer at the tool (``sensors.accelerometer``), or None
        self.accelerometer: Accelerometer | None = None
        #: the inertial reading removed in software (``sensors.inertial_compensation``): None,
        #: "accelerometer" or "model"
        self.inertial_compensation: str | None = None
        #: the force sensor's torque channels (``sensors.moment``), or None
        self.moment: TipMomentSensor | None = None

    def reset(self, q_true: np.ndarray, deflection_m: np.ndarray) -> None:
        """Start of run: the arm at rest at ``q_true``, a first force sample taken at t = 0."""
        self.velocity.reset(self.resolvers.reset(q_true))
        self.force.reset(deflection_m, 0.0)

    def start(
        self, q_true: np.ndarray, qd_true: np.ndarray, deflection_m: np.ndarray, n_ticks: int
    ) -> SensorColumns:
        """Read from now on the views ``q_true`` (one per arm joint) and ``deflection_m`` (3,)
        of the plant's state (the true velocity ``qd_true`` is not measured), into fresh columns of
        ``n_ticks`` rows, which are returned."""
        self._deflection = deflection_m
        c = self.columns = SensorColumns.zeros(n_ticks, len(q_true))
        self.resolvers.bind(q_true, c.q)
        self.velocity.bind(c.q, c.qd)
        if self.accelerometer is not None:
            assert c.xdd_tool_world_m_s2 is not None
            self.accelerometer.bind(q_true, qd_true, c.xdd_tool_world_m_s2)
        if self.moment is not None:
            assert c.m_world_Nm is not None
            self.moment.bind(c.m_world_Nm)
        # Everything observe() reads, looked up once: the 300 Hz path unpacks one tuple.
        self._bound = (
            self.resolvers.tick,
            self.velocity.tick,
            (c.q, c.qd),
            self.arm.evaluate,
            self.force,
            self.weight_compensation_N,
            (c.x_tool_world_m, c.xd_tool_world_m_s, c.f_world_N, c.gravity_Nm),
            c.force_age_s,
            # the faults' per-tick work, None without them (looked up once, here)
            self.force.release if self.force.delayed else None,
            self.force_offset,
            self.accelerometer.tick if self.accelerometer is not None else None,
        )
        return c

    def observe(self, k: int, t_s: float) -> Observation:
        """Read all sensors at tick ``k``, time ``t_s``; the readings go to row k of the
        columns :meth:`start` returned, and the observation holds views of that row."""
        (
            resolvers,
            velocity,
            (q_all, qd_all),
            evaluate,
            force,
            weight,
            (x_all, xd_all, f_all, g_all),
            age_all,
            release,
            offset,
            accelerate,
        ) = self._bound
        xdd = accelerate(k) if accelerate is not None else None
        changed = resolvers(k)
        velocity(k)
        if release is not None:
            release(t_s)
        q, qd = q_all[k], qd_all[k]
        if changed or not k or not self.reuse_unchanged:
            J, g, H = evaluate(q)
            self.model_at_reading = J, H
        else:  # the same readings as last tick: the model's values are those of last tick
            J, H = self.model_at_reading
            g = g_all[k - 1]
        read_tool(H, J, qd, force.held_N, weight, g, k, x_all, xd_all, f_all, g_all)
        if offset is not None:
            direction, bias, drift = offset
            f_all[k] += (bias + drift * t_s) * direction
        if self.inertial_compensation is not None:
            self._compensate_inertia(k, xdd, xd_all, f_all)
        x = x_all[k]
        age = age_all[k] = t_s - force.held_time_s
        m = self.moment.tick(k) if self.moment is not None else None
        return Observation(
            t_s,
            q,
            qd,
            x,
            xd_all[k],
            f_all[k],
            age,
            Kinematics(x, H[:3, :3], J, g_all[k]),
            xdd,
            m,
        )

    def _compensate_inertia(
        self, k: int, xdd: np.ndarray | None, xd_all: np.ndarray, f_all: np.ndarray
    ) -> None:
        """Remove the tool's inertial reading from row ``k``: the spring that carries the tool
        also accelerates it, so the reading (the force the tool applies) holds m a beside the
        force on the environment, a from the accelerometer or the model's differenced
        velocity."""
        if self.inertial_compensation == "accelerometer":
            assert xdd is not None
            a = xdd
        else:
            a = (xd_all[k] - xd_all[k - 1]) / self.velocity.period_s if k else np.zeros(3)
        f_all[k] -= self.force.params.tool_mass_kg * a

    def force_schedule(
        self, n_ticks: int, period_s: float, dt_s: float
    ) -> tuple[list[int], list[float]]:
        """Where each tick's last force sample falls (:meth:`ForceSensor.schedule`)."""
        return self.force.schedule(n_ticks, period_s, dt_s)

    def sample_force(self, t_s: float) -> None:
        """Take a force sample at ``t_s`` from the bound deflection view (and the moment's,
        with the torque channels)."""
        self.force.sample(self._deflection, t_s)
        if self.moment is not None:
            self.moment.sample()


#: The dropout fault's random stream: apart from the noise's, so that a run without it is
#: the same, bit for bit, as before faults existed.
DROPOUT_STREAM = 0xD509


def dd_arm_force_sensor(setup: SensorSetup) -> ForceSensor:
    """The force sensor of a run: the sample's phase (when the scenario leaves it unset) and
    its noise are drawn from the run's seed; the faults' (:mod:`ddarm.plant.faults`) noise scale,
    calibration, latency and dropout (its losses drawn from the seed too) applied."""
    s, lay, faults = setup.config, setup.layout, setup.faults
    rng = np.random.default_rng(np.random.SeedSequence(setup.seed))
    phase = (
        s.force_phase_s
        if s.force_phase_s is not None
        else float(rng.uniform(0, 1 / s.force_rate_hz))
    )
    n_samples = int(np.ceil(setup.duration_s * s.force_rate_hz)) + 2
    noise_N = s.force_noise_N * (faults.force_noise_scale if faults is not None else 1.0)
    noise = rng.normal(0.0, noise_N, size=(n_samples, 3))
    dropped = None
    if faults is not None and faults.force_dropout_p > 0:
        lost = np.random.default_rng([setup.seed, DROPOUT_STREAM])
        dropped = lost.random(n_samples) < faults.force_dropout_p
    params = ForceSensorParams(
        stiffness_N_per_m=s.force_stiffness_N_per_m or lay.sensor_stiffness_N_per_m,
        rate_hz=s.force_rate_hz,
        phase_s=phase,
        noise_N=noise_N,
        tool_mass_kg=lay.tool_mass_kg if s.tool_mass_kg is None else s.tool_mass_kg,
        calibration=faults.force_calibration if faults is not None else 1.0,
        latency_s=faults.force_latency_ms * 1e-3 if faults is not None else 0.0,
    )
    return ForceSensor(params, noise, dropped)


def dd_arm_sensors(setup: SensorSetup) -> SensorSuite:
    """The sensors the real controller had (§6.7), with the scenario's ``[sensors]`` and
    its faults."""
    s, faults = setup.config, setup.faults
    bits = s.resolver_bits
    if faults is not None and faults.resolver_bits is not None:
        bits = faults.resolver_bits
    suite = SensorSuite(
        setup.arm,
        Resolvers(slide_spans(setup.model, setup.layout), bits),
        AveragedVelocity(velocity_cycles(s.velocity_cycles, setup.layout), setup.period_s),
        dd_arm_force_sensor(setup),
        setup.model.opt.gravity.copy(),
    )
    if s.accelerometer:
        suite.accelerometer = Accelerometer(
            setup.arm, setup.period_s, s.accelerometer_noise_m_s2, setup.seed
        )
    if faults is not None and (faults.force_bias_N or faults.force_drift_N_per_s):
        direction = np.asarray(setup.fault_direction_world, dtype=float)
        suite.force_offset = (direction, faults.force_bias_N, faults.force_drift_N_per_s)
    if s.inertial_compensation != "none":
        suite.inertial_compensation = s.inertial_compensation
    if s.moment:
        if setup.data is None:
            raise ValueError("the torque channels (sensors.moment) read the plant's contacts: "
                             "the sensor setup has no plant data")  # fmt: skip
        n_ticks = round(setup.duration_s / setup.period_s) + 1
        suite.moment = TipMomentSensor(
            setup.model, setup.data, setup.layout, s.moment_noise_Nm, n_ticks, setup.seed
        )
    return suite
