"""Columnar results of a run: the arrays of ``run.npz``, the metrics and ``summary.json``."""

from __future__ import annotations

import os
import platform
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import mujoco
import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from ddarm.errors import InputError, RunFailedError
from ddarm.jsonsafe import canonical_hash, dumps
from ddarm.plant.compose import ArmLayout

if TYPE_CHECKING:
    from ddarm.reference import ReferenceSchedule
    from ddarm.scenario import ResolvedScenario
    from ddarm.sensing import SensorColumns

#: The steady-state window at the end of a run [s].
STEADY_WINDOW_S = 0.5

#: Every array of run.npz: (shape, unit, frame, meaning). n is the number of ticks. A law
#: with telemetry (Controller.telemetry) adds its own (n,) columns, law_NAME.
ARRAYS: dict[str, tuple[str, str, str, str]] = {
    "t_s": ("(n,)", "s", "-", "tick time"),
    "q": (
        "(n, joints)",
        "rad, rad, m, rad, rad, rad",
        "joint",
        "true arm joint positions j1-j6 (the Panda: j1-j7, rad)",
    ),
    "qd": ("(n, joints)", "rad/s or m/s", "joint", "true arm joint velocities"),
    "qpos": ("(n, nq)", "mixed", "MuJoCo", "full MuJoCo qpos (arm, sensor slides, environment)"),
    "qvel": ("(n, nv)", "mixed", "MuJoCo", "full MuJoCo qvel"),
    "q_meas": ("(n, joints)", "rad / m", "joint", "resolver readings the controller saw"),
    "qd_meas": (
        "(n, joints)",
        "rad/s or m/s",
        "joint",
        "averaged velocities the controller saw (eq. 6.11)",
    ),
    "sensor_deflection_m": ("(n, 3)", "m", "tool", "deflection of the sensor slides"),
    "force_meas_world_N": (
        "(n, 3)",
        "N",
        "world",
        "measured force, tool on environment, weight-compensated",
    ),
    "force_true_world_N": (
        "(n, 3)",
        "N",
        "world",
        "k_s × deflection in the true tool frame at the tick: no noise, sampling, resolver error",
    ),
    "force_meas_N": (
        "(n,)",
        "N",
        "along force direction",
        "measured force along the reference direction",
    ),
    "force_true_N": (
        "(n,)",
        "N",
        "along force direction",
        "true force along the reference direction",
    ),
    "force_ref_N": ("(n,)", "N", "along force direction", "reference force magnitude"),
    "force_age_s": ("(n,)", "s", "-", "age of the held force sample (< 1/400 s)"),
    "force_cmd_world_N": ("(n, 3)", "N", "world", "Cartesian force the controller commanded"),
    "tau_Nm": ("(n, joints)", "N·m or N", "joint", "torques sent to the motors, after clamping"),
    "x_tool_world_m": ("(n, 3)", "m", "world", "true tool-tip position"),
    "xd_tool_world_m_s": ("(n, 3)", "m/s", "world", "true tool-tip velocity"),
    "x_tool_meas_world_m": ("(n, 3)", "m", "world", "tool-tip position the controller computed"),
    "xd_tool_meas_world_m_s": (
        "(n, 3)",
        "m/s",
        "world",
        "tool-tip velocity the controller computed",
    ),
    "x_ref_world_m": ("(n, 3)", "m", "world", "reference tool position"),
    "mode": ("(n,)", "-", "-", "controller mode: 0 position, 1 impact, 2 blend, 3 force"),
    "in_contact": ("(n,)", "bool", "-", "the tool tip touches the environment (MuJoCo contact)"),
}


@dataclass(frozen=True)
class RunContext:
    """What a run's log needs beyond its columns: the scenario that ran (with the law's
    provenance), the compiled model and its layout (for the true tool motion), the loop
    period, the force sensor's stiffness and weight compensation (for the true force), and
    the counts and switches of the run."""

    resolved: ResolvedScenario
    model: mujoco.MjModel
    layout: ArmLayout
    period_s: float
    force_stiffness_N_per_m: float
    weight_compensation_N: np.ndarray  # (3,) [N]
    torque_clamp_ticks: int
    switches: list[Any]  # the supervisor's Switch records
    sensor_model: str = "dd_arm"  # the scenario's sensors.model, or a user factory's name
    environment: dict[str, Any] = field(default_factory=dict)  # name, origin, path, sha256
    external_ticks: int = 0  # ticks an outside agent commanded (Simulation.step(command))


