"""A rerun recording of a run: the timeline ``sim_time`` with forces, tool motion, torques,
mode and events; the arm's geometry moving in 3D, the environment, the obstacles and their
isopotential surfaces; a blueprint that lays them out (``ddarm run … --rrd FILE``).

Everything is sent columnar (``rr.send_columns``), in chunks of ``CHUNK_TICKS`` rows, from the
run's arrays once the run has ended or failed: a failed run's log holds every tick up to the
failure, so its recording does too. Geometry transforms are sent at ``POSE_RATE_HZ``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, NamedTuple, Protocol

import contourpy
import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from ddarm.control import Mode
from ddarm.errors import InputError
from ddarm.plant.plant import Plant
from ddarm.potentials.compiled import pseudo_distance_gradient
from ddarm.potentials.spec import ObstacleSpec, build_obstacle
from ddarm.results.checkpoint import FORCE_ARROW_M_PER_N
from ddarm.results.metrics import IMPACT_WINDOW_S
from ddarm.results.runlog import RunLog
from ddarm.viz.modes import MODE_STYLE, MODES


class Simulation(Protocol):
    """What a recording reads of the simulation that ran (:class:`ddarm.run.loop.Simulation`
    is one): its plant's MuJoCo model (the geometry drawn, the motors' limits)."""

    @property
    def plant(self) -> Plant: ...


CHUNK_TICKS = 3000
POSE_RATE_HZ = 60.0
APP_ID = "ddarm"

_RED, _BLUE, _GREY = (214, 39, 40), (31, 119, 180), (127, 127, 127)
_AXIS_COLOURS = ((214, 39, 40), (44, 160, 44), (31, 119, 180))
_JOINT_COLOURS = (
    (31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75),
)  # fmt: skip


class Framing(NamedTuple):
    """Where the 3D view's camera stands and looks."""

    eye: tuple[float, float, float]
    target: tuple[float, float, float]


#: the experiments' working area, seen from the front right (a run with no path to frame)
DEFAULT_FRAMING = Framing((1.5, -1.2, 1.2), (0.45, 0.15, 0.35))


def framing(log: RunLog) -> Framing:
    """A camera that shows the tool's path and the obstacles together: it looks at the middle
    of their bounding box from above and in front (mostly from above, where a path round an
    obstacle in the horizontal plane is seen whole), far enough back for the box to fill
    about half the view."""
    x = log.arrays["x_tool_world_m"]
    if not len(x):
        return DEFAULT_FRAMING
    pts = [x]
    t = log.arrays["t_s"]
    for spec in _obstacle_specs(log):
        if spec.planar:
            continue
        half = max(float(v) for v in _half_sizes(spec))
        for c in _centres(spec, t[:: max(1, len(t) // 50)]):
            pts.append(np.array([c - half, c + half]))
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    target = 0.5 * (lo + hi)
    extent = max(float(np.linalg.norm(hi - lo)), 0.7)  # the arm in view, not the tool alone
    direction = np.array([0.35, -0.6, 1.0])
    eye = target + 1.6 * extent * direction / np.linalg.norm(direction)
    return Framing(tuple(eye.tolist()), tuple(target.tolist()))


#: the installed rerun draws state timelines (0.46 does): the mode is drawn as one
STATE_TIMELINE = all(
    hasattr(m, a)
    for m, a in ((rrb, "StateTimelineView"), (rr, "StateChange"), (rr, "StateConfiguration"))
)


def _mode_view() -> rrb.View:
    """The mode as a state timeline (one coloured lane, a span per mode) where the installed
    rerun has one; else its number as a time series."""
    if STATE_TIMELINE:
        return rrb.StateTimelineView(origin="/mode_state", name="mode")
    return rrb.TimeSeriesView(origin="/mode", name="mode (0 pos, 1 impact, 2 blend, 3 force)")


def blueprint(view: Framing = DEFAULT_FRAMING, law_signals: tuple[str, ...] = ()) -> rrb.Blueprint:
    """The 3D view (its camera ``view``) over the event log on the left; on the right the
    force, the tool's position and velocity (tabs), the six joint torques and the mode's
    timeline, each tall enough to read its axis; a law's own signals (``law_signals``, its
    telemetry), one tab each, under the torques. Side panels collapsed."""
    law_views = [rrb.TimeSeriesView(origin=f"/law/{name}", name=name) for name in law_signals]
    torques = rrb.TimeSeriesView(origin="/torque", name="joint torques [N·m; DD Arm II j3: N]")
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial3DView(
                    origin="/world",
                    name="arm",
                    eye_controls=rrb.EyeControls3D(
                        position=view.eye, look_target=view.target, eye_up=(0, 0, 1)
                    ),
                ),
                rrb.TextLogView(origin="/events", name="events"),
                row_shares=[3, 1],
            ),
            rrb.Vertical(
                rrb.TimeSeriesView(origin="/force", name="force [N]"),
                rrb.Tabs(
                    rrb.TimeSeriesView(origin="/tool/position/z", name="tool z [m]"),
                    rrb.TimeSeriesView(origin="/tool/position", name="tool position [m]"),
                    rrb.TimeSeriesView(origin="/tool/velocity", name="tool velocity [m/s]"),
                ),
                rrb.Tabs(torques, *law_views) if law_views else torques,
                _mode_view(),
                row_shares=[3, 3, 3, 1],
            ),
            column_shares=[1, 1],
        ),
        collapse_panels=True,
    )


