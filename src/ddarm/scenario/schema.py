"""The scenario file's schema: every key, its type, its range and its default.

A scenario is TOML; unknown keys, wrong types and out-of-range values are rejected with the
file and key path (see :mod:`ddarm.scenario.load`).
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationInfo,
    field_validator,
    model_validator,
)

from ddarm.core import paths
from ddarm.core.names import nearest
from ddarm.plant.environments import NONE, available_environments
from ddarm.scenario.variants import VARIANTS


def _array(value: Any) -> Any:
    """A TOML array for a tuple field (strict validation takes tuples only)."""
    return tuple(value) if isinstance(value, list) else value


Vec3 = Annotated[tuple[float, float, float], BeforeValidator(_array)]

#: Unit vectors of the force directions a scenario may name.
DIRECTIONS: dict[str, tuple[float, float, float]] = {
    "+x": (1.0, 0.0, 0.0),
    "-x": (-1.0, 0.0, 0.0),
    "+y": (0.0, 1.0, 0.0),
    "-y": (0.0, -1.0, 0.0),
    "+z": (0.0, 0.0, 1.0),
    "-z": (0.0, 0.0, -1.0),
}


#: The most a scenario's lists may hold, and the longest description: each bound is far
#: beyond what a run can use, and keeps what the scenario costs (its copy in summary.json, in
#: every sweep row's hash, its validation) small next to the run. 1000 force segments is a step
#: or ramp every 10 ms of a 10 s run (each has its metrics in summary.json and two columns in a
#: sweep's rows: for a 0.1 s run 1000 gave a 67 kB summary, 10 000 one of 6.7 MB in 4 s);
#: 10 000 waypoints one every 0.1 mm of a 1 m path; 1000
#: disturbances one tap every 10 ms for 10 s; 1000 characters is a paragraph, where the key is
#: one line that `ddarm list` prints. (The obstacles' bound is
#: :data:`ddarm.potentials.spec.MAX_OBSTACLES`.)
MAX_SEGMENTS = 1_000
MAX_WAYPOINTS = 10_000
MAX_DISTURBANCES = 1_000
MAX_DESCRIPTION = 1_000

#: The farthest a start or waypoint may be from the world's origin on any axis [m]: no arm the
#: simulator composes reaches 10 m; within it the inverse kinematics checks the arm's own reach
#: and joint ranges. A start beyond it is refused before any arithmetic on it can overflow.
MAX_POSITION_M = 10.0

_Coordinate = Annotated[float, Field(ge=-MAX_POSITION_M, le=MAX_POSITION_M)]
#: A position in the world frame [m], each coordinate within ±MAX_POSITION_M.
Position3 = Annotated[tuple[_Coordinate, _Coordinate, _Coordinate], BeforeValidator(_array)]
_Offset = Annotated[float, Field(ge=-0.02, le=0.02)]  # a misalignment's coordinate [m]


def _along_x(value: Any) -> Any:
    """A misalignment given as one number: that far along x."""
    if isinstance(value, int | float) and not isinstance(value, bool):
        return (value, 0.0)
    return _array(value)


Misalignment2 = Annotated[tuple[_Offset, _Offset], BeforeValidator(_along_x)]


#: A scenario's name: letters, digits, "_", "-" and "." from a letter or digit, at most 100
#: characters (no "/", no "..", nothing absolute).
NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,99}$"


class _Strict(BaseModel):
    # NaN and ±inf are no value a scenario can mean (a NaN waypoint, an infinite start time):
    # refused with their key, like any out-of-range value. Types are strict: TOML has types,
    # so "3" for a number or "yes" for a boolean is refused, not coerced (an integer is a
    # number; arrays are taken for tuples)
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, strict=True)

    @field_validator("*", mode="after")
    @classmethod
    def _no_negative_zero(cls, v: Any) -> Any:
        # −0.0 is 0 (it passes "≥ 0"), but numpy's random draws refuse a scale whose sign bit
        # is set: every float is stored as +0.0 for zero, so a run cannot meet it
        return v + 0.0 if type(v) is float and v == 0.0 else v


class EnvironmentParams(_Strict):
    """Overrides of the environment's physical parameters; unset keeps the MJCF file's value.
    A mounted surface (a body on a spring: soft, steel_z, ...) takes stiffness, damping and
    mass; a contact-rendered one (contact_plane, ...: MuJoCo's contact, calibrated) takes
    stiffness, damping, friction, condim, tilt and radius."""

    stiffness_N_per_m: float | None = Field(None, ge=1.0, le=1e8)  # N/m: softer is no surface
    damping_Ns_per_m: float | None = Field(None, ge=0, le=1e5)  # the surface's damping c3
    mass_kg: float | None = Field(None, gt=0, le=100)  # the moving surface's mass (mounted)
    #: Coulomb friction μ of a contact-rendered surface with the tool tip (finite, ≥ 0)
    friction: float | None = Field(None, ge=0, le=10)
    #: its contact's dimension: 3 (sliding friction) or 6 (with torsional and rolling)
    condim: Literal[3, 6] = 3
    #: its tilt about the world y axis through the tool's start [deg]
    tilt_deg: float = Field(0.0, ge=-60, le=60)
    #: the radius of a contact-rendered cylinder [m] (contact_cylinder)
    radius_m: float | None = Field(None, gt=0, le=2)
    #: a hole fixture's (peg_hole): the bore's diametral clearance over the tool's diameter [m]
    clearance_m: float | None = Field(None, ge=0, le=0.005)
    #: the chamfer's radial width at the hole's mouth [m] (0: a sharp edge)
    chamfer_width_m: float | None = Field(None, ge=0, le=0.02)
    #: the chamfer's angle from the hole's axis [deg]
    chamfer_angle_deg: float | None = Field(None, ge=5, le=85)
    #: the hole's depth below the fixture's top face [m]
    hole_depth_m: float | None = Field(None, gt=0, le=0.05)


def _one_of(v: str, names: Iterable[str]) -> str:
    """``v`` if it is one of ``names``, else the validation error that lists them."""
    names = list(names)
    if v not in names:
        raise ValueError(f"expected one of {', '.join(names)}, got {v!r}")
    return v


class Imperfections(_Strict):
    """The real arm's open-loop force deficit (§2.7.4): 20 N commanded gave 18.6 N.

    ``torque_scale``: fraction of the commanded torque the motors deliver;
    ``model_tool_mass_error_kg``: mass the controller's model adds at the tool (its gravity
    compensation lifts that much too much).
    """

    torque_scale: float = Field(0.97, ge=0.5, le=1.5)  # delivered / commanded torque
    #: mass the controller's model adds at the tool (its gravity compensation over-lifts)
    model_tool_mass_error_kg: float = Field(0.125, ge=-0.09, le=2.0)


class ToolParams(_Strict):
    """Overrides of a tool file's cylinder (the peg); unset keeps the file's."""

    diameter_m: float | None = Field(None, gt=0, le=0.05)  # the peg's diameter
    length_m: float | None = Field(None, gt=0, le=0.1)  # its length, its end at the tool tip


class PlantConfig(_Strict):
    """The plant. ``variant`` names a set of keys (:data:`ddarm.scenario.variants.VARIANTS`)
    that apply wherever the scenario does not set them itself: ``as_measured`` is a DD Arm II
    as stable as the thesis found the real one."""

    model: str = "ddarm2"  # the arm's MJCF: a name (ddarm list) or a path
    #: the environment's MJCF: a name (soft, steel_z, steel_x, ...: ddarm list), a path, or
    #: "none" for free space
    environment: str = "soft"
    environment_params: EnvironmentParams = EnvironmentParams()
    #: the tool on the force sensor: "sphere_tip" (the sensor's own), a tool's name (peg:
    #: ddarm list) or a path to a tool file
    tool: str = "sphere_tip"
    tool_params: ToolParams = ToolParams()
    ideal: bool = False  # true: no imperfections (torque scale 1, exact tool mass)
    imperfections: Imperfections = Imperfections()
    variant: str = "default"  # a name of ddarm.scenario.variants.VARIANTS
    #: the z joint's passive viscous damping [N·s/m] (a motor's back-EMF, its bearings);
    #: None: the model file's (0 in ddarm2)
    z_joint_damping_Ns_per_m: float | None = Field(None, ge=0, le=1e4)
    #: the force sensor's damping c2 on each slide [N·s/m]; None: the model file's (3651)
    sensor_damping_Ns_per_m: float | None = Field(None, ge=0, le=1e7)
    #: the force sensor's stiffness k2 on each slide [N/m], a soft cover on it (§8.3: 5e4 or
    #: 2e4); None: the model file's (5e5)
    sensor_stiffness_N_per_m: float | None = Field(None, ge=1e3, le=1e9)
    #: physics step [s]; unset: the environment file's recommended step (1/3000 s in free space)
    timestep_s: float | None = Field(None, ge=1e-6, le=0.002)
    #: MuJoCo's integrator (implicitfast: stable at the default step; RK4 needs a finer one)
    integrator: Literal["implicitfast", "implicit", "Euler", "RK4"] = "implicitfast"

    @field_validator("variant")
    @classmethod
    def _known_variant(cls, v: str) -> str:
        return _one_of(v, VARIANTS)

    @field_validator("environment")
    @classmethod
    def _known_environment(cls, v: str) -> str:
        if v != NONE and paths.locate("environment", v) is None:
            if v.endswith(".xml"):
                raise ValueError(f"no such environment file {v!r}")

            known = [n for n, info in available_environments().items() if info is not None]
            close = nearest(v, known)
            hint = f" (did you mean {' or '.join(repr(c) for c in close)}?)" if close else ""
            raise ValueError(f"expected one of {', '.join(known)} or an .xml file, got {v!r}{hint}")
        return v


class SensorConfig(_Strict):
    """The sensors: ``model = "dd_arm"`` is what the real controller had (§6.7: resolvers,
    averaged velocity, the sampled and noisy force sensor, with the keys below); ``"ideal"``
    gives the controller the true state and force at every tick (the keys below but
    ``force_stiffness_N_per_m`` and ``tool_mass_kg`` then have no effect)."""

    model: Literal["dd_arm", "ideal"] = "dd_arm"  # or a plug-in's name (ddarm list)
    force_rate_hz: float = Field(400.0, ge=1.0, le=10000)  # the force sensor's sample rate
    force_noise_N: float = Field(0.1, ge=0, le=100)  # standard deviation of its noise
    #: time of its first sample, below one sample period; unset: drawn from the seed
    force_phase_s: float | None = Field(None, ge=0)
    force_stiffness_N_per_m: float | None = Field(None, ge=100.0, le=1e9)  # it holds the tool
    tool_mass_kg: float | None = Field(None, ge=0, le=10)  # whose weight software removes
    resolver_bits: int = Field(16, ge=4, le=32)  # each joint resolver's resolution
    #: an accelerometer at the tool, on the arm's side of the force sensor (§8.3): its
    #: reading is the observation's xdd_tool_world_m_s2 (off: None)
    accelerometer: bool = False
    #: the accelerometer's noise, standard deviation per reading per axis [m/s²]
    accelerometer_noise_m_s2: float = Field(0.02, ge=0, le=100)
    #: the force sensor's torque channels: the moment about the tool tip, sampled with the
    #: force (an insertion's jamming is told from it; ddarm.sensing.moment)
    moment: bool = False
    #: their noise, standard deviation per sample per axis [N·m]
    moment_noise_Nm: float = Field(0.002, ge=0, le=10)
    #: the inertial force reading removed in software (§8.3): the tool mass times its
    #: acceleration, from the accelerometer ("accelerometer": needs ``accelerometer = true``)
    #: or from the model's tool velocity, differenced ("model"); "none" leaves it in
    inertial_compensation: Literal["none", "accelerometer", "model"] = "none"
    #: the velocity estimate's averaging window per joint, in 300 Hz cycles (eq. 6.11), one
    #: per arm joint; unset: 5 on the joints the Cartesian force drives and 3 on a held wrist
    #: (the DD Arm II's 5, 5, 5, 3, 3, 3; a seven-joint Panda's 5 on all seven)
    velocity_cycles: Annotated[tuple[int, ...], BeforeValidator(_array)] | None = None

    @field_validator("velocity_cycles")
    @classmethod
    def _cycles(cls, v: tuple[int, ...] | None) -> tuple[int, ...] | None:
        if v is None:
            return v
        if not 1 <= len(v) <= 32:
            raise ValueError(f"one cycle count per arm joint, got {len(v)}")
        if any(n < 1 or n > 100 for n in v):
            raise ValueError(f"each cycle count must be in [1, 100], got {list(v)}")
        return v

    @model_validator(mode="after")
    def _compensated_by_an_accelerometer(self) -> SensorConfig:
        if self.inertial_compensation == "accelerometer" and not self.accelerometer:
            raise ValueError(
                'inertial_compensation = "accelerometer" needs sensors.accelerometer = true '
                '(or take the acceleration from the model: "model")'
            )
        return self

    @model_validator(mode="after")
    def _phase_in_period(self) -> SensorConfig:
        if self.force_phase_s is not None and self.force_phase_s >= 1.0 / self.force_rate_hz:
            raise ValueError(
                f"force_phase_s must be below one sample period ({1.0 / self.force_rate_hz} s), "
                f"got {self.force_phase_s}"
            )
        return self


class LoopConfig(_Strict):
    rate_hz: float = Field(300.0, ge=1.0, le=3000)  # the control loop's rate


class StartConfig(_Strict):
    #: the tool tip's start, in the world frame (each coordinate within ±10 m), where the
    #: arm reaches it with its joints in their ranges
    tool_world_m: Position3 = (0.4, 0.35, 0.30)
    #: joints j4-j6 at the start (an arm with a held wrist), each within its joint's range
    wrist_rad: Vec3 = (0.0, 0.0, 0.0)
    #: an insertion's lateral misalignment [m]: the tool starts (and its law holds) this far
    #: along world x and y from ``tool_world_m``, where the part is (one number: along x)
    misalignment_m: Misalignment2 = (0.0, 0.0)  # fmt: skip
    #: its angular misalignment [deg]: the tool tilted about the wrist's pitch axis (j5,
    #: added to ``wrist_rad``'s)
    misalignment_deg: float = Field(0.0, ge=-10, le=10)
    #: an arm whose every joint the force drives (the Panda): the posture its tool's
    #: orientation is taken from, the inverse kinematics starts from and the null-space
    #: posture law holds nearest to (one angle per joint; unset: the arm file's
    #: ``ddarm_posture``, else every joint at zero)
    posture_rad: Annotated[tuple[float, ...], BeforeValidator(_array)] | None = None


class PostureConfig(_Strict):
    """The hold of an arm whose every joint the force drives (ddarm.control.posture's
    PostureGains): the tool's orientation PD and the null-space posture PD."""

    orientation_kp_Nm_per_rad: float = Field(40.0, ge=0, le=1e4)
    orientation_kd_Nms_per_rad: float = Field(2.0, ge=0, le=1e3)
    null_kp_Nm_per_rad: float = Field(10.0, ge=0, le=1e4)
    null_kd_Nms_per_rad: float = Field(2.0, ge=0, le=1e3)


