"""The tick compiled whole, for a run to the end of a shipped explicit force law or of the
supervisor over such laws.

The loop's general tick (:meth:`~ddarm.run.loop.Simulation._make_tick`) builds a
:class:`~ddarm.sensing.Observation` and a :class:`~ddarm.control.ReferenceSample`, calls the
law's ``compute`` and hands its :class:`~ddarm.control.Command` to the motors: a dozen Python
calls a tick, each under a microsecond, which add a third to the physics of a press and three
quarters to that of ``full_task``. Where the law's command is itself compiled arithmetic and
the sensors are the DD Arm II's own (:class:`~ddarm.sensing.suite.SensorSuite`, without an
accelerometer, a latency or an offset fault), :func:`make_tick` gives a tick of two compiled
calls instead:

- :func:`act` (an :class:`~ddarm.control.hybrid.ExplicitForceController` that overrides
  neither ``compute`` nor ``force_command``: open-loop, proportional, integral and
  proportional-integral force control) or :func:`act_supervised` (the
  :class:`~ddarm.control.supervisor.Supervisor` with such laws for impact and contact and a PD
  or potential-field approach): the tool reading through the model
  (:func:`~ddarm.sensing.tick.read_tool`), the law, the motors
  (:func:`~ddarm.plant.actuation.command_torque`) and the row of the plant's state, straight
  from and into the run's columns at row k;
- :func:`sense`: the resolvers (:func:`~ddarm.sensing.resolver.quantize`) and the averaged
  velocity (:func:`~ddarm.sensing.velocity.difference`) of the next tick, and MuJoCo's
  bad-state counters,

with Pinocchio called from Python between them only when a reading changed, and the physics
stepped (split at the force sample) as the general tick steps it. The kernels are the general
path's own, called in the same order on the same arrays, so the run's arrays are the same bits
either way (``tests/test_compiled_tick.py`` compares them). A run stepped with
:meth:`~ddarm.run.loop.Simulation.step`, an outside agent's command, a user's law, a law,
sensor or plant patched on its instance, a posture hold, a camera (``[perception]``) and
other sensors take the general tick (:func:`compiles` says which).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import TYPE_CHECKING, Any, Protocol

import numba
import numpy as np

from ddarm.control.controller import ReferenceSample
from ddarm.control.hybrid import ExplicitForceController, ExplicitForceLaw, explicit_hybrid
from ddarm.control.position import PositionController, pd_law
from ddarm.control.potential_field import PotentialFieldController
from ddarm.control.supervisor import (
    BLEND,
    IMPACT,
    POSITION,
    S_CONTACT_X,
    S_MODE,
    S_SWITCHES,
    Supervisor,
    supervise,
)
from ddarm.control.surface import SurfaceFollowingController, surface_tick
from ddarm.core.kernels import cached
from ddarm.plant.actuation import CLAMPED, command_torque
from ddarm.plant.plant import Plant
from ddarm.potentials.compiled import potential_field_force
from ddarm.sensing.force_sensor import ForceSensor
from ddarm.sensing.resolver import Resolvers, quantize
from ddarm.sensing.suite import SensorSuite
from ddarm.sensing.tick import read_tool
from ddarm.sensing.velocity import AveragedVelocity, difference

if TYPE_CHECKING:
    from ddarm.control.controller import Command, Controller
    from ddarm.control.posture import PostureHold
    from ddarm.plant.faults import PlantFaults
    from ddarm.results.recorder import Recorder
    from ddarm.run.reference import ReferenceSchedule
    from ddarm.sensing import Observation, SensorModel

#: The general tick's signature (:data:`ddarm.run.loop.Tick`), which a compiled one keeps.
Tick = Callable[[int, "Observation", "Command | None"], "Observation | None"]


class Run(Protocol):
    """What the compiled tick reads of a :class:`~ddarm.run.loop.Simulation` (which imports
    this module, and so is not imported here)."""

    controller: Controller
    sensors: SensorModel
    plant: Plant
    plant_faults: PlantFaults | None
    posture: PostureHold | None
    n_ticks: int
    substeps: int
    period_s: float

    @property
    def recorder(self) -> Recorder: ...

    @property
    def perception(self) -> object | None: ...  # a camera feeding the law (run.perception)

    @property
    def reference_schedule(self) -> ReferenceSchedule: ...

    def disturbance_switches(self) -> dict[int, list[tuple[int, np.ndarray]]]: ...


#: :func:`sense`'s flags: a resolver reading changed; MuJoCo counted a bad state.
CHANGED, BAD_STATE = 1, 2


@numba.njit(cache=True)
def sense(
    q_true: np.ndarray,
    inv_resolution: np.ndarray,
    resolution: np.ndarray,
    last: np.ndarray,
    q_all: np.ndarray,
    ring: np.ndarray,
    past: np.ndarray,
    inv_span_s: np.ndarray,
    qd_all: np.ndarray,
    bad_state_counts: np.ndarray,
    check: bool,
    k: int,
) -> int:
    """Tick ``k``'s resolver readings and averaged velocity into rows k of ``q_all`` and
    ``qd_all`` (:func:`quantize`, then :func:`difference`); returns :data:`CHANGED` where a
    reading changed. Where one of MuJoCo's bad-state warnings has been counted in
    ``bad_state_counts`` (where ``check``), returns :data:`BAD_STATE` first, having read
    nothing (the plant's stability check then looks)."""
    if check:
        for i in range(bad_state_counts.shape[0]):
            if bad_state_counts[i]:
                return BAD_STATE
    flags = CHANGED if quantize(q_true, inv_resolution, resolution, last, q_all, k) else 0
    difference(q_all, ring, past, inv_span_s, qd_all, k)
    return flags


#: Where the kernels' ``consts`` (one array: fewer operands to pass each tick) keep the run's
#: constants: the force direction, the force axes, the tool weight, the force gains (K_ff,
#: K_fp, K_fi, K_v, the integral's bound), then the motors' limits and K_w q_w,d, one per joint
#: each (:func:`act_supervised` reads the direction, axes, weight and limits).
DIRECTION, AXES, WEIGHT, FORCE_GAINS, LIMITS = 0, 3, 6, 9, 14


@numba.njit(cache=True, inline="always")
def read_row(
    k: int,
    t_s: float,
    last_gravity: bool,
    H_tool_world: np.ndarray,
    J_tool_world: np.ndarray,
    gravity_Nm: np.ndarray,
    held_tool_N: np.ndarray,
    weight_world_N: np.ndarray,
    held_time_s: float,
    qd_all: np.ndarray,
    x_all: np.ndarray,
    xd_all: np.ndarray,
    f_all: np.ndarray,
    g_all: np.ndarray,
    age_all: np.ndarray,
) -> None:
    """The tool's reading at row k (the sensors' ``observe`` after the resolvers and
    velocity): :func:`read_tool` with the model's pose, Jacobian and gravity torques (those of
    row k − 1 where ``last_gravity``: the readings did not change), and the sample's age."""
    g = g_all[k - 1] if last_gravity else gravity_Nm
    read_tool(
        H_tool_world, J_tool_world, qd_all[k], held_tool_N, weight_world_N, g, k, x_all, xd_all,
        f_all, g_all,
    )  # fmt: skip
    age_all[k] = t_s - held_time_s


@numba.njit(cache=True, inline="always")
def drive(
    k: int,
    f: np.ndarray,
    tau: np.ndarray,
    g_all: np.ndarray,
    J_tool_world: np.ndarray,
    limit_Nm: np.ndarray,
    force_joints: int,
    ctrl: np.ndarray,
    qpos: np.ndarray,
    qvel: np.ndarray,
    rec_qpos: np.ndarray,
    rec_qvel: np.ndarray,
    rec_tau: np.ndarray,
    rec_f: np.ndarray,
) -> int:
    """The motors (:func:`command_torque`) and, unless the torque was not finite, the plant's
    state into row k of ``rec_qpos`` and ``rec_qvel``; :func:`command_torque`'s status."""
    status = command_torque(
        tau, g_all[k], f, J_tool_world, limit_Nm, force_joints, ctrl, k, rec_tau, rec_f
    )
    if status >= 0:
        for i in range(qpos.shape[0]):
            rec_qpos[k, i] = qpos[i]
        for i in range(qvel.shape[0]):
            rec_qvel[k, i] = qvel[i]
    return status


@numba.njit(cache=True)
def act(
    q_all: np.ndarray,
    qd_all: np.ndarray,
    x_all: np.ndarray,
    xd_all: np.ndarray,
    f_all: np.ndarray,
    g_all: np.ndarray,
    age_all: np.ndarray,
    x_ref_all: np.ndarray,
    xd_ref_all: np.ndarray,
    force_ref_all: np.ndarray,
    consts: np.ndarray,
    pd_gains: np.ndarray,
    b: np.ndarray,
    a: np.ndarray,
    z: np.ndarray,
    integral: np.ndarray,
    force_joints: int,
    ctrl: np.ndarray,
    qpos: np.ndarray,
    qvel: np.ndarray,
    rec_qpos: np.ndarray,
    rec_qvel: np.ndarray,
    rec_tau: np.ndarray,
    rec_f: np.ndarray,
    held_tool_N: np.ndarray,
    k: int,
    t_s: float,
    read: bool,
    last_gravity: bool,
    H_tool_world: np.ndarray,
    J_tool_world: np.ndarray,
    gravity_Nm: np.ndarray,
    held_time_s: float,
) -> int:
    """Tick ``k`` of an explicit force law, from the readings to the motors: with ``read``,
    the tool's reading (:func:`read_row`); the law (:func:`explicit_hybrid`); the motors and
    the state's row (:func:`drive`), whose status it returns. ``consts`` is laid out as
    :data:`DIRECTION` says."""
    n = q_all.shape[1]
    direction, axes = consts[DIRECTION : DIRECTION + 3], consts[AXES : AXES + 3]
    fg = consts[FORCE_GAINS : FORCE_GAINS + 5]
    limit_Nm, kw_qw_ref = consts[LIMITS : LIMITS + n], consts[LIMITS + n : LIMITS + 2 * n]
    if read:
        read_row(
            k, t_s, last_gravity, H_tool_world, J_tool_world, gravity_Nm, held_tool_N,
            consts[WEIGHT : WEIGHT + 3], held_time_s, qd_all, x_all, xd_all, f_all, g_all,
            age_all,
        )  # fmt: skip
    f = np.empty(3)
    tau = np.empty(n)
    explicit_hybrid(
        pd_gains, kw_qw_ref, x_ref_all[k], x_all[k], xd_ref_all[k], xd_all[k], q_all[k],
        qd_all[k], axes, force_ref_all[k], direction, fg[0], fg[1], fg[2], fg[3], f_all[k], b,
        a, z, integral, fg[4], f, tau,
    )  # fmt: skip
    return drive(
        k, f, tau, g_all, J_tool_world, limit_Nm, force_joints, ctrl, qpos, qvel, rec_qpos,
        rec_qvel, rec_tau, rec_f,
    )  # fmt: skip


@numba.njit(cache=True)
def act_surface(
    q_all: np.ndarray,
    qd_all: np.ndarray,
    x_all: np.ndarray,
    xd_all: np.ndarray,
    f_all: np.ndarray,
    g_all: np.ndarray,
    age_all: np.ndarray,
    x_ref_all: np.ndarray,
    xd_ref_all: np.ndarray,
    force_ref_all: np.ndarray,
    consts: np.ndarray,
    pd_gains: np.ndarray,
    b: np.ndarray,
    a: np.ndarray,
    z: np.ndarray,
    integral: np.ndarray,
    settings: np.ndarray,
    state: np.ndarray,
    toward: np.ndarray,
    mu: np.ndarray,
    out: np.ndarray,
    force_joints: int,
    ctrl: np.ndarray,
    qpos: np.ndarray,
    qvel: np.ndarray,
    rec_qpos: np.ndarray,
    rec_qvel: np.ndarray,
    rec_tau: np.ndarray,
    rec_f: np.ndarray,
    held_tool_N: np.ndarray,
    k: int,
    t_s: float,
    read: bool,
    last_gravity: bool,
    H_tool_world: np.ndarray,
    J_tool_world: np.ndarray,
    gravity_Nm: np.ndarray,
    held_time_s: float,
) -> int:
    """:func:`act` of the surface-following law: the law is
    :func:`~ddarm.control.surface.surface_tick` (its state, μ̂ and outputs in place; μ̂'s
    update and the telemetry follow in Python, :meth:`SurfaceFollowingController.after_tick`)."""
    n = q_all.shape[1]
    direction = consts[DIRECTION : DIRECTION + 3]
    fg = consts[FORCE_GAINS : FORCE_GAINS + 5]
    limit_Nm, kw_qw_ref = consts[LIMITS : LIMITS + n], consts[LIMITS + n : LIMITS + 2 * n]
    if read:
        read_row(
            k, t_s, last_gravity, H_tool_world, J_tool_world, gravity_Nm, held_tool_N,
            consts[WEIGHT : WEIGHT + 3], held_time_s, qd_all, x_all, xd_all, f_all, g_all,
            age_all,
        )  # fmt: skip
    f = np.empty(3)
    tau = np.empty(n)
    surface_tick(
        settings, state, toward, t_s, force_ref_all[k], direction, x_ref_all[k], xd_ref_all[k],
        mu, pd_gains, kw_qw_ref, x_all[k], xd_all[k], q_all[k], qd_all[k], f_all[k], fg, b, a,
        z, integral, f, tau, out,
    )  # fmt: skip
    return drive(
        k, f, tau, g_all, J_tool_world, limit_Nm, force_joints, ctrl, qpos, qvel, rec_qpos,
        rec_qvel, rec_tau, rec_f,
    )  # fmt: skip


def surface(law: object) -> bool:
    """The shipped surface-following law, its command, reset and telemetry its class's own."""
    own = ("compute", "reset", "after_tick", "telemetry_values", "kernel_state")
    return (
        type(law) is SurfaceFollowingController
        and unchanged(law, SurfaceFollowingController, *own)
        and type(law.core) is ExplicitForceLaw
    )


#: A supervisor's approach law as :func:`act_supervised` plays it: the potential field's
#: compiled force, or the Cartesian PD.
APPROACH_POTENTIALS, APPROACH_PD = 0, 1
#: Where the approach's ``well`` keeps the potential field's damping (3) [N·s/m], its fixed
#: goal (3) [m] (NaN: the reference position), and its well's kind, k, s and force limit.
W_DAMPING, W_GOAL, W_KIND, W_K, W_S, W_MAX_FORCE = 0, 3, 6, 7, 8, 9
#: A force phase's ``gains``: K_ff, K_fp, K_fi, K_v, and the bound on ∫e (impact) or the
#: anti-windup bound on K_fi ∫e [N] (contact, NaN: none, the bound follows K_fi in a blend).
G_KFF, G_KFP, G_KFI, G_KV, G_BOUND = range(5)


@numba.njit(cache=True, inline="always")
def integral_bound(k_fi: float, anti_windup_N: float) -> float:
    """:meth:`~ddarm.control.hybrid.ExplicitForceLaw.integral_limit`: the bound on ∫e."""
    if not np.isnan(anti_windup_N) and k_fi != 0.0:
        return anti_windup_N / abs(k_fi)
    return np.inf


@numba.njit(cache=True)
def act_supervised(
    q_all: np.ndarray,
    qd_all: np.ndarray,
    x_all: np.ndarray,
    xd_all: np.ndarray,
    f_all: np.ndarray,
    g_all: np.ndarray,
    age_all: np.ndarray,
    x_ref_all: np.ndarray,
    xd_ref_all: np.ndarray,
    force_ref_all: np.ndarray,
    consts: np.ndarray,
    state: np.ndarray,
    settings: np.ndarray,
    blend_ends: np.ndarray,
    blend_out: np.ndarray,
    events: np.ndarray,
    approach: int,
    pd_gains: np.ndarray,
    kw_qw_ref: np.ndarray,
    impact_gains: np.ndarray,
    contact_gains: np.ndarray,
    b_impact: np.ndarray,
    a_impact: np.ndarray,
    z_impact: np.ndarray,
    integral_impact: np.ndarray,
    b_contact: np.ndarray,
    a_contact: np.ndarray,
    z_contact: np.ndarray,
    integral_contact: np.ndarray,
    well: np.ndarray,
    obstacles_F: np.ndarray,
    obstacles_I: np.ndarray,
    obstacles_K: np.ndarray,
    force_joints: int,
    ctrl: np.ndarray,
    qpos: np.ndarray,
    qvel: np.ndarray,
    rec_qpos: np.ndarray,
    rec_qvel: np.ndarray,
    rec_tau: np.ndarray,
    rec_f: np.ndarray,
    held_tool_N: np.ndarray,
    k: int,
    t_s: float,
    read: bool,
    last_gravity: bool,
    H_tool_world: np.ndarray,
    J_tool_world: np.ndarray,
    gravity_Nm: np.ndarray,
    held_time_s: float,
) -> int:
    """Tick ``k`` of the hybrid supervisor (:class:`~ddarm.control.supervisor.Supervisor`,
    Fig. 6.13) and its phase laws, from the readings to the motors: its decisions
    (:func:`~ddarm.control.supervisor.supervise`, on its own ``state``, ``settings``,
    ``blend_ends``, ``blend_out`` and ``events``: :meth:`~ddarm.control.supervisor.Supervisor.
    kernel_state`), then its phase's law as its ``compute`` plays it.

    Per phase (approach, impact, contact) a row of ``pd_gains`` (3, 4, joints) and
    ``kw_qw_ref`` (3, joints); per force phase its ``gains`` (:data:`G_KFF`: the impact law's
    as they act, the contact law's own) and its own integral filter (b, a, state and ∫e,
    updated in place); ``well`` the potential field's (:data:`W_DAMPING`). Returns
    :func:`drive`'s status; the switches taken are in ``events``, for
    :meth:`~ddarm.control.supervisor.Supervisor.take_switches`.
    """
    n = q_all.shape[1]
    direction, axes = consts[DIRECTION : DIRECTION + 3], consts[AXES : AXES + 3]
    limit_Nm = consts[LIMITS : LIMITS + n]
    if read:
        read_row(
            k, t_s, last_gravity, H_tool_world, J_tool_world, gravity_Nm, held_tool_N,
            consts[WEIGHT : WEIGHT + 3], held_time_s, qd_all, x_all, xd_all, f_all, g_all,
            age_all,
        )  # fmt: skip
    x, xd, f_m = x_all[k], xd_all[k], f_all[k]
    count = supervise(t_s, x, f_m, direction, state, settings, blend_ends, blend_out, events)
    for i in range(count):
        if events[i, 0] == BLEND:  # the contact law's integrator starts from zero
            z_contact[:, :] = 0.0
            integral_contact[:] = 0.0
    mode = state[S_MODE]
    f = np.empty(3)
    tau = np.empty(n)
    x_ref, xd_ref = x_ref_all[k], xd_ref_all[k]
    if mode == POSITION:
        pd_law(pd_gains[0], kw_qw_ref[0], x_ref, x, xd_ref, xd, q_all[k], qd_all[k], f, tau)
        if approach == APPROACH_POTENTIALS:
            goal = x_ref if np.isnan(well[W_GOAL]) else well[W_GOAL : W_GOAL + 3]
            potential_field_force(
                x, xd, goal, well[W_DAMPING : W_DAMPING + 3], int(well[W_KIND]), well[W_K],
                well[W_S], well[W_MAX_FORCE], obstacles_F, obstacles_I, obstacles_K, f,
            )  # fmt: skip
    else:  # the contact reference: the force axes hold the contact point
        xc = np.empty(3)
        xdc = np.empty(3)
        for i in range(3):
            free = 1.0 - axes[i]
            xc[i] = axes[i] * state[S_CONTACT_X + i] + free * x_ref[i]
            xdc[i] = free * xd_ref[i]
        if mode == IMPACT:
            p, g = 1, impact_gains
            k_ff, k_fp, k_fi, bound = g[G_KFF], g[G_KFP], g[G_KFI], g[G_BOUND]
            b, a, z, integral = b_impact, a_impact, z_impact, integral_impact
        else:  # the contact law, blended or its own
            p, g = 2, contact_gains
            if mode == BLEND:
                k_ff, k_fp, k_fi = blend_out[0], blend_out[1], blend_out[2]
            else:
                k_ff, k_fp, k_fi = g[G_KFF], g[G_KFP], g[G_KFI]
            bound = integral_bound(k_fi, g[G_BOUND])
            b, a, z, integral = b_contact, a_contact, z_contact, integral_contact
        explicit_hybrid(
            pd_gains[p], kw_qw_ref[p], xc, x, xdc, xd, q_all[k], qd_all[k], axes,
            force_ref_all[k], direction, k_ff, k_fp, k_fi, g[G_KV], f_m, b, a, z, integral,
            bound, f, tau,
        )  # fmt: skip
    return drive(
        k, f, tau, g_all, J_tool_world, limit_Nm, force_joints, ctrl, qpos, qvel, rec_qpos,
        rec_qvel, rec_tau, rec_f,
    )  # fmt: skip


def unchanged(obj: object, base: type, *methods: str) -> bool:
    """``obj``'s ``methods`` are ``base``'s own: neither its class nor the instance (a test's
    patch, a user's wrapper) replaces them."""
    cls = type(obj)
    own = vars(obj) if hasattr(obj, "__dict__") else {}
    return all(getattr(cls, m) is getattr(base, m) and m not in own for m in methods)


def explicit(law: object) -> bool:
    """A shipped explicit force law whose command is :func:`explicit_hybrid` alone: what the
    kernels play of it (its command, reset, gains and integral) is its class's own."""
    return (
        isinstance(law, ExplicitForceController)
        and unchanged(
            law,
            ExplicitForceController,
            "compute",
            "force_command",
            "reset",
            "force_gains",
            "set_force_gains",
        )
        and type(law.core) is ExplicitForceLaw
        and not law.telemetry
    )


def approach_kind(law: object, ref: ReferenceSample, n_joints: int) -> int | None:
    """The kind of a supervisor's approach law the compiled tick plays, or None."""
    if type(law) is PositionController and unchanged(law, PositionController, "compute"):
        return APPROACH_PD
    if (
        isinstance(law, PotentialFieldController)
        and unchanged(law, PotentialFieldController, "compute")
        and law.kernel_operands(ref, n_joints) is not None
    ):
        return APPROACH_POTENTIALS
    return None


def compiles(sim: Run) -> bool:
    """Whether ``sim``'s run to the end takes the compiled tick (see the module)."""
    law, sensors = sim.controller, sim.sensors
    sensed = (
        type(sensors) is SensorSuite
        and unchanged(sensors, SensorSuite, "observe", "sample_force")
        and type(sensors.resolvers) is Resolvers
        and type(sensors.velocity) is AveragedVelocity
        and type(sensors.force) is ForceSensor
        and unchanged(sim.plant, Plant, "actuate", "check_stable", "stepper")
        and sensors.accelerometer is None
        and sensors.moment is None
        and sensors.inertial_compensation is None
        and sensors.force_offset is None
        and not sensors.force.delayed
        and sim.posture is None
        and getattr(sim, "perception", None) is None  # a camera's frames: Python each tick
    )
    if not sensed:
        return False
    if surface(law):  # its own selection, along its estimate
        return True
    if sim.reference_schedule.force_selection is not None:
        return False  # a force direction off the world axes: the general tick selects it
    if explicit(law):
        return True
    return (
        type(law) is Supervisor
        and unchanged(
            law, Supervisor, "compute", "reset", "take_switches", "switch", "_contact_reference"
        )
        and not law.telemetry
        and (law.impact is None or explicit(law.impact))
        and explicit(law.contact)
        and approach_kind(law.approach, sim.reference_schedule.sample(0), sim.plant.layout.n_arm)
        is not None
    )


#: A run of fewer ticks than this takes the general tick while the compiled tick's kernels
#: are not in numba's cache: compiling them (1-2 s, once) saves 10-30 µs a tick, under 0.05 s
#: over 1500 ticks (5 s at 300 Hz), so a short first run would only wait for it. A longer run
#: compiles them, and every run after takes the compiled tick.
WORTH_COMPILING_TICKS = 1500


def worth_it(law: object, ticks: int) -> bool:
    """Whether a run of ``ticks`` more ticks takes the compiled tick: its kernels cached, or
    the run long enough (:data:`WORTH_COMPILING_TICKS`)."""
    if ticks >= WORTH_COMPILING_TICKS:
        return True
    kernel = (
        act_supervised if isinstance(law, Supervisor)
        else act_surface if isinstance(law, SurfaceFollowingController)
        else act
    )  # fmt: skip
    return bool(cached(kernel)) and bool(cached(sense))


def make_tick(sim: Run, k_first: int, read_first: bool = False) -> Tick | None:
    """The compiled tick of ``sim``'s run to the end from tick ``k_first``, or None where the
    run takes the general tick. The general path has taken tick ``k_first``'s readings, unless
    ``read_first`` (tick 0 of a run just started): the compiled tick then takes them, as the
    sensors' ``observe`` would."""
    if not compiles(sim) or not worth_it(sim.controller, sim.n_ticks - k_first):
        return None
    law, sensors = sim.controller, sim.sensors
    assert isinstance(sensors, SensorSuite)
    plant, rec, refs = sim.plant, sim.recorder, sim.reference_schedule
    d, lay = plant.data, plant.layout
    n, nsub, period = sim.n_ticks, sim.substeps, sim.period_s
    sample_step, sample_time = sensors.force_schedule(n, period, plant.dt_s)
    c, vel, force = sensors.resolvers, sensors.velocity, sensors.force
    cols = sensors.columns
    assert cols is not None  # the run has started
    q_all, qd_all = cols.q, cols.qd  # the columns the general tick's views point into
    q_true = d.qpos[lay.arm_qpos]  # a view (the arm's joints are contiguous)
    common = (
        q_all, qd_all, cols.x_tool_world_m, cols.xd_tool_world_m_s, cols.f_world_N,
        cols.gravity_Nm, cols.force_age_s, refs.x_world_m, refs.xd_world_m_s,
        np.ascontiguousarray(refs.force_N, dtype=np.float64),
    )  # fmt: skip
    motors = (lay.force_joints, d.ctrl, d.qpos, d.qvel, rec.qpos, rec.qvel, rec.tau_Nm,
              rec.force_cmd_world_N, force.held_N)  # fmt: skip
    ref0 = refs.sample(k_first)

    def consts(force_gains: np.ndarray, kw_qw: np.ndarray) -> np.ndarray:
        return np.concatenate([
            refs.direction_world, refs.force_axes, sensors.weight_compensation_N, force_gains,
            plant.torque_limit_Nm, kw_qw,
        ]).astype(np.float64)  # fmt: skip

    on_switch: Callable[[float], None] | None = None
    if isinstance(law, Supervisor):
        kernel, on_switch = _supervised(law, ref0, lay.n_arm, consts, common, motors)
    elif isinstance(law, SurfaceFollowingController):
        pd, kw_qw, force_gains, b, a, z, integral = law.kernel_operands(ref0, lay.n_arm)
        own: tuple[Any, ...] = (*common, consts(force_gains, kw_qw), pd, b, a, z, integral,
                                *law.kernel_state(), *motors)  # fmt: skip
        surface_kernel: Callable[..., int] = act_surface
        bound = partial(surface_kernel, *own)
        after, values, rec_law = law.after_tick, law.telemetry_values, rec.telemetry

        def kernel(k: int, *args: Any) -> int:  # the law's Python part after its kernel
            status = bound(k, *args)
            after()
            rec_law[k] = values()
            return int(status)

    else:
        assert isinstance(law, ExplicitForceController)
        pd, kw_qw, force_gains, b, a, z, integral = law.kernel_operands(ref0, lay.n_arm)
        kernel = partial(act, *common, consts(force_gains, kw_qw), pd, b, a, z, integral, *motors)
    rec_mode, rec_contacts, rec_tau = rec.mode.append, rec.contacts.append, rec.tau_Nm
    step, sample, check, push = (
        plant.stepper(),
        sensors.sample_force,
        plant.check_stable,
        plant.apply_force,
    )
    faulty = sim.plant_faults.before_step if sim.plant_faults and sim.plant_faults.active else None
    switches = sim.disturbance_switches()
    reuse, evaluate, bad = sensors.reuse_unchanged, sensors.arm.evaluate, plant.bad_state_counts
    readings = (q_true, c.inv_resolution, c.resolution, c.last, q_all, vel.ring, vel.past_slot,
                vel.inv_span_s, qd_all)  # fmt: skip
    read_next = partial(sense, *readings, bad, True)
    read_regardless = partial(sense, *readings, bad, False)  # a warning already seen
    # the model's values at the last readings: J and H (and g in its data, which a tick
    # whose readings did not change reads from row k - 1 instead)
    J, H = sensors.model_at_reading
    g = np.zeros(lay.n_arm)  # read only where the readings changed, after Pinocchio's call
    read, last_gravity = False, True
    if read_first:  # tick 0's readings, as observe(0) takes them: Pinocchio called
        read_regardless(k_first)
        J, g, H = evaluate(q_all[k_first])
        sensors.model_at_reading = J, H
        read, last_gravity = True, False

    def tick(k: int, obs: Observation, command: Command | None) -> Observation | None:
        # (the general tick's signature; no observation is built, and the command is None)
        nonlocal J, H, g, read, last_gravity
        t = k * period
        status = kernel(k, t, read, last_gravity, H, J, g, force.held_time_s)
        if on_switch is not None:
            on_switch(t)
        if status:
            if status == CLAMPED:
                plant.clamp_count += 1
            else:
                plant.refuse(status, rec_tau[k])
        if faulty is not None:
            faulty(t)
        if k in switches:
            for body, f in switches[k]:
                push(body, f)
        rec_contacts(d.ncon)
        rec_mode(law.mode)
        j = sample_step[k]  # the general tick's physics, written out (a call costs per tick)
        if j < 0:
            step(nsub)
        else:  # split the tick at the force sample
            if j:
                step(j)
            sample(sample_time[k])
            if j < nsub:
                step(nsub - j)
        k1 = k + 1
        if k1 == n:
            check(t)
            return None
        # the next tick's readings (the general tick's observe, less the tool's)
        flags = read_next(k1)
        if flags & BAD_STATE:  # checked before anything is read, as the general tick does
            check(t)  # raises, unless MuJoCo's warning was one already seen
            flags = read_regardless(k1)
        last_gravity = not flags & CHANGED and reuse
        if not last_gravity:
            J, g, H = evaluate(q_all[k1])
            sensors.model_at_reading = J, H
        read = True
        return None

    return tick


def _supervised(
    law: Supervisor,
    ref: ReferenceSample,
    n_joints: int,
    consts: Callable[[np.ndarray, np.ndarray], np.ndarray],
    common: tuple[np.ndarray, ...],
    motors: tuple[object, ...],
) -> tuple[Callable[..., int], Callable[[float], None]]:
    """:func:`act_supervised` bound to ``law``'s operands, and what a tick does in Python
    after it: the switches it took, taken on by the supervisor (its log, its mode)."""
    approach, impact, contact = law.approach, law.impact, law.contact
    assert isinstance(contact, ExplicitForceController)
    kind = approach_kind(approach, ref, n_joints)
    assert kind is not None  # compiles() checked it
    pc, kwc, fc, b_c, a_c, z_c, int_c = contact.kernel_operands(ref, n_joints)
    if impact is not None:
        assert isinstance(impact, ExplicitForceController)
        pi, kwi, fi, b_i, a_i, z_i, int_i = impact.kernel_operands(ref, n_joints)
    else:  # never played: the contact law's in its place
        pi, kwi, fi, b_i, a_i, z_i, int_i = pc, kwc, fc, b_c, a_c, z_c, int_c
    well = np.full(W_MAX_FORCE + 1, np.nan)
    obstacles: tuple[np.ndarray, ...] = (np.zeros((1, 1)), np.zeros((1, 1), np.int64), np.zeros(1))
    if kind == APPROACH_POTENTIALS:
        assert isinstance(approach, PotentialFieldController)
        ops = approach.kernel_operands(ref, n_joints)
        assert ops is not None
        pa, kwa, damping, goal, well_args = ops[:5]
        obstacles = tuple(ops[5:])
        well[:] = [*damping, *goal, *well_args]
    else:
        assert isinstance(approach, PositionController)
        pa, kwa = approach.kernel_operands(ref, n_joints)
    windup = contact.core.anti_windup_N
    own = law.contact_gains  # the contact law's own, not a blend's
    contact_gains = np.array([*own, fc[G_KV], np.nan if windup is None else windup])
    state, settings, blend_ends, blend_out, events = law.kernel_state()
    supervised: Any = act_supervised  # (numba's dispatcher, untyped for a partial)
    kernel = partial(
        supervised, *common, consts(fc, kwc), state, settings, blend_ends, blend_out, events,
        kind, np.stack([pa, pi, pc]), np.stack([kwa, kwi, kwc]), fi, contact_gains, b_i, a_i,
        z_i, int_i, b_c, a_c, z_c, int_c, well, *obstacles, *motors,
    )  # fmt: skip

    def on_switch(t: float) -> None:
        if state[S_SWITCHES]:
            law.take_switches(t)

    return kernel, on_switch