def write_recording(
    log: RunLog,
    sim: Simulation,
    path: Path,
    force_arrow_m_per_N: float = FORCE_ARROW_M_PER_N,
) -> Path:
    """Write ``log`` (complete or up to a failure) as a rerun recording at ``path``; the
    commanded force is drawn at the tool as an arrow ``force_arrow_m_per_N`` metres long per
    newton, and the 3D view is framed on the tool's path and the obstacles (:func:`framing`)."""
    if not (np.isfinite(force_arrow_m_per_N) and force_arrow_m_per_N > 0):
        raise InputError(f"the force arrow's scale must be a positive, finite length per newton "
                         f"(m/N), got {force_arrow_m_per_N}")  # fmt: skip
    path.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream(APP_ID, recording_id=f"{log.scenario_name}-{log.scenario_hash[:12]}")
    signals = tuple(k.removeprefix("law_") for k in log.arrays if k.startswith("law_"))
    rec.save(path, default_blueprint=blueprint(framing(log), signals))
    try:
        _properties(rec, log)
        _gains_document(rec, log)
        _series(rec, log)
        _events(rec, log, sim)
        _geometry(rec, log, sim, force_arrow_m_per_N)
        _obstacles(rec, log, sim)
    finally:
        rec.flush()
        rec.disconnect()
    return path


# -- pieces -----------------------------------------------------------------------------------
def _properties(rec: rr.RecordingStream, log: RunLog) -> None:
    s = log.summary()
    rec.send_recording_name(log.scenario_name)
    rec.send_property(
        "summary",
        rr.AnyValues(
            scenario=log.scenario_name,
            source=log.scenario_source,
            seed=log.seed,
            scenario_hash=log.scenario_hash,
            law=str(s["law"].get("law")),
            law_spec=str(s["law"].get("spec")),
            law_source_sha256=str(s["law"].get("source_sha256")),
            status=s["status"],
            versions=json.dumps(s["versions"]),
            git_commit=str(s["git_commit"]),
        ),
    )


def _gains_document(rec: rr.RecordingStream, log: RunLog) -> None:
    """The controller that ran (its preset, law, spec, class and source SHA-256) and the gains
    in effect (for a supervisor: each phase's), as a document beside the timeline; switches
    name the phase they go to."""
    ctrl = log.scenario["controller"]
    text = "# controller\n\n```json\n" + json.dumps(ctrl, indent=2, default=str) + "\n```\n"
    rec.log("/controller", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)


def _send(rec: rr.RecordingStream, entity: str, t: np.ndarray, columns: Any) -> None:
    """``columns(i0, i1)`` gives the component columns of rows i0:i1; sent in chunks."""
    n = len(t)
    for i0 in range(0, n, CHUNK_TICKS):
        i1 = min(n, i0 + CHUNK_TICKS)
        rec.send_columns(
            entity, indexes=[rr.TimeColumn("sim_time", duration=t[i0:i1])], columns=columns(i0, i1)
        )