class ForceSegment(_Strict):
    start_s: float = Field(ge=0)  # when the segment starts
    force_N: float = Field(ge=-500, le=500)  # the force at its start, along direction
    rate_N_per_s: float = Field(0.0, ge=-1000, le=1000)  # its slope: 0 a step, else a ramp


#: How far a force direction's length may be from 1 (it is then normalized).
UNIT_TOLERANCE = 1e-3


def direction_vector(value: Any) -> tuple[float, float, float]:
    """A force direction as a unit vector: a world axis's name ("-z") or a vector of length
    1 (within :data:`UNIT_TOLERANCE`, then normalized); ValueError otherwise."""
    if isinstance(value, str):
        _one_of(value, DIRECTIONS)
        return DIRECTIONS[value]
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(
            f"expected a world axis such as '-z' or a unit vector, got {value!r}"
        ) from None
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ValueError(f"expected a world axis such as '-z' or a unit vector, got {value!r}")
    norm = float(np.linalg.norm(v))
    if not abs(norm - 1.0) <= UNIT_TOLERANCE:
        raise ValueError(f"expected a unit vector (length 1 within {UNIT_TOLERANCE:g}), got "
                         f"{v.tolist()} of length {norm:.4g}")  # fmt: skip
    x, y, z = (float(c) + 0.0 for c in v / norm)
    return (x, y, z)