class Recorder:
    """Preallocated columns, one row per tick, filled by the loop: the plant's state, the
    torques and commanded force (written by the compiled actuation call), the mode and
    contact; the sensors' readings are the :class:`~ddarm.sensing.SensorColumns` the sensors
    wrote during the run."""

    def __init__(
        self,
        n: int,
        nq: int,
        nv: int,
        readings: SensorColumns,
        telemetry: Sequence[str] = (),
        n_arm: int = 6,
    ) -> None:
        self.n = n
        z = np.zeros
        self.qpos = z((n, nq))
        self.qvel = z((n, nv))
        self.readings = readings
        self.force_cmd_world_N = z((n, 3))
        self.tau_Nm = z((n, n_arm))  # one column per motor
        self.mode: list[int] = []  # per tick; lists are the cheapest columns for scalars
        self.contacts: list[int] = []  # MuJoCo's contact count (ncon) per tick
        #: the law's telemetry (Controller.telemetry), one column per name: law_<name>
        self.telemetry_names = tuple(telemetry)
        # NaN where the law did not compute (an outside agent's ticks, a failed tick)
        self.telemetry = np.full((n, len(self.telemetry_names)), np.nan)

    @property
    def filled(self) -> int:
        """Ticks recorded so far: the mode is appended last in a tick's record."""
        return len(self.mode)

    def columns(
        self, ctx: RunContext, refs: ReferenceSchedule, k0: int = 0, k1: int | None = None
    ) -> dict[str, np.ndarray]:
        """The log's columns (:data:`COLUMNS`) of ticks ``k0`` to ``k1`` (default: the ticks
        recorded so far), copies: a whole log's or a checkpoint chunk's."""
        k1 = self.filled if k1 is None else min(k1, self.filled)
        r, w = self.readings, slice(k0, k1)
        lay = ctx.layout
        qpos = self.qpos[w].copy()
        qvel = self.qvel[w].copy()
        x_true, xd_true, R_true = _true_tool_motion(ctx.model, lay, qpos, qvel)
        # What a perfect sensor reads: k_s × deflection in the true tool frame, weight-compensated
        k_s = ctx.force_stiffness_N_per_m
        f_true = np.einsum("nij,nj->ni", R_true, -k_s * qpos[:, lay.sensor_qpos])
        f_true += ctx.weight_compensation_N
        dirs = refs.direction_world
        law = {f"law_{name}": self.telemetry[w, i].copy()
               for i, name in enumerate(self.telemetry_names)}  # fmt: skip
        return {
            "t_s": np.arange(k0, k1) * ctx.period_s,
            "q": qpos[:, lay.arm_qpos],
            "qd": qvel[:, lay.arm_dof],
            "qpos": qpos,
            "qvel": qvel,
            "q_meas": r.q[w].copy(),
            "qd_meas": r.qd[w].copy(),
            "sensor_deflection_m": qpos[:, lay.sensor_qpos],
            "force_meas_world_N": r.f_world_N[w].copy(),
            "force_true_world_N": f_true,
            "force_meas_N": r.f_world_N[w] @ dirs,
            "force_true_N": f_true @ dirs,
            "force_ref_N": refs.force_N[w].copy(),
            "force_age_s": r.force_age_s[w].copy(),
            "force_cmd_world_N": self.force_cmd_world_N[w].copy(),
            "tau_Nm": self.tau_Nm[w].copy(),
            "x_tool_world_m": x_true,
            "xd_tool_world_m_s": xd_true,
            "x_tool_meas_world_m": r.x_tool_world_m[w].copy(),
            "xd_tool_meas_world_m_s": r.xd_tool_world_m_s[w].copy(),
            "x_ref_world_m": refs.x_world_m[w].copy(),
            "mode": np.array(self.mode[w], dtype=np.int8),
            "in_contact": np.array(self.contacts[w], dtype=np.int64) > 0,
            **law,
        }

    def finish(
        self, ctx: RunContext, refs: ReferenceSchedule, wall_s: float, error: RunFailedError | None
    ) -> RunLog:
        """The log of the ticks recorded so far."""
        return log_of(self.columns(ctx, refs), ctx, wall_s, error)