def _scalar(rec: rr.RecordingStream, entity: str, t: np.ndarray, y: np.ndarray) -> None:
    y = np.asarray(y, dtype=float)
    _send(rec, entity, t, lambda a, b: rr.Scalars.columns(scalars=y[a:b]))


def _style(rec: rr.RecordingStream, entity: str, name: str, colour: tuple[int, int, int]) -> None:
    rec.log(entity, rr.SeriesLines(colors=[colour], names=[name]), static=True)


def _series(rec: rr.RecordingStream, log: RunLog) -> None:
    a = log.arrays
    t = a["t_s"]
    for key, name, colour in (
        ("force_ref_N", "commanded", _GREY),
        ("force_meas_N", "measured", _BLUE),
        ("force_true_N", "true (inside the sensor)", _RED),
    ):
        entity = f"/force/{key.removeprefix('force_').removesuffix('_N')}"
        _style(rec, entity, name, colour)
        _scalar(rec, entity, t, a[key])
    for key, group in (("x_tool_world_m", "position"), ("xd_tool_world_m_s", "velocity")):
        for i, ax in enumerate("xyz"):
            entity = f"/tool/{group}/{ax}"
            _style(rec, entity, ax, _AXIS_COLOURS[i])
            _scalar(rec, entity, t, a[key][:, i])
    for j in range(a["tau_Nm"].shape[1]):
        n_joints = a["tau_Nm"].shape[1]
        unit = "N" if j == 2 and n_joints == 6 else "N·m"  # the DD Arm II's j3 is its z slide
        _style(rec, f"/torque/j{j + 1}", f"j{j + 1} [{unit}]", _JOINT_COLOURS[j % 6])
        _scalar(rec, f"/torque/j{j + 1}", t, a["tau_Nm"][:, j])
    for key in (k for k in a if k.startswith("law_")):  # the law's telemetry, NaN gaps kept
        name = key.removeprefix("law_")
        _style(rec, f"/law/{name}", name, _BLUE)
        _scalar(rec, f"/law/{name}", t, np.asarray(a[key], dtype=float))
    _style(rec, "/mode", "mode", (148, 103, 189))
    _scalar(rec, "/mode", t, a["mode"].astype(float))
    _mode_states(rec, t, a["mode"])


def _mode_states(rec: rr.RecordingStream, t: np.ndarray, mode: np.ndarray) -> None:
    """The mode as state changes (a state timeline's lanes), coloured as the figures shade
    them, where the installed rerun has state timelines."""
    if not STATE_TIMELINE or not len(t):
        return
    rec.log(
        "/mode_state",
        rr.StateConfiguration(
            values=list(MODES), labels=list(MODES), colors=[MODE_STYLE[m][0] for m in sorted(Mode)]
        ),
        static=True,
    )
    at = np.r_[0, np.flatnonzero(np.diff(mode) != 0) + 1]
    states = [MODES[int(mode[i])] for i in at]
    _send(rec, "/mode_state", t[at], lambda i0, i1: rr.StateChange.columns(state=states[i0:i1]))


def _events(rec: rr.RecordingStream, log: RunLog, sim: Simulation) -> None:
    a = log.arrays
    t = a["t_s"]
    events: list[tuple[float, str, str]] = []
    events += _mode_events(log)
    contact = a["in_contact"].astype(np.int8)
    for i in np.flatnonzero(np.diff(contact) != 0) + 1:
        events.append((t[i], "INFO", "contact made" if contact[i] else "contact lost"))
    peak = log.metrics.get("peak_impact_force_N")
    if peak is not None and contact.any():
        i0 = int(np.argmax(contact))
        w = slice(i0, int(np.searchsorted(t, t[i0] + IMPACT_WINDOW_S, side="left")))
        k = i0 + int(np.argmax(a["force_true_N"][w]))
        events.append((t[k], "WARN", f"impact peak {a['force_true_N'][k]:.1f} N"))
    limit = np.abs(sim.plant.model.actuator_ctrlrange[:, 1])
    clamped = np.any(np.abs(a["tau_Nm"]) >= limit[None, : a["tau_Nm"].shape[1]] * (1 - 1e-9), 1)
    starts = np.flatnonzero(np.diff(clamped.astype(np.int8)) == 1) + 1
    if clamped[:1].any():
        starts = np.r_[0, starts]
    for i in starts[:50]:
        events.append((t[i], "WARN", "torque clamped at a motor's limit"))
    if log.error is not None and len(t):
        events.append((t[-1], "ERROR", f"run failed: {log.error}"))
    if not events:
        return
    events.sort(key=lambda e: e[0])
    et = np.array([e[0] for e in events])
    texts = [e[2] for e in events]
    levels = [e[1] for e in events]
    _send(
        rec,
        "/events",
        et,
        lambda i0, i1: rr.TextLog.columns(text=texts[i0:i1], level=levels[i0:i1]),
    )