class ForceReference(_Strict):
    #: the direction the force pushes along: a world axis with its sign ("-z"), or any unit
    #: vector in the world frame ([0.342, 0.0, -0.940]: the force is then selected along it,
    #: S = n nᵀ, and position along the plane across it)
    direction: str | Vec3 = "-z"
    axes: str | None = None  # force-controlled world axes, e.g. "z" or "xz"; default: direction's
    #: steps and ramps, in time order
    segments: list[ForceSegment] = Field(min_length=1, max_length=MAX_SEGMENTS)

    @model_validator(mode="after")
    def _axes_hold_direction(self) -> ForceReference:
        if self.axes is not None:
            if (
                not self.axes
                or set(self.axes) - set("xyz")
                or len(set(self.axes)) != len(self.axes)
            ):
                raise ValueError(
                    f"axes must be a subset of 'xyz' such as 'z' or 'xz', got {self.axes!r}"
                )
            if not isinstance(self.direction, str):
                raise ValueError(
                    "axes selects world axes; a direction given as a vector selects the force "
                    "along itself (leave axes unset)"
                )
            if self.direction[1] not in self.axes:
                raise ValueError(
                    f"axes {self.axes!r} must include the direction's axis {self.direction[1]!r}"
                )
        return self

    @field_validator("direction")
    @classmethod
    def _known_direction(cls, v: str | tuple[float, float, float]) -> str | tuple[float, ...]:
        return v if isinstance(v, str) else direction_vector(v)

    @property
    def direction_world(self) -> tuple[float, float, float]:
        """The direction as a unit vector in the world frame."""
        return direction_vector(self.direction)

    @field_validator("segments")
    @classmethod
    def _sorted(cls, v: list[ForceSegment]) -> list[ForceSegment]:
        starts = [s.start_s for s in v]
        if starts != sorted(starts):
            raise ValueError(f"segments must be in increasing start_s, got {starts}")
        return v