def log_of(
    arrays: dict[str, np.ndarray], ctx: RunContext, wall_s: float, error: RunFailedError | None
) -> RunLog:
    """The :class:`RunLog` of a run's columns (from tick 0): its metrics and identity."""
    n = len(arrays["t_s"])
    for a in arrays.values():
        a.flags.writeable = False
    sim_time = n * ctx.period_s
    resolved = ctx.resolved
    sc = resolved.scenario
    seg_starts = [x.start_s for x in sc.reference.force.segments] if sc.reference.force else []
    metrics = compute_metrics(arrays, sc.disturbances, seg_starts, error is None)
    metrics["torque_clamp_ticks"] = ctx.torque_clamp_ticks
    switches = [
        {"t_s": w.t_s, "from": w.from_mode, "to": w.to_mode, "force_N": w.force_N}
        for w in ctx.switches
    ]
    scenario = resolved.as_dict()
    if ctx.sensor_model != sc.sensors.model:  # a user's sensor factory ran
        scenario["sensors"]["model"] = ctx.sensor_model
    if ctx.external_ticks:  # an outside agent commanded: it, not the scenario's law, ran
        scenario["controller"] = {
            "preset": None,
            "law": "outside agent",
            "spec": None,
            "class": None,
            "source_sha256": None,
            "external_ticks": ctx.external_ticks,
            "gains": {},
        }
    return RunLog(
        arrays=arrays,
        metrics=metrics,
        sim_time_s=sim_time,
        wall_time_s=wall_s,
        error=error,
        scenario=scenario,
        scenario_name=sc.name,
        scenario_source=resolved.source,
        scenario_hash=canonical_hash(scenario),
        seed=sc.seed,
        switches=switches,
        sensor_model=ctx.sensor_model,
        environment=ctx.environment,
    )