def _mode_events(log: RunLog) -> list[tuple[float, str, str]]:
    """One row per mode switch, in words: the supervisor's record of it where there is one
    (with the measured force that set it off, or "timed"), else the mode column's change."""
    a = log.arrays
    t, mode = a["t_s"], a["mode"]
    tick = float(t[1] - t[0]) if len(t) > 1 else 1.0
    out: list[tuple[float, str, str]] = []
    recorded = []
    for sw in log.switches:
        ts = float(sw.get("t_s", 0.0))
        recorded.append(ts)
        force = sw.get("force_N")
        why = f"measured force {force:.2f} N" if force is not None else "timed"
        out.append((ts, "INFO", f"{sw['from']} → {sw['to']} ({why})"))
    for i in np.flatnonzero(np.diff(mode) != 0) + 1:
        if not any(abs(t[i] - ts) <= 1.5 * tick for ts in recorded):
            out.append((float(t[i]), "INFO", f"{MODES[mode[i - 1]]} → {MODES[mode[i]]}"))
    return out


def _pose_ticks(log: RunLog) -> np.ndarray:
    t = log.arrays["t_s"]
    if len(t) < 2:
        return np.arange(len(t))
    step = max(1, round(1.0 / (POSE_RATE_HZ * (t[1] - t[0]))))
    ticks = np.arange(0, len(t), step)
    return ticks if ticks[-1] == len(t) - 1 else np.r_[ticks, len(t) - 1]


def _geometry(
    rec: rr.RecordingStream, log: RunLog, sim: Simulation, force_arrow_m_per_N: float
) -> None:
    """Every body with geoms: its geoms once (static, in the body's frame), its pose over
    time; the commanded force as an arrow at the tool; the tool's whole path as a line."""
    m = sim.plant.model
    d = mujoco.MjData(m)
    qpos = log.arrays["qpos"]
    ticks = _pose_ticks(log)
    t = log.arrays["t_s"][ticks]
    bodies = sorted({int(b) for b in m.geom_bodyid})
    pos = np.zeros((len(ticks), m.nbody, 3))
    quat = np.zeros((len(ticks), m.nbody, 4))
    for k, i in enumerate(ticks):
        d.qpos[:] = qpos[i]
        mujoco.mj_kinematics(m, d)
        pos[k], quat[k] = d.xpos, d.xquat
    for b in bodies:
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}"
        entity = f"/world/bodies/{name}"
        for g in np.flatnonzero(m.geom_bodyid == b):
            _static_geom(rec, m, int(g), entity)
        if b == 0:
            continue
        xyzw = quat[:, b][:, [1, 2, 3, 0]]
        _send(
            rec,
            entity,
            t,
            lambda i0, i1, b=b, xyzw=xyzw: rr.Transform3D.columns(
                translation=pos[i0:i1, b], quaternion=xyzw[i0:i1]
            ),
        )
    tool = log.arrays["x_tool_world_m"][ticks]
    f = log.arrays["force_cmd_world_N"][ticks] * force_arrow_m_per_N
    rec.log(
        "/world/force_cmd",
        rr.Arrows3D(vectors=[[0, 0, 0]], colors=[_RED], radii=[0.004]),
        static=True,
    )
    _send(
        rec,
        "/world/force_cmd",
        t,
        lambda i0, i1: rr.Arrows3D.columns(vectors=f[i0:i1], origins=tool[i0:i1]).partition(
            [1] * (i1 - i0)
        ),
    )
    if len(tool) > 1:
        rec.log(
            "/world/tool_path",
            rr.LineStrips3D([log.arrays["x_tool_world_m"]], colors=[_BLUE], radii=[0.0015]),
            static=True,
        )