class PathReference(_Strict):
    #: the tool's path after the start point (each coordinate within ±10 m)
    waypoints_world_m: list[Position3] = Field([], max_length=MAX_WAYPOINTS)
    speed_m_per_s: float = Field(0.05, gt=0, le=5)  # cruise speed along the path
    #: when the path leaves its start (before: it holds the start) [s]
    start_s: float = Field(0.0, ge=0)
    #: each segment's acceleration (a trapezoidal speed profile); unset: constant speed
    accel_m_per_s2: float | None = Field(None, gt=0, le=100)


class ReferenceConfig(_Strict):
    force: ForceReference | None = None  # none: a position task only
    path: PathReference = PathReference()


class ControllerConfig(_Strict):
    """The controller: a preset (``controllers/*.toml``: a law and its gains), or a law named
    directly (``law = "integral"``, ``"package.module:Class"``, ``"path/to/file.py:Class"``,
    relative to the scenario file). With both, the preset's gains are the base for ``law``.
    ``gains`` override either."""

    preset: str = "position"  # a controller file's name (ddarm list) or path
    law: str | None = None  # a law's name or spec; unset: the preset's
    gains: dict[str, Any] = {}  # the law's gains by name (its dataclass checks them)


class Disturbance(_Strict):
    """A force applied to a body for a while: the tap of the tap test (§2.7.4)."""

    body: Literal["surface", "tool"] = "surface"  # the body pushed
    start_s: float = Field(ge=0)  # when the push starts
    duration_s: float = Field(gt=0, le=10)  # how long it lasts
    force_N: Vec3  # the force, in the world frame


