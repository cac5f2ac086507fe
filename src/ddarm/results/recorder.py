"""The recorder of a run: per tick, what the loop measured and commanded, kept in
preallocated arrays, and turned into the run's columns (:data:`~ddarm.results.runlog.ARRAYS`)
and its :class:`~ddarm.results.runlog.RunLog` (:func:`log_of`) from a small run context,
not from the whole simulation."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import mujoco
import numpy as np

from ddarm.core.jsonsafe import canonical_hash
from ddarm.errors import RunFailedError
from ddarm.plant.compose import TOOL_TIP_GEOM, ArmLayout
from ddarm.results.insertion import insertion_metrics
from ddarm.results.metrics import compute_metrics
from ddarm.results.perception import PERCEPTION_ARRAYS, PerceptionRecord, perception_metrics
from ddarm.results.runlog import RunLog
from ddarm.results.sliding import sliding_metrics, true_normals

if TYPE_CHECKING:
    from ddarm.scenario import ResolvedScenario
    from ddarm.sensing import SensorColumns


class ReferenceSchedule(Protocol):
    """The references a recorder logs beside the measurements (:class:`ddarm.run.reference.
    ReferenceSchedule` is one): per tick, the force [N] and the position [m]."""

    @property
    def force_N(self) -> np.ndarray: ...  # (n,) [N]
    @property
    def x_world_m(self) -> np.ndarray: ...  # (n, 3) [m]
    @property
    def direction_world(self) -> np.ndarray: ...  # (3,)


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
    #: per controller mode, (3,) bool: the world axes the law holds to the reference position
    #: (Controller.position_axes); none: every axis, in every mode
    position_axes: dict[int, np.ndarray] | None = None
    #: the camera of a run with ``[perception]``: its columns and what its metrics need
    perception: PerceptionRecord | None = None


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
        seen = {} if ctx.perception is None else ctx.perception.columns(k0, k1)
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
            **seen,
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
    metrics = compute_metrics(arrays, sc.disturbances, seg_starts, error is None, ctx.position_axes)
    metrics["torque_clamp_ticks"] = ctx.torque_clamp_ticks
    if ctx.layout.contact_rendered and n:  # motion along a surface MuJoCo's contact renders
        tool_geom = int(mujoco.mj_name2id(ctx.model, mujoco.mjtObj.mjOBJ_GEOM, TOOL_TIP_GEOM))
        normals = true_normals(ctx.model, arrays["qpos"], tool_geom)
        metrics["sliding"] = sliding_metrics(arrays, normals)
        insertion = insertion_metrics(arrays, ctx.model)  # a peg in a hole fixture
        if insertion is not None:
            metrics["insertion"] = insertion
    if ctx.perception is not None and all(k in arrays for k in PERCEPTION_ARRAYS):
        metrics["perception"] = perception_metrics(arrays, ctx.perception)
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