def _static_geom(rec: rr.RecordingStream, m: mujoco.MjModel, g: int, parent: str) -> None:
    name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}"
    entity = f"{parent}/{name}"
    q = m.geom_quat[g]
    rec.log(
        entity,
        rr.Transform3D(
            translation=m.geom_pos[g], quaternion=rr.Quaternion(xyzw=[q[1], q[2], q[3], q[0]])
        ),
        static=True,
    )
    size = m.geom_size[g]
    colour = (np.clip(m.geom_rgba[g], 0, 1) * 255).astype(np.uint8)
    kind = m.geom_type[g]
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        # MuJoCo's capsule is centred on its frame along z; rerun's starts at the origin
        rec.log(
            entity + "/shape",
            rr.Capsules3D(
                lengths=[2 * size[1]],
                radii=[size[0]],
                translations=[[0, 0, -size[1]]],
                colors=[colour],
            ),
            static=True,
        )
    elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        rec.log(
            entity + "/shape",
            rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], colors=[colour]),
            static=True,
        )
    elif kind == mujoco.mjtGeom.mjGEOM_BOX:
        rec.log(
            entity + "/shape",
            rr.Boxes3D(half_sizes=[size], colors=[colour], fill_mode="solid"),
            static=True,
        )
    elif kind in (mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_ELLIPSOID):
        half = [size[0]] * 3 if kind == mujoco.mjtGeom.mjGEOM_SPHERE else size
        rec.log(
            entity + "/shape",
            rr.Ellipsoids3D(half_sizes=[half], colors=[colour], fill_mode="solid"),
            static=True,
        )


# -- obstacles and their isopotentials --------------------------------------------------------
def _obstacle_specs(log: RunLog) -> list[Any]:
    """The potential-field obstacles of the run's controller (or its supervisor's approach)."""

    ctrl = log.scenario["controller"]
    gains = ctrl.get("gains", {}) or {}
    raw = gains.get("obstacles") or (gains.get("approach_gains") or {}).get("obstacles") or []
    return [ObstacleSpec(**o) for o in raw]


def _half_sizes(spec: Any) -> list[float]:
    """The obstacle's half-extents, roughly (for framing)."""
    out: list[float] = []
    for v in spec.dimensions.values():
        out += [0.5 * float(a) for a in (v if isinstance(v, tuple | list) else (v,))]
    return out or [0.05]


def _centres(spec: Any, t: np.ndarray) -> np.ndarray:
    """The obstacle's centre (n, d) at times ``t`` (fixed, or moved by its ``motion``)."""
    if spec.motion is None:
        return np.tile(np.asarray(spec.centre, dtype=float), (len(t), 1))
    return np.array([spec.motion.centre_at(float(ti), spec.centre) for ti in t])


def _obstacles(rec: rr.RecordingStream, log: RunLog, sim: Simulation) -> None:
    """Each obstacle's surface and two isopotentials (K = 0.25, 0.6), drawn in the obstacle's
    own frame under an entity placed at its centre: once for a fixed obstacle, over time (at
    the pose rate) for a moving one, so its mesh and isopotentials move with it."""

    z0 = float(log.arrays["x_tool_world_m"][0, 2]) if len(log.arrays["t_s"]) else 0.0
    ticks = _pose_ticks(log)
    t = log.arrays["t_s"][ticks]
    for i, spec in enumerate(_obstacle_specs(log)):
        ob = build_obstacle(spec)
        entity = f"/world/obstacles/{i}_{spec.shape}"
        c0 = np.asarray(spec.centre, dtype=float)
        c3 = np.r_[c0, z0] if spec.planar else c0
        if spec.motion is None or not len(t):
            rec.log(entity, rr.Transform3D(translation=c3), static=True)
        else:
            centres = _centres(spec, t)
            if spec.planar:
                centres = np.column_stack([centres, np.full(len(centres), z0)])
            _send(
                rec,
                entity,
                t,
                lambda i0, i1, c=centres: rr.Transform3D.columns(translation=c[i0:i1]),
            )
        levels = (0.0, 0.25, 0.6)
        colours = [(200, 120, 40, 255 if level == 0 else 60) for level in levels]
        if spec.planar:
            for j, (level, colour) in enumerate(zip(levels, colours, strict=True)):
                strips = [s_ - c3 for s_ in _contour_strips(ob, level, z0)]
                rec.log(
                    f"{entity}/K{j}",
                    rr.LineStrips3D(strips, colors=[colour], radii=[0.002]),
                    static=True,
                )
            continue
        for j, ((v, tri), colour) in enumerate(
            zip(isosurface_meshes(ob, levels), colours, strict=True)
        ):
            rec.log(
                f"{entity}/K{j}",
                rr.Mesh3D(vertex_positions=v - c3, triangle_indices=tri, albedo_factor=colour),
                static=True,
            )