class FigureSpec(_Strict):
    """The thesis figure a scenario reproduces, and the gain its panels vary."""

    id: str  # the thesis' figure number, e.g. "6.1"
    caption: str = ""  # the figure's title
    key: str | None = None  # dotted scenario key varied across panels
    values: list[float | str] = []  # the key's value in each panel
    labels: list[str] = []  # panel labels, e.g. "a" … "h"


class FaultConfig(_Strict):
    """Faults injected into a run (``[faults]``, :mod:`ddarm.plant.faults`); every default is no
    fault, and a sweep can vary each key (``--grid faults.force_dropout_p=0:0.5:6``).

    The force sensor's faults need ``sensors.model = "dd_arm"`` (the ideal sensors have no
    samples to drop or delay). Bias and drift act along the force reference's direction (−z
    without one): a positive bias reads more force into the environment than there is.
    """

    #: probability that a force sample is lost (the last sample is held; its age grows)
    force_dropout_p: float = Field(0.0, ge=0, le=0.99)
    #: extra latency of the force reading: a sample taken at t is seen from t + latency [ms]
    force_latency_ms: float = Field(0.0, ge=0, le=1000)
    force_bias_N: float = Field(0.0, ge=-100, le=100)  # a constant offset of the reading
    force_drift_N_per_s: float = Field(0.0, ge=-100, le=100)  # an offset growing in time
    #: the force noise's standard deviation is sensors.force_noise_N times this
    force_noise_scale: float = Field(1.0, ge=0, le=1000)
    #: the sensor's calibration: it reads this times the force it carries
    force_calibration: float = Field(1.0, ge=0.1, le=10)
    #: coarser (or finer) resolvers: replaces sensors.resolver_bits
    resolver_bits: int | None = Field(None, ge=4, le=32)
    #: each motor delivers τ (1 + ripple · sin(2π θ / period)), θ its joint coordinate
    torque_ripple: float = Field(0.0, ge=0, le=1)
    torque_ripple_period_rad: float = Field(0.2618, gt=0, le=6.2832)  # 24 cycles a turn
    torque_ripple_period_m: float = Field(0.005, gt=0, le=1)  # on a prismatic joint
    #: the motors saturate at this fraction of their limits
    torque_limit_scale: float = Field(1.0, ge=0.01, le=1)
    #: the controller's model: link masses and inertias times (1 + this)
    model_inertia_error: float = Field(0.0, ge=-0.9, le=10)
    #: the controller's model: this much tool mass added to plant.imperfections'
    model_tool_mass_error_kg: float = Field(0.0, ge=-0.5, le=5)
    #: the environment's stiffness k(t) = k0 (1 + drift (t − start)) after start (at least 1 N/m)
    environment_stiffness_drift_per_s: float = Field(0.0, ge=-1, le=100)
    environment_drift_start_s: float = Field(0.0, ge=0)  # when the stiffening starts
    #: when it stops: the stiffness holds k0 (1 + drift (end − start)) from then on (None: never)
    environment_drift_end_s: float | None = Field(None, gt=0)

    @model_validator(mode="after")
    def _drift_ends_after_it_starts(self) -> FaultConfig:
        end = self.environment_drift_end_s
        if end is not None and end <= self.environment_drift_start_s:
            raise ValueError(
                "environment_drift_end_s must come after environment_drift_start_s "
                f"({self.environment_drift_start_s:g} s); got {end:g} s"
            )
        return self

    def force_faults(self) -> list[str]:
        """The keys of force-sensor faults that are set (not at their no-fault value)."""
        none = FaultConfig()
        keys = (
            "force_dropout_p", "force_latency_ms", "force_bias_N", "force_drift_N_per_s",
            "force_noise_scale", "force_calibration", "resolver_bits",
        )  # fmt: skip
        return [k for k in keys if getattr(self, k) != getattr(none, k)]

    @property
    def any(self) -> bool:
        """Some fault is set."""
        return self != FaultConfig()


