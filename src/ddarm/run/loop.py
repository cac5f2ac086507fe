"""The fixed-rate control loop, steppable: sensors → controller → torques → physics, one row
per tick.

:class:`Simulation` is a run: build it from a resolved scenario, :meth:`~Simulation.reset` it
(optionally with another seed), then either :meth:`~Simulation.step` it one 300 Hz tick at a
time (with its own controller, or with a command from an outside agent) or
:meth:`~Simulation.run` it to the end; :meth:`~Simulation.log` is the run so far. Both paths
go through the same tick function, so a stepped run and a run to the end give the same bits.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import replace
from typing import Any

import numpy as np
from pydantic import ValidationError

from ddarm.control import Command, Controller, Mode, ref_of
from ddarm.control.posture import PostureGains, PostureHold
from ddarm.core import toollogs
from ddarm.dynamics import ArmModel
from ddarm.errors import (
    ControllerFailedError,
    InputError,
    RunFailedError,
    RunInterruptedError,
    ScenarioError,
)
from ddarm.plant import EnvironmentSpec, Plant, ToolSpec, compose_model
from ddarm.plant.compose import arm_structure
from ddarm.plant.environments import environment_provenance
from ddarm.plant.faults import PlantFaults
from ddarm.results.recorder import Recorder, RunContext
from ddarm.results.runlog import RunLog
from ddarm.run import compiled_tick
from ddarm.run.perception import Perception, perceiving_law
from ddarm.run.reference import ForceProfile, PositionPath, References, ReferenceSchedule
from ddarm.scenario import ResolvedScenario, load_scenario
from ddarm.scenario.problems import validation_problems
from ddarm.sensing import SENSOR_MODELS, Observation, SensorFactory, SensorModel, SensorSetup

_FORCE_SHAPE = (3,)


def _check_telemetry(values: object, names: tuple[str, ...]) -> None:
    """A law's first telemetry_values(): one float per name of its telemetry."""
    try:
        n = len(values)  # type: ignore[arg-type]
    except TypeError:
        n = -1
    if n != len(names):
        got = f"{n} values" if n >= 0 else f"a {type(values).__name__}"
        raise ValueError(
            f"telemetry_values() must return a sequence of {len(names)} floats, one per name of "
            f"its telemetry {names}; got {got}"
        )


_F64 = np.dtype(np.float64)


def _as_command(cmd: object, tau_shape: tuple[int], t: float, law: str) -> Command:
    """A command that is not Command(force (3,), tau (one per joint,)) of float64 arrays:
    the same with its real arrays (integers, float32) as float64, else the law's failure
    saying what is wrong (a tuple of another length, an array of strings, a wrong shape)."""
    if not (isinstance(cmd, tuple) and hasattr(cmd, "force_world_N")):
        what = f"a tuple of {len(cmd)} items" if isinstance(cmd, tuple) else type(cmd).__name__
        raise ControllerFailedError(
            t, law, f"expected a ddarm.Command(force_world_N, tau_joint_Nm), got {what}"
        )
    parts, arrays = [], []
    for name, shape in (("force_world_N", _FORCE_SHAPE), ("tau_joint_Nm", tau_shape)):
        value = getattr(cmd, name, None)
        got, dtype = getattr(value, "shape", None), getattr(value, "dtype", None)
        if got is None or dtype is None:
            parts.append(f"{name} must be a float array of shape {shape}, got "
                         f"{type(value).__name__}")  # fmt: skip
        elif got != shape:
            parts.append(f"{name} must be an array of shape {shape}, got shape {got}")
        elif dtype.kind not in "iuf":
            parts.append(f"{name} must be an array of real numbers (float64), got dtype {dtype}")
        else:
            arrays.append(np.asarray(value, dtype=np.float64))
    if parts:
        raise ControllerFailedError(t, law, "; ".join(parts))
    return Command(arrays[0], arrays[1])


#: One tick: (k, the observation of tick k, an outside command or None) -> the observation
#: of tick k + 1 (None after the last tick).
Tick = Callable[[int, Observation, Command | None], Observation | None]


