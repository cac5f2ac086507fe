"""An insertion's metrics (``metrics.insertion``, docs/guide/outputs.md), read off a run's
columns and its hole fixture's geometry (:mod:`ddarm.plant.fixtures`), for any law:

- ``inserted``: whether the peg's tip reached :data:`INSERTED_FRACTION` of the hole's depth below
  its face (1 or 0);
- ``insertion_time_s``: from the first contact (the true force over :data:`CONTACT_N`) to that
  depth (None if never);
- ``peak_force_N``: the largest true force until then (or over the run, if never in);
- ``depth_m``, ``max_depth_m``: the tip's depth below the face at the end, and the deepest;
- ``search_s``: how long the insertion law's spiral search ran (0 for another law);
- ``outcome``: the insertion law's (``inserted``, ``jammed``, ``wedged``, ``on_chamfer``,
  ``missed``, ``stalled``; :mod:`ddarm.control.insertion`), or, for another law, ``inserted`` or
  ``not_inserted``;
- ``whitney_force_ratio``, ``whitney_moment_ratio``, ``whitney_lambda``: Whitney's ratios
  F_x/F_z, M/(r F_z) and l/(μD) the law measured at the end (None where it had none);
- ``jam_margin_median``: how far inside Whitney's jamming line the law's ratios kept in two-point
  contact under most of the force: the median of λ − |m + μ(1 + λ) f| (≤ 0: on or beyond the
  line, as a jam sits; None without two-point contact). A median, because the ratios swing
  through the line for a tick or two where the contact changes.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from ddarm.control.insertion import OUTCOME_CODES, SEARCH
from ddarm.plant import fixtures

#: The share of the hole's depth the tip must reach to be in.
INSERTED_FRACTION = 0.8
#: The true force [N] that marks the first contact.
CONTACT_N = 1.0
_OUTCOMES = {code: name for name, code in OUTCOME_CODES.items()}


def hole_of(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray, float] | None:
    """The hole's face centre (3,), its axis into the part (3,) and its depth [m] in a composed
    model, or None without a hole fixture."""
    floor = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "env_" + fixtures.FLOOR))
    walls = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"env_{fixtures.WALL}_0"))
    if floor < 0 or walls < 0:
        return None
    body = int(model.geom_bodyid[floor])
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, model.body_quat[body])
    axis = -R.reshape(3, 3)[:, 2]
    depth = -float(model.geom_pos[floor, 2] + model.geom_size[floor, 2])
    return model.body_pos[body].copy(), axis, depth


def insertion_metrics(
    arrays: dict[str, np.ndarray], model: mujoco.MjModel
) -> dict[str, Any] | None:
    """``metrics.insertion`` (the module) of a run's columns; None without a hole fixture."""
    hole = hole_of(model)
    if hole is None or not len(arrays["t_s"]):
        return None
    top, axis, hole_depth = hole
    t = arrays["t_s"]
    depth = (arrays["x_tool_world_m"] - top) @ axis
    force = np.linalg.norm(arrays["force_true_world_N"], axis=1)
    target = INSERTED_FRACTION * hole_depth
    reached = np.flatnonzero(depth >= target)
    touched = np.flatnonzero(force >= CONTACT_N)
    inserted = bool(len(reached))
    until = int(reached[0]) + 1 if inserted else len(t)
    time_s = None
    if inserted:
        start = float(t[touched[0]]) if len(touched) and touched[0] < reached[0] else float(t[0])
        time_s = float(t[reached[0]]) - start
    names = ("phase", "outcome", "whitney_force_ratio", "whitney_moment_ratio", "whitney_lambda",
             "whitney_margin")  # fmt: skip
    law = {k: arrays[f"law_{k}"] for k in names if f"law_{k}" in arrays}
    if "outcome" in law:
        outcome = _OUTCOMES.get(float(law["outcome"][-1]), "pressing")
    else:
        outcome = "inserted" if inserted else "not_inserted"
    period = float(t[1] - t[0]) if len(t) > 1 else 0.0

    def last(key: str) -> float | None:
        v = float(law[key][-1]) if key in law else float("nan")
        return v if np.isfinite(v) else None

    return {
        "inserted": int(inserted),
        "insertion_time_s": time_s,
        "peak_force_N": float(force[:until].max()),
        "depth_m": float(depth[-1]),
        "max_depth_m": float(depth.max()),
        "search_s": float(np.count_nonzero(law["phase"] == SEARCH) * period)
        if "phase" in law
        else 0.0,
        "outcome": outcome,
        "whitney_force_ratio": last("whitney_force_ratio"),
        "whitney_moment_ratio": last("whitney_moment_ratio"),
        "whitney_lambda": last("whitney_lambda"),
        "jam_margin_median": jam_margin_median(arrays) if "whitney_margin" in law else None,
    }


def jam_margin_median(arrays: dict[str, np.ndarray]) -> float | None:
    """The median of the margin λ − |m + μ(1 + λ) f| the insertion law logged (> 0 inside
    Whitney's parallelogram) over :func:`two_point_ticks`; None where there are none."""
    use = two_point_ticks(arrays) & np.isfinite(arrays["law_whitney_margin"])
    return float(np.median(arrays["law_whitney_margin"][use])) if use.any() else None


def two_point_ticks(arrays: dict[str, np.ndarray], share: float = 0.5) -> np.ndarray:
    """The ticks (bool, (n,)) with the insertion law's Whitney ratios (the tip in the bore)
    under more than ``share`` of the run's peak axial force: where the ratios mean what
    Whitney's diagram says."""
    lam = arrays["law_whitney_lambda"]
    axial = -arrays["force_meas_world_N"][:, 2]
    return np.isfinite(lam) & (axial > share * np.nanmax(axial))