class PerceptionConfig(_Strict):
    """A camera reporting the moving obstacles' centres to the potential-field law (§8.3:
    "realtime visual feedback of object position for artificial potential update";
    :mod:`ddarm.sensing.camera`): frames at ``rate_hz``, each seen ``latency_s`` after it is
    taken, with Gaussian noise of ``noise_m`` per axis (drawn from the scenario's seed), a
    share ``dropout_p`` lost. The law reads the latest frame, held (``estimator = "raw"``), or
    a constant-velocity Kalman predictor's centre at the tick's time (``"kalman"``,
    :mod:`ddarm.sensing.obstacle_estimate`). It needs a ``potential_field`` law, or a
    supervisor's approach, with an obstacle that moves; without ``[perception]`` the law reads
    the obstacles' true motion."""

    #: frames taken a second (a frame at t = 0, then every 1 / rate_hz): from a slow camera
    #: to a fast one, never faster than 1 kHz
    rate_hz: float = Field(30.0, ge=1.0, le=1000.0)
    #: from a frame's taking to its delivery to the law (at most 1 s)
    latency_s: float = Field(0.05, ge=0.0, le=1.0)
    #: standard deviation of a frame's error on each axis of each centre (at most 10 cm)
    noise_m: float = Field(0.002, ge=0.0, le=0.1)
    #: the share of frames lost (the law keeps the last one, or predicts on)
    dropout_p: float = Field(0.0, ge=0.0, le=0.99)
    #: losses in bursts of this mean length [frames] (a Markov chain; at least
    #: dropout_p / (1 - dropout_p)); unset: each frame lost independently
    dropout_burst_frames: float | None = Field(None, ge=1.0, le=1000.0)
    #: what the law reads: "raw", the latest frame held; "kalman", a constant-velocity
    #: predictor at the tick's time (it compensates the latency)
    estimator: Literal["raw", "kalman"] = "kalman"
    #: the predictor's white acceleration, spectral density q (how fast it believes a
    #: velocity may change); "raw" does not use it
    process_noise_m2_per_s3: float = Field(3.0, gt=0.0, le=1e4)

    @model_validator(mode="after")
    def _bursts_can_lose_that_share(self) -> PerceptionConfig:
        L, p = self.dropout_burst_frames, self.dropout_p
        if L is not None and p / (1.0 - p) > L:
            raise ValueError(
                f"dropout_burst_frames must be at least dropout_p / (1 - dropout_p) = "
                f"{p / (1.0 - p):.4g} frames (shorter bursts cannot lose {p:g} of the frames); "
                f"got {L:g}"
            )
        return self