#: A run's log in memory, per tick [bytes]: its columns (8 (nq + nv) + 498 bytes a tick in
#: run.npz's arrays, measured) held about three times at the peak (the recorder and sensor
#: columns during the run, the log's arrays, the compressed npz being written).
LOG_PEAK_FACTOR = 3
LOG_FIXED_BYTES_PER_TICK = 498
#: The share of the machine's memory a run's log may take.
LOG_MEMORY_SHARE = 0.25


def memory_budget_bytes() -> int:
    """The memory a run's log may take: LOG_MEMORY_SHARE of the machine's physical memory."""
    try:
        total = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        total = 8 * 2**30
    return int(LOG_MEMORY_SHARE * total)


def log_bytes(n_ticks: int, nq: int, nv: int) -> int:
    """The peak memory of a run's log of ``n_ticks`` (see LOG_PEAK_FACTOR)."""
    return LOG_PEAK_FACTOR * n_ticks * (8 * (nq + nv) + LOG_FIXED_BYTES_PER_TICK)


def check_memory(n_ticks: int, nq: int, nv: int, source: str) -> None:
    """Refuse, before it starts, a run whose log would not fit in memory (it replaces the
    old fixed cap of 600 s): the size is known from the ticks and the model."""
    need, budget = log_bytes(n_ticks, nq, nv), memory_budget_bytes()
    if need > budget:
        raise ScenarioError(
            source,
            [(
                "duration_s",
                f"the run's log would take about {need / 2**30:.2f} GiB in memory ({n_ticks} "
                f"ticks at {log_bytes(1, nq, nv)} bytes a tick), more than the "
                f"{budget / 2**30:.2f} GiB allowed ({LOG_MEMORY_SHARE:.0%} of this machine's "
                "memory): shorten duration_s or lower loop.rate_hz",
            )],
        )  # fmt: skip


