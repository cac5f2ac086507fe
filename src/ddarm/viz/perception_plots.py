"""The figure of obstacles seen by a camera (``ddarm reproduce perception``): the tool's
minimum clearance from the true post against the post's speed, for the true position, the raw
estimate and the constant-velocity predictor; and, at one speed, the post's estimated and true
position against time."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import ddarm.viz.backend  # noqa: F401  (Agg, unless in a notebook), before pyplot

# isort: split
import matplotlib.pyplot as plt
import numpy as np

from ddarm.viz.plots import save_figure

Arrays = dict[str, np.ndarray]
LABELS = {"raw": "raw: the latest frame, held", "kalman": "constant-velocity predictor"}
COLOURS = {"raw": "tab:red", "kalman": "tab:blue"}


def clearance_figure(
    speed_m_s: np.ndarray,
    true_m: np.ndarray,
    raw_m: np.ndarray,
    kalman_m: np.ndarray,
    claim_speed_m_s: float,
    bound: float,
    tip_radius_m: float,
    traces: Mapping[str, Arrays],
    path: Path,
) -> Path:
    """(a) The minimum clearance [mm] against the post's speed (s,): the true position's
    (s,), the raw estimate's and the predictor's (s, seeds), their means with the seeds' range
    shaded; the touch (0) and the tip sphere's radius dashed, the true run's ±``bound`` at the
    claim's speed. (b) At the claim's speed, each run in ``traces`` (estimator → its arrays):
    the post's true x and the x the potential read, against time."""
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
    v = speed_m_s
    ax.plot(v, 1e3 * true_m, "k-o", lw=1.5, label="true position")
    for name, values in (("raw", raw_m), ("kalman", kalman_m)):
        c = COLOURS[name]
        ax.plot(v, 1e3 * values.mean(axis=1), "-s", color=c, lw=1.2, label=LABELS[name])
        ax.fill_between(v, 1e3 * values.min(axis=1), 1e3 * values.max(axis=1), color=c,
                        alpha=0.15, lw=0)  # fmt: skip
    ax.axhline(0.0, color="k", lw=0.8)
    ax.axhline(1e3 * tip_radius_m, color="k", lw=0.8, ls="--",
               label=f"the tip sphere's radius ({1e3 * tip_radius_m:g} mm)")  # fmt: skip
    k = int(np.argmin(np.abs(v - claim_speed_m_s)))
    ax.errorbar([v[k]], [1e3 * true_m[k]], yerr=[[1e3 * bound * true_m[k]], [0.0]], fmt="none",
                ecolor="k", capsize=5, label=f"the true run's −{bound:.0%}")  # fmt: skip
    ax.set_xlabel("post speed [m/s]")
    ax.set_ylabel("minimum clearance from the true post [mm]")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    ax.set_title("(a) the tool tip's clearance (means; seeds' range shaded)", fontsize=9)
    first = True
    for name, a in traces.items():
        t = a["t_s"]
        true_x = a["obstacle_centre_true_world_m"][:, 0, 0]
        moving = np.flatnonzero(np.abs(np.diff(true_x)) > 0)
        lo = t[max(moving[0] - 30, 0)] if len(moving) else t[0]
        hi = t[min(moving[-1] + 60, len(t) - 1)] if len(moving) else t[-1]
        w = (t >= lo) & (t <= hi)
        if first:
            bx.plot(t[w], true_x[w], "k-", lw=1.5, label="true")
            first = False
        est = a["obstacle_centre_est_world_m"][:, 0, 0]
        bx.plot(t[w], est[w], "-", color=COLOURS[name], lw=1.0, label=LABELS[name])
    bx.set_xlabel("t [s]")
    bx.set_ylabel("post centre x [m]")
    bx.legend(fontsize=7)
    bx.grid(alpha=0.3)
    bx.set_title(f"(b) at {claim_speed_m_s:.2f} m/s: what the potential read", fontsize=9)
    fig.suptitle("perception.1: a 30 Hz camera, 50 ms late, 2 mm noise, feeding the potential")
    return save_figure(fig, path)