def _true_tool_motion(
    m: mujoco.MjModel, lay: ArmLayout, qpos: np.ndarray, qvel: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """True tool-tip position (n, 3), velocity (n, 3) and tool-frame orientation (n, 3, 3)
    of each recorded state, computed after the run, off the loop's hot path."""
    d = mujoco.MjData(m)
    n = len(qpos)
    x = np.zeros((n, 3))
    xd = np.zeros((n, 3))
    R = np.zeros((n, 3, 3))
    jac = np.zeros((3, m.nv))
    site = lay.tool_site
    # Views of MjData's memory, made once; the loop below only copies through them.
    q, site_x, tool_R = d.qpos, d.site_xpos[site], d.xmat[lay.tool_body].reshape(3, 3)
    kinematics, com, jac_site = mujoco.mj_kinematics, mujoco.mj_comPos, mujoco.mj_jacSite
    for i in range(n):
        q[:] = qpos[i]
        kinematics(m, d)
        com(m, d)
        x[i] = site_x
        R[i] = tool_R
        jac_site(m, d, jac, None, site)
        np.dot(jac, qvel[i], out=xd[i])
    return x, xd, R


def dominant_frequency_rad_s(t: np.ndarray, y: np.ndarray) -> float | None:
    """The frequency of the ring in ``y``: a damped sinusoid fitted from its largest
    excursion on (:func:`ddarm.ringdown.fit_ring`, the estimator ``ddarm identify`` uses);
    ``None`` where no ring explains the signal, never the DC bin."""
    from ddarm.ringdown import fit_ring

    ring = fit_ring(t, y)
    return None if ring is None else ring.omega_rad_s


#: The growth rate is fitted from this long after its hold starts [s] (past the step's
#: first swing).
GROWTH_SKIP_S = 0.1


def growth_rate_per_s(
    t: np.ndarray, err: np.ndarray, segments: list[dict[str, Any]]
) -> float | None:
    """The growth rate σ [1/s] of the ring in the true force error over the last hold
    (positive: growing): a damped sinusoid fitted from GROWTH_SKIP_S after the hold's start
    (not from its largest excursion: a growing ring's is its end) to the hold's end
    (:func:`ddarm.ringdown.fit_ring`); ``None`` without a hold or a ring in it."""
    from ddarm.ringdown import fit_ring

    holds = [s for s in segments if s.get("kind") == "hold"]
    if not holds:
        return None
    last = holds[-1]
    w = (t >= last["from_s"] + GROWTH_SKIP_S) & (t < last["end_s"])  # [start, end)
    ring = fit_ring(t[w], err[w], from_excursion=False)
    return None if ring is None else ring.sigma_per_s


#: Free-space chatter: the RMS of the true tool velocity in this band [Hz], per axis, over
#: windows of CHATTER_WINDOW_S wholly in free space; the first window starts CHATTER_START_S
#: after the run's start, past the arm's release from rest (a step response, not chatter).
CHATTER_BAND_HZ = (5.0, 60.0)
CHATTER_WINDOW_S = 0.3
CHATTER_START_S = 0.3


def free_space_chatter(
    t: np.ndarray, xd_world_m_s: np.ndarray, contact: np.ndarray
) -> tuple[float, float] | None:
    """The worst free-space chatter of a run: the largest, over axes and over every
    CHATTER_WINDOW_S window of free space, of the RMS of the tool velocity (n, 3) band-passed
    to CHATTER_BAND_HZ, in m/s, and the start of that window [s]; ``None`` when no window is
    free. Each stretch of free space from CHATTER_START_S on is filtered on its own (a
    4th-order Butterworth run forward and back, so without phase lag), so that an impact's
    ringing cannot leak back into the free space before it; its windows are laid from the
    stretch's start."""
    from scipy.signal import butter, sosfiltfilt

    if len(t) < 2:
        return None
    dt = float(t[1] - t[0])
    fs = 1.0 / dt
    lo, hi = CHATTER_BAND_HZ
    n_win = round(CHATTER_WINDOW_S / dt)
    if hi >= fs / 2:
        return None
    sos = butter(4, [lo, hi], btype="band", fs=fs, output="sos")
    free = ~np.asarray(contact, dtype=bool)
    free[: round(CHATTER_START_S / dt)] = False
    edges = np.flatnonzero(np.diff(np.r_[0, free.astype(np.int8), 0]))
    worst: tuple[float, float] | None = None
    for first, stop in zip(edges[::2], edges[1::2], strict=True):  # each free stretch
        if stop - first < n_win:
            continue
        band = sosfiltfilt(sos, xd_world_m_s[first:stop], axis=0)
        for i in range(0, stop - first - n_win + 1, n_win):
            rms = float(np.sqrt(np.mean(band[i : i + n_win] ** 2, axis=0)).max())
            if worst is None or rms > worst[0]:
                worst = (rms, float(t[first + i]))
    return worst


#: Settled: |f_meas − its final value| within max(SETTLE_ABS_N, SETTLE_REL × f_ref) for good.
SETTLE_ABS_N = 1.0
SETTLE_REL = 0.05
#: A hold segment's oscillation "decays" when the true force error's peak-to-peak over its last
#: DECAY_WINDOW_S is at most DECAY_RATIO times that over its first, or below SETTLE_ABS_N.
DECAY_WINDOW_S = 0.3
DECAY_RATIO = 0.5
#: A hold measured over less than this [s] (force control engaged just before its end) has
#: its overshoot and settling time left null: a few ticks hold no response to judge.
MIN_MEASURED_S = 0.1
#: More contact losses than this after the first contact is "keeps losing contact".
MAX_CONTACT_LOSSES = 2
#: The controller mode recorded for force control (``mode`` in run.npz: 3 is force).
FORCE_MODE = 3
#: The impact peak is the largest true force within this time after first contact [s].
IMPACT_WINDOW_S = 0.1


def engaged_time_s(t: np.ndarray, contact: np.ndarray, mode: np.ndarray) -> float | None:
    """When force control is engaged: the first contact, or, where the controller enters force
    mode (a supervisor), the first tick in force mode after it; ``None`` if never."""
    if not contact.any():
        return None
    first = int(np.argmax(contact))
    if (mode == FORCE_MODE).all() or not (mode == FORCE_MODE).any():
        return float(t[first])  # a force law from the start, or none at all: the contact
    force = np.flatnonzero((mode == FORCE_MODE) & (np.arange(len(t)) >= first))
    return float(t[force[0]]) if len(force) else None


def segment_metrics(
    t: np.ndarray,
    f_meas: np.ndarray,
    f_true: np.ndarray,
    f_ref: np.ndarray,
    starts: list[float],
    engaged_s: float | None = 0.0,
) -> list[dict[str, Any]]:
    """RMS and steady error, overshoot and settling time of the measured force for each
    reference segment, counted from ``engaged_s`` (:func:`engaged_time_s`): a segment that
    ends before it is left out, one that straddles it is measured from it (``from_s``); whether
    the (noise-free) force oscillation decays in a hold."""
    out: list[dict[str, Any]] = []
    if not starts or engaged_s is None:
        return out
    dt = t[1] - t[0] if len(t) > 1 else 0.0
    ends = [*starts[1:], float(t[-1]) + dt]
    for a, b in zip(starts, ends, strict=True):
        m = (t >= a) & (t < b)
        hold = bool(np.ptp(f_ref[m]) < 1e-9) if m.any() else True
        prev = float(f_ref[t < a][-1]) if (t < a).any() else 0.0
        first_ref = float(f_ref[m][0]) if m.any() else 0.0
        m &= t >= engaged_s - 1e-12
        if m.sum() < 2:
            continue
        e = f_ref[m] - f_meas[m]
        ts = t[m]
        steady = ts >= ts[-1] - STEADY_WINDOW_S
        row: dict[str, Any] = {
            "start_s": a,
            "end_s": b,
            "from_s": float(ts[0]),
            "kind": "hold" if hold else "ramp",
            "ref_N": float(f_ref[m][-1]),
            "rms_error_N": float(np.sqrt(np.mean(e**2))),
            "steady_error_N": float(e[steady].mean()),
        }
        if hold and ts[-1] - ts[0] < MIN_MEASURED_S:  # a few ticks: no response to judge
            row["step_N"] = first_ref - prev
            row["overshoot"] = row["settling_time_s"] = None
        elif hold:
            step = first_ref - prev
            row["step_N"] = step
            # a step under the settling band (e.g. a hold after a ramp that reached its value)
            # has no overshoot to speak of
            row["overshoot"] = (
                float(max(0.0, (f_meas[m] - f_ref[m]).max() * np.sign(step)) / abs(step))
                if abs(step) > SETTLE_ABS_N
                else None
            )
            # settling to the segment's own final value (a Type-0 law never reaches f_ref)
            tol = max(SETTLE_ABS_N, SETTLE_REL * abs(row["ref_N"]))
            final = float(f_meas[m][steady].mean())
            outside = np.flatnonzero(np.abs(f_meas[m] - final) > tol)
            if len(outside) == 0:
                row["settling_time_s"] = 0.0
            elif outside[-1] < len(e) - 1:
                origin = a if ts[0] - a < dt else float(ts[0])  # from the engagement, if later
                row["settling_time_s"] = float(ts[outside[-1] + 1] - origin)
            else:
                row["settling_time_s"] = None  # never settles within the segment
            n_win = round(DECAY_WINDOW_S / dt)
            if len(e) >= 3 * n_win:
                e_true = f_ref[m] - f_true[m]
                early, late = np.ptp(e_true[:n_win]), np.ptp(e_true[-n_win:])
                row["decays"] = bool(late <= max(SETTLE_ABS_N, DECAY_RATIO * early))
        out.append(row)
    return out


def compute_metrics(
    a: dict[str, np.ndarray],
    disturbances: Sequence[Any] = (),
    segment_starts: Sequence[float] = (),
    completed: bool = True,
) -> dict[str, Any]:
    """The metrics of ``summary.json`` (defined in docs/guide/outputs.md)."""
    t, f_meas, f_true = a["t_s"], a["force_meas_N"], a["force_true_N"]
    if len(t) < 2:
        return {"ticks": len(t), "stable": False}
    steady = t >= t[-1] - STEADY_WINDOW_S
    contact = a["in_contact"]
    first = int(np.argmax(contact)) if contact.any() else None
    losses = 0
    if first is not None:
        c = contact[first:]
        losses = int(np.count_nonzero(c[:-1] & ~c[1:]))
    engaged = engaged_time_s(t, contact, a["mode"])
    segments = segment_metrics(t, f_meas, f_true, a["force_ref_N"], list(segment_starts), engaged)
    after = t >= (t[first] if first is not None else t[0])
    err = a["force_ref_N"] - f_true
    out: dict[str, Any] = {
        "ticks": len(t),
        "peak_force_meas_N": float(f_meas.max()),
        "peak_force_true_N": float(f_true.max()),
        "steady_force_meas_N": float(f_meas[steady].mean()),
        "steady_force_true_N": float(f_true[steady].mean()),
        "steady_force_ref_N": float(a["force_ref_N"][steady].mean()),
        "first_contact_s": None if first is None else float(t[first]),
        "peak_impact_force_N": None
        if first is None
        else float(f_true[(t >= t[first]) & (t < t[first] + IMPACT_WINDOW_S)].max()),
        "contact_losses": losses,
        "dominant_freq_rad_s": dominant_frequency_rad_s(t[after], err[after]),
        "max_tracking_error_m": float(np.abs(a["x_ref_world_m"] - a["x_tool_world_m"]).max()),
        "force_rms_error_true_N": None,
        "force_growth_rate_per_s": None,
        "segments": segments,
    }
    if engaged is not None:  # the true force's tracking error while force control is engaged
        held = t >= engaged
        out["force_rms_error_true_N"] = float(np.sqrt(np.mean(err[held] ** 2)))
    out["force_growth_rate_per_s"] = growth_rate_per_s(t, err, segments)
    chatter = free_space_chatter(t, a["xd_tool_world_m_s"], contact)
    out["free_space_chatter_mm_s"] = None if chatter is None else 1e3 * chatter[0]
    out["free_space_chatter_at_s"] = None if chatter is None else chatter[1]
    decays = [s.get("decays", True) for s in segments]
    out["stable"] = bool(completed and losses <= MAX_CONTACT_LOSSES and all(decays))
    if disturbances:
        t_end = max(d.start_s + d.duration_s for d in disturbances)
        t_start = min(d.start_s for d in disturbances)
        after_d, during = t >= t_end, t >= t_start
        # None when the run ended (or failed) before the first disturbance
        out["disturbance_peak_force_true_N"] = float(f_true[during].max()) if during.any() else None
        out["oscillation_freq_rad_s"] = dominant_frequency_rad_s(t[after_d], f_true[after_d])
    return out


@lru_cache(maxsize=1)
def _git_commit() -> str | None:
    """ddarm's commit when it runs from a git checkout of itself (not from a wheel installed
    in a virtualenv that may sit inside someone else's repository)."""
    root = Path(__file__).resolve().parents[2]
    if not ((root / "src" / "ddarm").is_dir() and (root / ".git").exists()):
        return None
    try:
        r = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5
        )
        return r.stdout.strip() or None if r.returncode == 0 else None
    except (OSError, subprocess.SubprocessError):
        return None