class Simulation:
    """One run of a resolved scenario, steppable.

    ``controller`` replaces the scenario's law (its provenance then names the law that runs);
    ``sensors`` is a sensor factory (:mod:`ddarm.sensing.model`) replacing the scenario's
    ``sensors.model``.
    The constructor composes the plant, the controller's model, the references and the
    controller; :meth:`reset` (called by the first :meth:`step` or :meth:`run` if not before)
    puts the arm at its start and the sensors and controller at their initial state.
    """

    #: Run to the end through the tick compiled whole where the law and sensors allow
    #: (:mod:`ddarm.run.compiled_tick`: the same bits); False takes the general tick always.
    compiled = True

    def __init__(
        self,
        resolved: ResolvedScenario | str | os.PathLike[str],
        controller: Controller | None = None,
        sensors: SensorFactory | None = None,
    ) -> None:
        if not isinstance(resolved, ResolvedScenario):  # a scenario name or file
            resolved = load_scenario(resolved)
        self.resolved = resolved
        sc = resolved.scenario
        ideal = sc.plant.ideal
        imp = sc.plant.imperfections
        ep = sc.plant.environment_params
        model = compose_model(
            sc.plant.model,
            EnvironmentSpec(
                sc.plant.environment,
                ep.stiffness_N_per_m,
                ep.damping_Ns_per_m,
                ep.mass_kg,
                ep.friction,
                ep.tilt_deg,
                ep.radius_m,
                ep.condim,
                ep.clearance_m,
                ep.chamfer_width_m,
                ep.chamfer_angle_deg,
                ep.hole_depth_m,
            ),
            timestep_s=resolved.timestep_s,
            integrator=sc.plant.integrator,
            torque_scale=1.0 if ideal else imp.torque_scale,
            z_joint_damping_Ns_per_m=sc.plant.z_joint_damping_Ns_per_m,
            sensor_damping_Ns_per_m=sc.plant.sensor_damping_Ns_per_m,
            sensor_stiffness_N_per_m=sc.plant.sensor_stiffness_N_per_m,
            tool=ToolSpec(
                sc.plant.tool, sc.plant.tool_params.diameter_m, sc.plant.tool_params.length_m
            ),
        )
        self.plant = Plant(model)
        self.environment = environment_provenance(sc.plant.environment)
        faults = sc.faults
        try:
            self.plant_faults = PlantFaults(faults, self.plant) if faults.any else None
        except ValueError as exc:
            raise ScenarioError(resolved.source, [("faults", str(exc))]) from None
        tool_mass_error = 0.0 if ideal else imp.model_tool_mass_error_kg
        self.arm = ArmModel(
            sc.plant.model,
            tool_mass_error_kg=tool_mass_error + faults.model_tool_mass_error_kg,
            inertia_scale=1.0 + faults.model_inertia_error,
        )
        self.q0, self.posture = self._start_pose()
        self.period_s = 1.0 / sc.loop.rate_hz
        self.substeps = round(self.period_s / resolved.timestep_s)
        self.n_ticks = round(sc.duration_s / self.period_s)
        check_memory(self.n_ticks, self.plant.model.nq, self.plant.model.nv, resolved.source)
        self.references = self._references()
        self.disturbance_ticks = self._disturbances()
        self._sensor_factory = sensors or SENSOR_MODELS[sc.sensors.model]
        self.sensor_model: str = sc.sensors.model
        if sensors is not None:  # a user's factory: named by where it is defined
            where = getattr(sensors, "__module__", "?")
            self.sensor_model = f"{where}:{getattr(sensors, '__qualname__', repr(sensors))}"
        self.sensors: SensorModel = self._sensor_factory(self.sensor_setup())
        if controller is None:  # the scenario's own law: its provenance is the scenario's
            self._controller = resolved.make_controller(self.arm)
            self._bind(self._controller)
        else:
            self.controller = controller
        self._external_ticks = 0
        #: the mode recorded for ticks an outside agent commands (:meth:`step` with a command)
        self.external_mode = Mode.FORCE
        # The arm is at its start state now; reset() (at the first step() or run() unless
        # called before) binds the sensors and the tick, so until then the parts above may
        # still be changed (a test's patched controller, a benchmark's switches).
        self.plant.set_arm(self.q0)
        self._started = False
        self.error: RunFailedError | None = None
        self.tick_path: str | None = None  # set by run()

    @property
    def controller(self) -> Controller:
        """The law that runs. Setting another makes the provenance name it, and the run starts
        again at the next :meth:`step` or :meth:`run` (or :meth:`reset`)."""
        return self._controller

    @controller.setter
    def controller(self, law: Controller) -> None:
        period = getattr(law, "period_s", self.period_s)
        if abs(period - self.period_s) > 1e-12:
            raise InputError(
                f"the controller {type(law).__name__} was built for period_s = {period:.6g} s; "
                f"this scenario's loop runs at {1 / self.period_s:g} Hz: build it with "
                f"period_s = {self.period_s!r}"
            )
        self.resolved = self.resolved.with_controller(ref_of(type(law)), law.gains)
        self._controller = law
        self._bind(law)
        self._started = False

    def _bind(self, law: Controller) -> None:
        """Hand a law that schedules its gains on this simulation's sampled-data loop model
        (``needs_loop_model``) the model (built when the law first asks); refuse a law that
        selects only world axes when the force direction is off them."""
        off_axes = self.references.at(0.0).force_selection is not None
        if off_axes and not law.selects_any_direction:
            why = (
                f"{type(law).__name__} ({getattr(law, 'law', '?')}) selects the force along "
                'world axes only; give the direction as one ("-z"), or use an explicit force '
                "law (proportional, integral, ...), which selects along any unit vector"
            )
            raise ScenarioError(self.resolved.source, [("reference.force.direction", why)])
        if law.needs_loop_model:
            # lazy: the model's mathematics (python-control, scipy) only for a law that asks
            from ddarm.run.loop_model import SimulationLoopModel

            law.bind_loop_model(SimulationLoopModel(self))
        self.perception = self._perception(law)

    def _perception(self, law: Controller) -> Perception | None:
        """The camera of a scenario with ``[perception]``, feeding ``law``'s potential field
        (:mod:`ddarm.run.perception`); None without one."""
        sc = self.resolved.scenario
        if sc.perception is None:
            return None
        seen = perceiving_law(law)
        if seen is None or not seen.moving:
            why = (
                f"a camera watches moving obstacles: {type(law).__name__} "
                f"({getattr(law, 'law', '?')}) is no potential_field law, nor a supervisor "
                "whose approach is one, with an obstacle that moves"
            )
            raise ScenarioError(self.resolved.source, [("perception", why)])
        return Perception(sc.perception, seen, sc.seed, self.n_ticks)

    # -- construction -------------------------------------------------------------------------
    def _references(self) -> References:
        sc = self.resolved.scenario
        x0 = self.arm.tool_position(self.q0)
        r = sc.reference
        waypoints = np.array([x0, *r.path.waypoints_world_m], dtype=float)
        force = None
        if r.force is not None:
            seg = r.force.segments
            force = ForceProfile(
                tuple(x.start_s for x in seg),
                tuple(x.force_N for x in seg),
                tuple(x.rate_N_per_s for x in seg),
                r.force.direction_world,
            )
        return References(
            force,
            PositionPath(waypoints, r.path.speed_m_per_s, r.path.accel_m_per_s2, r.path.start_s),
            self._start_wrist() if self.posture is None else np.zeros(0),
            r.force.axes if r.force is not None else None,
        )

    def _start_wrist(self) -> np.ndarray:
        """The held wrist's joints at the start (3,) [rad]: ``start.wrist_rad`` with the pitch
        (j5) turned by ``start.misalignment_deg``."""
        start = self.resolved.scenario.start
        return np.array(start.wrist_rad) + np.array([0.0, np.radians(start.misalignment_deg), 0.0])

    def _start_pose(self) -> tuple[np.ndarray, PostureHold | None]:
        """The arm's start joints, and the posture hold of an arm whose every joint the
        Cartesian force drives (None for one whose laws hold a wrist, the DD Arm II)."""
        rs, lay = self.resolved, self.plant.layout
        sc = rs.scenario
        n, held = lay.n_arm, lay.held_joints  # the keys fit the arm: checked at load
        x0 = np.array(sc.start.tool_world_m) + np.array([*sc.start.misalignment_m, 0.0])
        try:
            if held:
                return self.arm.inverse_kinematics(x0, self._start_wrist()), None
            posture = sc.start.posture_rad or arm_structure(sc.plant.model).posture
            rest = np.array(posture) if posture is not None else np.zeros(n)
            R0 = self.arm.tool_pose(rest)[1]  # the tool keeps the posture's orientation
            q0 = self.arm.inverse_kinematics_pose(x0, R0, rest)
        except ValueError as exc:
            raise ScenarioError(rs.source, [("start.tool_world_m", str(exc))]) from None
        return q0, PostureHold(PostureGains(**sc.posture.model_dump()), R0, q0)

    def _disturbances(self) -> list[tuple[int, int, int, np.ndarray]]:
        """(first tick, last tick + 1, body, force) of each disturbance."""
        lay, period = self.plant.layout, self.period_s
        sc_env = self.resolved.scenario.plant.environment
        out = []
        for dd in self.resolved.scenario.disturbances:
            body = lay.env_body if dd.body == "surface" else lay.tool_body
            if body < 0:
                raise ScenarioError(
                    self.resolved.source,
                    [("disturbances.body", "'surface' needs an environment other than 'none'")],
                )
            if dd.body == "surface" and lay.contact_rendered:
                fixed = (
                    f"the {sc_env!r} surface is fixed geometry (MuJoCo's contact renders its "
                    "compliance): a force on it moves nothing; tap the 'tool' instead"
                )
                raise ScenarioError(self.resolved.source, [("disturbances.body", fixed)])
            first = int(np.ceil(dd.start_s / period - 1e-9))
            last = int(np.ceil((dd.start_s + dd.duration_s) / period - 1e-9))
            out.append((first, max(last, first + 1), body, np.array(dd.force_N, dtype=float)))
        return out

    def sensor_setup(self) -> SensorSetup:
        """What a sensor factory is given for this run."""
        sc = self.resolved.scenario
        force = sc.reference.force
        return SensorSetup(
            self.arm, self.plant.model, self.plant.layout, self.period_s, sc.sensors, sc.seed,
            sc.duration_s, sc.faults if sc.faults.any else None,
            force.direction_world if force is not None else (0.0, 0.0, -1.0), self.plant.data,
        )  # fmt: skip

    def set_start(self, **keys: Any) -> None:
        """Move the start: the scenario's ``start`` keys (``misalignment_m``,
        ``misalignment_deg``, ``tool_world_m``, ...) replaced by ``keys``, checked as a
        scenario's are (a :class:`~ddarm.errors.ScenarioError` naming the key). The arm's start
        joints and the references' first waypoint follow; the next :meth:`reset` (or
        :meth:`step`, :meth:`run`) starts there, and the log's scenario names the new start.
        Cheaper than building the simulation again (an agent's randomized start)."""
        rs = self.resolved
        start = rs.scenario.start
        try:
            moved = type(start).model_validate({**start.model_dump(), **keys})
        except ValidationError as exc:
            problems = validation_problems(exc, type(start), "start.")
            raise ScenarioError(rs.source, problems) from None
        self.resolved = replace(rs, scenario=rs.scenario.model_copy(update={"start": moved}))
        self.q0, self.posture = self._start_pose()
        self.references = self._references()
        self.plant.set_arm(self.q0)
        self._started = False

    # -- the run ------------------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> Observation:
        """Start the run again from the scenario's start, at rest; ``seed`` replaces the
        scenario's (the force sensor's noise and phase). Returns tick 0's observation."""
        self._restart(seed)
        return self._first_observation()  # type: ignore[return-value]

    def _restart(self, seed: int | None) -> None:
        """:meth:`reset` but tick 0's readings, which :meth:`_first_observation` takes (or the
        compiled tick, for a run to the end that takes it: its kernels read tick 0 too)."""
        reseed = self._started
        if seed is not None and seed != self.resolved.scenario.seed:
            sc = self.resolved.scenario.model_copy(update={"seed": int(seed)})
            self.resolved = replace(self.resolved, scenario=sc)
            reseed = True
        if reseed:  # new sensors: their noise (and phase) drawn from the seed
            self.sensors = self._sensor_factory(self.sensor_setup())
        if self.perception is not None:  # before its first frame, drawn from the seed
            self.perception.reset(self.resolved.scenario.seed)
        plant = self.plant
        if self.plant_faults is not None:
            self.plant_faults.reset()
        plant.set_arm(self.q0)
        plant.clamp_count = 0
        lay = plant.layout
        self.sensors.reset(plant.data.qpos[lay.arm_qpos], plant.sensor_deflection_m())
        self.controller.reset()
        n = self.n_ticks
        self._refs = self.references.schedule(n, self.period_s)
        qpos, qvel = plant.data.qpos, plant.data.qvel
        readings = self.sensors.start(
            qpos[lay.arm_qpos], qvel[lay.arm_dof], qpos[lay.sensor_qpos], n
        )
        self._recorder = Recorder(
            n, plant.model.nq, plant.model.nv, readings, self.controller.telemetry, lay.n_arm
        )
        self._tick = self._make_tick()
        self._k = 0
        self.error = None
        self.tool_messages: list[str] = []
        self.wall_time_s = 0.0
        self._obs: Observation | None = None
        self._unread = n > 0  # tick 0's readings not taken yet
        self._external_ticks = 0
        self._started = True

    def _first_observation(self) -> Observation | None:
        """Tick 0's observation, its readings taken now if not before."""
        if self._unread:
            self._obs = self.sensors.observe(0, 0.0)
            self._unread = False
        return self._obs

    def _ensure_started(self, observe: bool = True) -> None:
        if not self._started:
            self._restart(None)
        if observe:
            self._first_observation()

    @property
    def tick(self) -> int:
        """The number of ticks done so far."""
        return self._k if self._started else 0

    @property
    def done(self) -> bool:
        """The run has reached its duration, or failed."""
        return self._started and (self._k >= self.n_ticks or self.error is not None)

    @property
    def observation(self) -> Observation | None:
        """What the controller sees at the coming tick (None once the run is done)."""
        self._ensure_started()
        return None if self.done else self._obs

    def _make_tick(self) -> Tick:
        """The tick function, over locals bound once (the 300 Hz path looks nothing up).

        One tick: the controller's command (or the outside agent's) is mapped to torques,
        clamped and written to the motors by one compiled call, which also records it; the
        physics then steps the tick's substeps, split at the force sample when one falls
        inside the tick; the sensors then write the next tick's readings to their columns and
        hand back an :class:`~ddarm.sensing.Observation` of views of that row.
        """
        plant, sensors, ctrl = self.plant, self.sensors, self.controller
        d = plant.data
        # Views of MjData's memory, made once: they follow the state as it is stepped.
        qpos, qvel = d.qpos, d.qvel
        n, nsub, period = self.n_ticks, self.substeps, self.period_s
        refs = self._refs
        sample_step, sample_time = sensors.force_schedule(n, period, plant.dt_s)
        rec = self._recorder
        rec_qpos, rec_qvel, rec_tau, rec_f = rec.qpos, rec.qvel, rec.tau_Nm, rec.force_cmd_world_N
        rec_mode, rec_contacts = rec.mode.append, rec.contacts.append
        rec_law = rec.telemetry if len(rec.telemetry_names) else None
        law_values = ctrl.telemetry_values
        names = rec.telemetry_names
        switches = self.disturbance_switches()
        observe, sample, compute, ref_at = (
            sensors.observe,
            sensors.sample_force,
            ctrl.compute,
            refs.sample,
        )
        actuate, step, push, check = (
            plant.actuate,
            plant.stepper(),
            plant.apply_force,
            plant.check_stable,
        )
        external = self
        faulty = (
            self.plant_faults.before_step
            if self.plant_faults and self.plant_faults.active
            else None
        )

        law = ctrl.law
        tau_shape = (plant.layout.n_arm,)
        hold = self.posture

        def tick(k: int, obs: Observation, command: Command | None) -> Observation | None:
            t = k * period
            if command is None:
                try:
                    cmd = compute(obs, ref_at(k))
                    if rec_law is not None:
                        values = law_values()
                        if k == 0:
                            _check_telemetry(values, names)
                        rec_law[k] = values
                except RunFailedError:
                    raise
                except (Exception, SystemExit) as exc:  # a law's bug (or its exit): the run
                    # stops here, its log is kept
                    raise ControllerFailedError(t, law, f"{type(exc).__name__}: {exc}") from exc
            else:
                cmd = command
            try:
                f, tq = cmd.force_world_N, cmd.tau_joint_Nm
                ok = (
                    f.shape == _FORCE_SHAPE
                    and tq.shape == tau_shape
                    and f.dtype is _F64  # numpy's one float64 dtype: no comparison per tick
                    and tq.dtype is _F64
                )
            except AttributeError:
                ok = False
            if not ok:
                cmd = _as_command(cmd, tau_shape, t, law if command is None else "outside agent")
            kin = obs.kin
            tau = cmd.tau_joint_Nm
            if hold is not None:  # an arm whose force drives every joint: its orientation, posture
                tau = tau + hold(obs.q, obs.qd, kin.R_tool_world, kin.J_tool_world)
            actuate(
                tau, cmd.force_world_N, kin.gravity_Nm, kin.J_tool_world, k, rec_tau, rec_f
            )  # fmt: skip
            if faulty is not None:
                faulty(t)
            if k in switches:
                for body, f in switches[k]:
                    push(body, f)
            rec_qpos[k] = qpos
            rec_qvel[k] = qvel
            rec_contacts(d.ncon)
            rec_mode(ctrl.mode if command is None else external.external_mode)  # last: recorded
            j = sample_step[k]
            if j < 0:
                step(nsub)
            else:  # split the tick at the force sample
                if j:
                    step(j)
                sample(sample_time[k])
                if j < nsub:
                    step(nsub - j)
            check(t)
            return observe(k + 1, (k + 1) * period) if k + 1 < n else None

        if self.perception is None:
            return tick
        record, general = self.perception.record, tick

        def tick_seen(k: int, obs: Observation, command: Command | None) -> Observation | None:
            # the camera's frames delivered by the tick's time, its estimate recorded (the law
            # reads the same), then the tick
            record(k, k * period)
            return general(k, obs, command)

        return tick_seen

    def disturbance_switches(self) -> dict[int, list[tuple[int, np.ndarray]]]:
        """tick -> [(body, force)]: the disturbances switched on or off at that tick."""
        switches: dict[int, list[tuple[int, np.ndarray]]] = {}
        for first, last, body, f in self.disturbance_ticks:
            switches.setdefault(first, []).append((body, f))
            switches.setdefault(last, []).append((body, np.zeros(3)))
        return switches

    @property
    def recorder(self) -> Recorder:
        """The run's columns as the tick fills them."""
        self._ensure_started(observe=False)
        return self._recorder

    def step(self, command: Command | None = None) -> Observation | None:
        """Run one tick: with the simulation's controller, or with ``command`` (an outside
        agent's :class:`~ddarm.control.Command`: the Cartesian force at the tool and the joint
        torques added to it, gravity compensation added by the loop). Returns the next tick's
        observation, None after the last tick.

        A failure (:class:`~ddarm.errors.RunFailedError`: instability, a non-finite torque)
        is raised after it is kept in :attr:`error`; :meth:`log` then holds every tick up to it.
        """
        self._ensure_started()
        if self.done:
            raise RuntimeError(
                "the run is done" + (f" ({self.error})" if self.error else "") + "; reset() it"
            )
        wall0 = time.perf_counter()
        obs = self._obs
        assert obs is not None
        if command is not None:
            self._external_ticks += 1
        try:
            self._obs = self._tick(self._k, obs, command)
        except RunFailedError as exc:
            self.error = exc
            raise
        except KeyboardInterrupt:
            self.error = RunInterruptedError(self._k * self.period_s)
            raise
        finally:
            self.wall_time_s += time.perf_counter() - wall0
        self._k += 1
        return self._obs

    def run(
        self,
        progress: Callable[[int, int], None] | None = None,
        on_chunk: Callable[[int, int], None] | None = None,
        chunk_ticks: int | Sequence[int] = 0,
    ) -> RunLog:
        """Run to the end, or to the tick where it fails, and return the log (a failed run's
        log holds every tick up to the failure and carries the error in ``RunLog.error``).
        Ctrl-C (``KeyboardInterrupt``) stops the run and is raised on; :meth:`log` then holds
        the ticks done, with a :class:`~ddarm.errors.RunInterruptedError`.

        ``progress(k, n)`` is called about a hundred times; ``on_chunk(k0, k1)`` each time
        ``chunk_ticks`` more ticks are done, or, where ``chunk_ticks`` is a sequence, at each
        tick count it names (a checkpoint: :mod:`ddarm.results.checkpoint`)."""
        self._ensure_started(observe=False)
        n = self.n_ticks
        every = max(1, n // 100)
        if on_chunk is None:
            ends: list[int] = []
        elif isinstance(chunk_ticks, int):
            if chunk_ticks < 1:
                raise ValueError(f"chunk_ticks must be at least 1 with on_chunk, got {chunk_ticks}")
            ends = list(range(chunk_ticks, n + 1, chunk_ticks))
        else:
            ends = sorted(int(b) for b in chunk_ticks if 0 < b <= n)
        chunk = iter([*ends, -1])
        whole = None
        if self.compiled and self.error is None and self._k < n:
            whole = compiled_tick.make_tick(self, self._k, read_first=self._unread)
        if whole is None:
            tick, obs = self._tick, self._first_observation()
        else:  # the same bits, a few compiled calls a tick (tick 0's readings among them)
            tick, obs, self._unread = whole, None, False
        # which tick the last run() took: "compiled" (ddarm.run.compiled_tick) or "general"
        self.tick_path = "general" if whole is None else "compiled"
        wall0 = time.perf_counter()
        with toollogs.mujoco_messages() as mujoco_said:  # summarized, not streamed
            try:
                self._run_ticks(tick, obs, n, every, chunk, progress, on_chunk, wall0)
            finally:
                said = mujoco_said.summary()
                self.tool_messages = [said] if said else []
        return self.log()

    def _run_ticks(
        self,
        tick: Callable[..., Observation | None],
        obs: Observation | None,
        n: int,
        every: int,
        chunk: Iterator[int],
        progress: Callable[[int, int], None] | None,
        on_chunk: Callable[[int, int], None] | None,
        wall0: float,
    ) -> None:
        """The loop of :meth:`run`."""
        k_first = self._k if self.error is None else n
        start, end = 0, next(chunk)
        while 0 <= end <= k_first:  # chunks already done (a resumed simulation)
            start, end = end, next(chunk)
        try:
            for k in range(k_first, n):
                obs = tick(k, obs, None)  # None only after the last
                self._k = k + 1
                if progress is not None and k % every == 0:
                    progress(k, n)
                if k + 1 == end:
                    self.wall_time_s += time.perf_counter() - wall0  # writing is not run time
                    on_chunk(start, end)  # type: ignore[misc]  # set with the chunk ends
                    start, end = end, next(chunk)
                    wall0 = time.perf_counter()
        except RunFailedError as exc:
            self.error = exc
        except KeyboardInterrupt:  # Ctrl-C: stop, keep the ticks done, and pass it on
            self.error = RunInterruptedError(self._k * self.period_s)
            self.wall_time_s += time.perf_counter() - wall0
            raise
        self._obs = obs
        self.wall_time_s += time.perf_counter() - wall0
        if progress is not None:
            progress(self._recorder.filled, n)

    def columns(self, k0: int = 0, k1: int | None = None) -> dict[str, np.ndarray]:
        """The log's columns of ticks ``k0`` to ``k1`` (default: those done), copies."""
        self._ensure_started()
        return self._recorder.columns(self.context(), self._refs, k0, k1)

    def log(self) -> RunLog:
        """The run so far as a :class:`~ddarm.results.runlog.RunLog`."""
        self._ensure_started()
        log = self._recorder.finish(self.context(), self._refs, self.wall_time_s, self.error)
        return replace(log, tool_messages=tuple(self.tool_messages)) if self.tool_messages else log

    def context(self) -> RunContext:
        """What the log needs of the run beyond its columns."""
        lay = self.plant.layout
        return RunContext(
            resolved=self.resolved,
            model=self.plant.model,
            layout=lay,
            period_s=self.period_s,
            force_stiffness_N_per_m=self.sensors.force_gain_N_per_m,
            weight_compensation_N=self.sensors.weight_compensation_N,
            torque_clamp_ticks=self.plant.clamp_count,
            switches=list(getattr(self.controller, "switches", [])),
            sensor_model=self.sensor_model,
            environment=self.environment,
            external_ticks=self._external_ticks,
            position_axes=self._position_axes(),
            perception=None if self.perception is None else self.perception.log_record(),
        )

    def _position_axes(self) -> dict[int, np.ndarray]:
        """Per mode, the world axes the law holds to the reference position."""
        force_axes = self.references.at(0.0).force_axes
        return {int(m): self.controller.position_axes(m, force_axes) for m in Mode}

    @property
    def reference_schedule(self) -> ReferenceSchedule:
        """The references at every tick of the run."""
        self._ensure_started(observe=False)
        return self._refs


def build(resolved: ResolvedScenario, controller: Controller | None = None) -> Simulation:
    """A :class:`Simulation` of ``resolved``, ready to step or run (it resets at the first)."""
    return Simulation(resolved, controller)


def run(sim: Simulation, progress: Callable[[int, int], None] | None = None) -> RunLog:
    """Run ``sim`` to the end (:meth:`Simulation.run`)."""
    return sim.run(progress)