def isosurface_meshes(
    ob: Any, levels: tuple[float, ...], n_lat: int = 16, n_lon: int = 32, n_r: int = 48
) -> list[tuple[np.ndarray, np.ndarray]]:
    """The K = level surfaces of a 3D obstacle as triangle meshes: along each direction of a
    latitude-longitude grid from the centre, the radius where K crosses the level, found by
    linear interpolation between samples of K along the ray (K grows outward along every ray
    from the centre: one crossing per ray). One vectorized K evaluation serves all levels."""
    c = np.asarray(ob.shape.centre, float)
    th = np.linspace(0.0, np.pi, n_lat)
    ph = np.linspace(0.0, 2 * np.pi, n_lon, endpoint=False)
    T, P = np.meshgrid(th, ph, indexing="ij")
    u = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1).reshape(-1, 3)
    r_max = 2.5 * (1.0 + max(levels)) * max(pr.offset for pr in ob.shape.profiles())
    r = np.linspace(0.0, r_max, n_r)
    pts = c + (u[:, None, :] * r[None, :, None]).reshape(-1, 3)
    K = pseudo_distance_gradient(ob.shape, pts, ob.alpha, ob.beta)[0].reshape(len(u), n_r)
    K = np.maximum.accumulate(K, axis=1)  # monotone along each ray (guards rounding)
    i, j = np.meshgrid(np.arange(n_lat - 1), np.arange(n_lon), indexing="ij")
    a, b = (i * n_lon + j).ravel(), (i * n_lon + (j + 1) % n_lon).ravel()
    tris = np.stack([a, a + n_lon, b, b, a + n_lon, b + n_lon], -1).reshape(-1, 3)
    tris = tris.astype(np.uint32)
    out = []
    rows = np.arange(len(K))
    for level in levels:
        # np.interp(level, K_row, r) on every row at once: the first sample at or past the
        # level, and linear interpolation from the one before (K rises along each ray)
        x = level + 1e-9
        hi = np.minimum(np.argmax(x <= K, axis=1), n_r - 1)
        hi = np.where((x <= K).any(axis=1), hi, n_r - 1)
        lo = np.maximum(hi - 1, 0)
        k0, k1 = K[rows, lo], K[rows, hi]
        w = np.where(k1 > k0, (x - k0) / np.where(k1 > k0, k1 - k0, 1.0), 1.0)
        radius = np.where(K[:, 0] >= x, r[0], r[lo] + np.clip(w, 0.0, 1.0) * (r[hi] - r[lo]))
        out.append((c + radius[:, None] * u, tris))
    return out


def _contour_strips(ob: Any, level: float, z: float) -> list[np.ndarray]:
    """The K = ``level`` contour of a 2D obstacle as 3D line strips at height ``z``."""

    c = np.asarray(ob.shape.centre, float)
    span = 3.0 * (1.0 + level) * max(pr.offset for pr in ob.shape.profiles())
    xs = np.linspace(c[0] - span, c[0] + span, 121)
    ys = np.linspace(c[1] - span, c[1] + span, 121)
    X, Y = np.meshgrid(xs, ys)
    K = pseudo_distance_gradient(
        ob.shape, np.column_stack([X.ravel(), Y.ravel()]), ob.alpha, ob.beta
    )[0]
    lines: Any = contourpy.contour_generator(X, Y, K.reshape(X.shape)).lines(level + 1e-6)
    return [np.column_stack([ln, np.full(len(ln), z)]) for ln in lines if len(ln) > 1]