def versions() -> dict[str, str]:
    import pinocchio

    import ddarm

    return {
        "ddarm": ddarm.__version__,
        "mujoco": mujoco.__version__,
        "pinocchio": pinocchio.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
    }


@dataclass(frozen=True)
class RunLog:
    """A run's arrays (read-only), metrics and identity. ``error`` is set for a failed run."""

    arrays: dict[str, np.ndarray]
    metrics: dict[str, Any]
    sim_time_s: float
    wall_time_s: float
    error: RunFailedError | None
    scenario: dict[str, Any]
    scenario_name: str
    scenario_source: str
    scenario_hash: str
    seed: int
    switches: list[dict[str, Any]] = field(default_factory=list)
    sensor_model: str = "dd_arm"
    environment: dict[str, Any] = field(default_factory=dict)
    #: the versions and ddarm commit the run was made with (those of this process by default;
    #: a loaded run keeps its own)
    versions: dict[str, str] = field(default_factory=lambda: versions())
    git_commit: str | None = field(default_factory=lambda: _git_commit())
    #: other tools' messages during the run, one line each (ddarm.toollogs): "MuJoCo: 55
    #: solver warnings (linesearch not convex)"
    tool_messages: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        return self.error is None

    def summary(self) -> dict[str, Any]:
        """The content of ``summary.json``."""
        return {
            "scenario": self.scenario_name,
            "source": self.scenario_source,
            "scenario_hash": self.scenario_hash,
            "seed": self.seed,
            "law": {
                k: v
                for k, v in self.scenario.get("controller", {}).items()
                if k in ("preset", "law", "spec", "class", "source_sha256")
            },
            "sensor_model": self.sensor_model,
            "environment": self.environment,
            "status": "ok" if self.ok else "failed",
            "error": None if self.ok else str(self.error),
            "duration_s": self.scenario["duration_s"],
            "sim_time_s": self.sim_time_s,
            "wall_time_s": self.wall_time_s,
            "real_time_factor": self.sim_time_s / self.wall_time_s
            if self.wall_time_s > 0
            else None,
            "loop_rate_hz": self.scenario["loop"]["rate_hz"],
            "physics_timestep_s": self.scenario["plant"]["timestep_s"],
            "metrics": self.metrics,
            "switches": self.switches,
            "tool_messages": list(self.tool_messages),
            "versions": self.versions,
            "git_commit": self.git_commit,
            "resolved_scenario": self.scenario,
        }

    def save(self, out_dir: str | os.PathLike[str], force: bool = False) -> dict[str, Path]:
        """Write ``run.npz`` and ``summary.json`` as the folder ``out_dir``, whole or not at
        all (:mod:`ddarm.outputs`: ddarm's earlier files there are replaced in one step,
        anything else is left; a folder of someone else's files is refused unless
        ``force``); return their paths. A failed run never replaces a complete result: it
        goes beside it, as ``NAME.failed`` (the paths say where)."""
        from ddarm import outputs

        final = Path(out_dir)
        outputs.claim(final, force, outputs.RUN_FILES)
        if self.error is not None and outputs.holds_complete_result(final):
            final = outputs.failed_folder(final, force)
        with outputs.output_folder(final, force, names=outputs.RUN_FILES) as staged:
            self.write_into(staged)
        return {"npz": final / "run.npz", "summary": final / "summary.json"}

    def write_into(self, folder: str | os.PathLike[str]) -> dict[str, Path]:
        """Write ``run.npz`` and ``summary.json`` into an existing ``folder`` as they are (the
        command line's staging folder); return their paths."""
        out = Path(folder)
        npz = out / "run.npz"
        np.savez_compressed(npz, **self.arrays)  # type: ignore[arg-type]
        js = out / "summary.json"
        js.write_text(dumps(self.summary(), indent=2) + "\n")
        return {"npz": npz, "summary": js}

    @classmethod
    def load(cls, folder: str | os.PathLike[str]) -> RunLog:
        """Read a run saved by :meth:`save`: a folder holding ``run.npz`` and
        ``summary.json`` (or the path of its ``run.npz``). A failed run's error comes back
        as a :class:`~ddarm.errors.RunFailedError` with its message. A file that is not what
        :meth:`save` writes (cut short, overwritten, a key missing or of the wrong type) is
        bad input naming the file and what is wrong (:func:`read_summary`,
        :func:`read_arrays`)."""
        p = Path(folder)
        d = p.parent if p.is_file() else p
        npz, js = d / "run.npz", d / "summary.json"
        missing = [x.name for x in (npz, js) if not x.is_file()]
        if missing:
            raise InputError(f"{d}: not a saved run (no {' or '.join(missing)})")
        from ddarm.outputs import check_complete

        check_complete(d)  # not a folder ddarm was stopped while writing (a mix of two runs)
        summary = read_summary(js)
        arrays = read_arrays(npz)
        error = RunFailedError(summary["error"]) if summary["status"] == "failed" else None
        return cls(
            arrays=arrays,
            metrics=summary["metrics"],
            sim_time_s=summary["sim_time_s"],
            wall_time_s=summary["wall_time_s"],
            error=error,
            scenario=summary["resolved_scenario"],
            scenario_name=summary["scenario"],
            scenario_source=summary["source"],
            scenario_hash=summary["scenario_hash"],
            seed=summary["seed"],
            switches=summary.get("switches", []),
            sensor_model=summary.get("sensor_model", "dd_arm"),
            environment=summary.get("environment", {}),
            versions=summary.get("versions", {}),
            tool_messages=tuple(summary.get("tool_messages", ())),
            git_commit=summary.get("git_commit"),
        )