class Scenario(_Strict):
    kind: Literal["arm"] = "arm"  # "planar" files are read by ddarm.planar.scenario
    name: str  # an identifier (NAME_PATTERN): the default output folder out/<name> stays in out/
    #: one line: what the run shows (ddarm list prints it)
    description: str = Field("", max_length=MAX_DESCRIPTION)
    #: how long the run lasts, in simulated time. No fixed cap: a run whose log would not fit
    #: in memory is refused before it starts; 1e6 s (11.6 days) bounds only what a float can
    #: sensibly mean
    duration_s: float = Field(gt=0, le=1e6)
    seed: int = Field(0, ge=0)  # draws the sensor noise, its phase and random faults
    plant: PlantConfig = PlantConfig()
    sensors: SensorConfig = SensorConfig()
    loop: LoopConfig = LoopConfig()
    start: StartConfig = StartConfig()
    #: the orientation and null-space posture hold of an arm whose every joint the force
    #: drives (ddarm.control.posture); no effect on an arm that holds its wrist (DD Arm II)
    posture: PostureConfig = PostureConfig()
    controller: ControllerConfig = ControllerConfig()
    reference: ReferenceConfig = ReferenceConfig()
    disturbances: list[Disturbance] = Field([], max_length=MAX_DISTURBANCES)
    faults: FaultConfig = FaultConfig()
    #: a camera reporting the moving obstacles (§8.3); unset: the law reads their true motion
    perception: PerceptionConfig | None = None
    figure: FigureSpec | None = None

    @field_validator("name")
    @classmethod
    def _identifier(cls, v: str) -> str:
        if not re.fullmatch(NAME_PATTERN, v):
            shown = v if len(v) <= 60 else v[:57] + "..."
            raise ValueError(
                "must be an identifier: letters, digits, '_', '-' and '.', from a letter or "
                f"digit, at most 100 characters (it names the output folder out/<name>); got "
                f"{shown!r}"
            )
        return v

    @model_validator(mode="after")
    def _ticks(self) -> Scenario:
        if round(self.duration_s * self.loop.rate_hz) < 1:
            raise ValueError(
                "duration_s and loop.rate_hz give no control tick: a run needs duration_s >= "
                f"1 / loop.rate_hz; got {self.duration_s:g} s at {self.loop.rate_hz:g} Hz"
            )
        return self

    @field_validator("faults")
    @classmethod
    def _faults_need_their_sensor(cls, v: FaultConfig, info: ValidationInfo) -> FaultConfig:
        wrong = v.force_faults()
        sensors = info.data.get("sensors")  # declared before faults: validated already
        if wrong and sensors is not None and sensors.model != "dd_arm":
            raise ValueError(
                f"{', '.join(wrong)}: the force sensor's and resolvers' faults need "
                f'sensors.model = "dd_arm", got {sensors.model!r}'
            )
        return v

    @model_validator(mode="after")
    def _substeps(self) -> Scenario:
        if self.plant.timestep_s is not None:  # else checked once the environment's is filled in
            self.check_substeps()
        return self

    def check_substeps(self) -> None:
        """Raise ValueError unless the loop period is a whole number of physics steps."""
        assert self.plant.timestep_s is not None
        ratio = 1.0 / (self.loop.rate_hz * self.plant.timestep_s)
        if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
            raise ValueError(
                "loop.rate_hz must divide the physics rate 1/plant.timestep_s into a whole "
                f"number of substeps; got {ratio:.4f} substeps"
            )
