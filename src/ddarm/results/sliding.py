"""The metrics of motion along a contact-rendered surface (``summary.json``'s
``metrics.sliding``, docs/guide/outputs.md), read off a run's columns and its surface's true
normal.

The true normal at each tick is MuJoCo's: the run's logged ``qpos`` replayed through the
model's kinematics and collision (the contact frame's normal, from the tool into the surface).
A run's own law never sees it.

- **in contact**: from the first tick the true normal force has held at least
  :data:`ESTABLISHED_SHARE` of the reference (and :data:`MIN_ESTABLISHED_N`) for
  :data:`ESTABLISHED_HOLD_S`. A tool placed on a surface may bounce off it once as its force
  builds (real separations, of micrometres: MuJoCo's contact distance turns positive and the
  force is zero); the run's ``contact_losses`` counts those, this one does not;
- **sliding**: in contact, and moving along the surface faster than :data:`MIN_SLIDE_SPEED_M_S`;
- ``normal_force_rms_error_N``: the RMS of F·n − F_ref over the sliding ticks, F the true force
  the tool applies;
- ``friction_ratio``: mean |F_t| over mean F_n while sliding, from what the force sensor
  measured (its tangential part across the true normal);
- ``tangential_lag_m``: how far the tool trails its reference along its motion while sliding
  (the reference the loop logged; None where it does not move: a law's own slide);
- ``normal_angle_error_deg``: the mean angle between the law's normal estimate (its telemetry
  ``law_normal_x/y/z``) and the true normal over the sliding ticks past the first
  :data:`SETTLE_S` of sliding (None for a law without an estimate);
- ``contact_losses``: ticks that lose the contact after it is established;
- ``normal_force_peak_N`` and ``normal_force_recovery_s``: the largest normal force while in
  contact, and how long after it the force took to come back within :data:`RECOVERED_N` of
  the reference for good (a step edge's passage);
- ``sliding_s``: how long the tool slid.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

ESTABLISHED_SHARE = 0.1
MIN_ESTABLISHED_N = 1.0
ESTABLISHED_HOLD_S = 0.1
MIN_SLIDE_SPEED_M_S = 0.01
SETTLE_S = 0.5
RECOVERED_N = 1.0


def true_normals(model: mujoco.MjModel, qpos: np.ndarray, tool_geom: int) -> np.ndarray:
    """(n, 3) the surface's normal at the tool's contact, into the surface, at each logged
    ``qpos`` (NaN where the tool touches nothing)."""
    data = mujoco.MjData(model)
    out = np.full((len(qpos), 3), np.nan)
    for k, q in enumerate(qpos):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_collision(model, data)
        for c in data.contact[: data.ncon]:
            if tool_geom in (c.geom1, c.geom2):
                n = np.array(c.frame[:3])
                out[k] = n if c.geom1 == tool_geom else -n
                break
    return out


def sliding_metrics(a: dict[str, np.ndarray], normals: np.ndarray) -> dict[str, Any]:
    """``metrics.sliding`` (see the module) of a run's columns ``a`` and its true normals."""
    t = a["t_s"]
    F = a["force_true_world_N"]
    touching = np.isfinite(normals[:, 0])
    n = np.where(touching[:, None], normals, 0.0)
    f_n = np.einsum("ij,ij->i", F, n)
    ref = a["force_ref_N"]
    threshold = np.maximum(ESTABLISHED_SHARE * np.abs(ref), MIN_ESTABLISHED_N)
    above = touching & (f_n >= threshold)
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.0
    hold = max(1, round(ESTABLISHED_HOLD_S / dt)) if dt > 0 else 1
    # reached[k]: the force stays above the threshold over ticks k … k + hold − 1
    run = np.convolve(above.astype(np.int64), np.ones(hold, dtype=np.int64))[hold - 1 :]
    reached = run >= hold
    out: dict[str, Any] = {
        "normal_force_rms_error_N": None,
        "tangential_lag_m": None,
        "friction_ratio": None,
        "normal_angle_error_deg": None,
        "contact_losses": 0,
        "normal_force_peak_N": None,
        "normal_force_recovery_s": None,
        "sliding_s": 0.0,
    }
    if not reached.any():
        return out
    first = int(np.argmax(reached))
    established = np.arange(len(t)) >= first
    contact = a["in_contact"] & touching
    c = contact[first:]
    out["contact_losses"] = int(np.count_nonzero(c[:-1] & ~c[1:]))
    v = a["xd_tool_world_m_s"]
    v_t = v - np.einsum("ij,ij->i", v, n)[:, None] * n
    speed = np.linalg.norm(v_t, axis=1)
    sliding = established & touching & (speed > MIN_SLIDE_SPEED_M_S)
    held = established & touching
    peak = int(np.argmax(np.where(held, f_n, -np.inf)))
    out["normal_force_peak_N"] = float(f_n[peak])
    off = held & (np.abs(f_n - ref) > RECOVERED_N) & (np.arange(len(t)) >= peak)
    last_off = int(np.nonzero(off)[0][-1]) if off.any() else peak
    out["normal_force_recovery_s"] = float(t[min(last_off + 1, len(t) - 1)] - t[peak])
    if not sliding.any():
        return out
    out["sliding_s"] = float(np.count_nonzero(sliding) * dt)
    err = f_n[sliding] - ref[sliding]
    out["normal_force_rms_error_N"] = float(np.sqrt(np.mean(err**2)))
    f_meas = a["force_meas_world_N"][sliding]
    ns = n[sliding]
    fm_n = np.einsum("ij,ij->i", f_meas, ns)
    fm_t = np.linalg.norm(f_meas - fm_n[:, None] * ns, axis=1)
    out["friction_ratio"] = float(fm_t.mean() / fm_n.mean()) if fm_n.mean() > 0 else None
    x_ref = a["x_ref_world_m"]
    moving = np.linalg.norm(np.diff(x_ref, axis=0, prepend=x_ref[:1]), axis=1) > 0
    s = moving & sliding
    if s.any():  # the logged reference moves: how far the tool trails it along its motion
        along = v_t[s] / speed[s][:, None]
        behind = np.einsum("ij,ij->i", x_ref[s] - a["x_tool_world_m"][s], along)
        out["tangential_lag_m"] = float(behind.mean())
    if "law_normal_x" in a:
        estimate = np.stack([a["law_normal_x"], a["law_normal_y"], a["law_normal_z"]], axis=1)
        start = t[np.argmax(sliding)]
        late = sliding & (t >= start + SETTLE_S)
        if late.any():
            cos = np.clip(np.einsum("ij,ij->i", estimate[late], n[late]), -1.0, 1.0)
            out["normal_angle_error_deg"] = float(np.degrees(np.arccos(cos)).mean())
    return out