class _Open(BaseModel):
    """A table of summary.json of which only some keys are read back: those typed, the
    others kept as they are."""

    model_config = ConfigDict(extra="allow", strict=True, allow_inf_nan=False)


class _Tap(_Open):
    start_s: float
    duration_s: float


class _Force(_Open):
    direction: str

    @field_validator("direction")
    @classmethod
    def _known(cls, v: str) -> str:
        from ddarm.reference import DIRECTIONS

        if v not in DIRECTIONS:
            raise ValueError(f"expected one of {', '.join(DIRECTIONS)}, got {v!r}")
        return v


class _Reference(_Open):
    force: _Force | None = None


class _Loop(_Open):
    rate_hz: float = Field(gt=0)


class _Plant(_Open):
    timestep_s: float = Field(gt=0)


class _Controller(_Open):
    gains: dict[str, Any] | None = None


class _Resolved(_Open):
    """What a saved run's resolved scenario must hold for ddarm to read it back (the
    summary's own keys, identify's tap and force direction, the law's damping)."""

    duration_s: float
    loop: _Loop
    plant: _Plant
    controller: _Controller = Field(default_factory=_Controller)
    reference: _Reference = Field(default_factory=_Reference)
    disturbances: list[_Tap] = Field(default_factory=list)


class _Metrics(_Open):
    ticks: int = Field(ge=0)
    stable: bool


class _Summary(_Open):
    """The keys of ``summary.json`` that :meth:`RunLog.load` reads, with their types."""

    scenario: str
    source: str
    scenario_hash: str
    seed: int
    status: Literal["ok", "failed"]
    error: str | None
    sim_time_s: float
    wall_time_s: float
    metrics: _Metrics
    resolved_scenario: _Resolved
    switches: list[dict[str, Any]] = Field(default_factory=list)
    sensor_model: str = "dd_arm"
    environment: dict[str, Any] = Field(default_factory=dict)
    versions: dict[str, str] = Field(default_factory=dict)
    tool_messages: list[str] = Field(default_factory=list)
    git_commit: str | None = None

    @model_validator(mode="after")
    def _failed_says_why(self) -> _Summary:
        if self.status == "failed" and self.error is None:
            raise ValueError("status is 'failed' but error is null (a failed run says why)")
        return self


def problems_of(exc: ValidationError, most: int = 3) -> str:
    """A pydantic validation error as one line: each problem's key path and message (the
    first ``most`` of them, and how many more)."""
    found = exc.errors()
    said = []
    for e in found[:most]:
        key = ".".join(str(x) for x in e["loc"]) or "(the whole file)"
        got = e.get("input")
        shown = "" if isinstance(got, dict | list) else f" (got {got!r:.40})"
        said.append(f"{key}: {e['msg'].removeprefix('Value error, ')}{shown}")
    more = f"; and {len(found) - most} more" if len(found) > most else ""
    return "; ".join(said) + more


def read_summary(path: Path) -> dict[str, Any]:
    """A saved run's ``summary.json`` as written, checked to hold what :meth:`RunLog.load` and
    the commands reading a run use (:class:`_Summary`): bad input naming the file and the key
    otherwise (not UTF-8, not JSON, cut short, a key missing or of the wrong type)."""
    import json

    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(
            f"{path}: not a run's summary: not UTF-8 text ({exc.reason} at byte {exc.start})"
        ) from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read it ({exc.strerror})") from None
    if not text.strip():
        raise InputError(f"{path}: not a run's summary: the file is empty")
    try:
        data = json.loads(text)
    except ValueError as exc:
        raise InputError(
            f"{path}: not a run's summary: not valid JSON ({exc}; cut short or overwritten?)"
        ) from None
    except RecursionError:
        raise InputError(f"{path}: not a run's summary: nested too deeply") from None
    try:
        _Summary.model_validate(data)
    except ValidationError as exc:
        raise InputError(f"{path}: not a run's summary: {problems_of(exc)}") from None
    return dict(data)


def read_arrays(path: Path) -> dict[str, np.ndarray]:
    """A saved run's ``run.npz``, its arrays read-only, checked to be what a run writes: every
    array of :data:`ARRAYS`, numbers (or booleans), one row per tick (``t_s``'s), the shapes
    the table gives; bad input naming the file and the array otherwise (cut short,
    overwritten, a member missing, no zip file at all)."""
    if path.stat().st_size == 0:
        raise InputError(f"{path}: not a run's arrays: the file is empty")
    arrays: dict[str, Any] = {}
    try:
        with open(path, "rb") as fh:  # closed here, whatever numpy meets in it
            z = np.load(fh, allow_pickle=False)
            if not isinstance(z, np.lib.npyio.NpzFile):
                raise InputError(f"{path}: not a run's arrays: one array, not an .npz archive")
            with z:
                for k in z.files:
                    arrays[k] = z[k]
    except InputError:
        raise
    except Exception as exc:  # numpy's and zipfile's decoders raise a dozen kinds on damaged
        # bytes (a bad CRC, a cut stream, a header that is not one, a compression method or a
        # flag that is not there): only the file is read in this block
        what = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
        raise InputError(
            f"{path}: not a whole run's arrays (cut short or overwritten?): {what}"
        ) from None
    missing = [k for k in ARRAYS if k not in arrays]
    if missing:
        raise InputError(
            f"{path}: not a whole run's arrays: missing "
            f"{', '.join(missing[:5])}"
            + (f" and {len(missing) - 5} more" if len(missing) > 5 else "")
        )
    t = arrays["t_s"]
    if t.ndim != 1:
        raise InputError(f"{path}: t_s: expected one time per tick, (n,), got shape {t.shape}")
    n = len(t)
    joints: tuple[str, int] | None = None
    for k, a in arrays.items():
        if not isinstance(a, np.ndarray):
            raise InputError(f"{path}: {k}: not an array (a member that is not .npy data)")
        if a.dtype.kind not in "biuf":
            raise InputError(f"{path}: {k}: expected numbers, got an array of {a.dtype}")
        shape = ARRAYS[k][0] if k in ARRAYS else "(n,)"  # a law's telemetry: one per tick
        cols = shape.removeprefix("(n").removesuffix(")").lstrip(", ")
        ndim = 1 if not cols else 2
        if a.ndim != ndim or a.shape[0] != n or (cols == "3" and a.shape[1] != 3):
            raise InputError(
                f"{path}: {k}: expected shape {shape.replace('n', str(n), 1)} "
                f"(one row per tick of t_s), got {a.shape}"
            )
        if cols == "joints":
            if joints is not None and a.shape[1] != joints[1]:
                raise InputError(
                    f"{path}: {k}: {a.shape[1]} joints, but {joints[0]} has {joints[1]}"
                )
            joints = (k, a.shape[1])
        a.flags.writeable = False
    return arrays
