"""The stability map's figure (``ddarm map``): a metric over a grid of two overrides, the
unstable and failed points marked, the models' stability boundaries over it."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import ddarm.viz.backend  # noqa: F401  (Agg, unless in a notebook), before pyplot

# isort: split
import matplotlib.pyplot as plt
import numpy as np


def stability_map_figure(
    grid: np.ndarray,
    stable: np.ndarray,
    x_values: Sequence[float],
    y_values: Sequence[float],
    path: Path,
    *,
    x_key: str,
    y_key: str,
    scenario: str,
    metric: str,
    metric_label: str,
    failed: Sequence[tuple[float, float]] = (),
    boundary: tuple[np.ndarray, np.ndarray] | None = None,
    sampled: tuple[np.ndarray, np.ndarray] | None = None,
    boundary_label: str = "continuous model's limit (eq. 2.32)",
) -> Path:
    """The heat map of ``grid`` (len(y), len(x)): ``metric`` (``growth_rate`` and ``stable``
    have their own colour maps), the points where ``stable`` is 0 crossed, the ``failed``
    (x, y) points boxed, and the continuous (``boundary``) and sampled-data (``sampled``)
    models' limits, each (y values, the limit of x on each), drawn over it."""

    z = grid
    xs, ys = np.asarray(x_values, float), np.asarray(y_values, float)
    fig, ax = plt.subplots(figsize=(7.5, 5.2))
    ax.set_facecolor("0.8")  # a point without the metric: no ring fitted (decayed to noise,
    # or bounced: the cross says which), or a failed run
    if metric == "growth_rate":
        lim = float(np.nanmax(np.abs(z))) if np.isfinite(z).any() else 1.0
        mesh = ax.pcolormesh(xs, ys, z, shading="nearest", cmap="RdBu_r", vmin=-lim, vmax=lim)
    elif metric == "stable":
        mesh = ax.pcolormesh(xs, ys, z, shading="nearest", cmap="RdYlGn", vmin=0, vmax=1)
    else:
        mesh = ax.pcolormesh(xs, ys, z, shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=metric_label)
    yy, xx = np.nonzero(stable == 0)
    ax.scatter(xs[xx], ys[yy], marker="x", color="black", s=18, label="unstable (run)")
    if failed:
        fx, fy = zip(*failed, strict=True)
        ax.scatter(fx, fy, marker="s", facecolor="none", edgecolor="red", s=30, label="failed run")
    if boundary is not None:
        ax.plot(boundary[1], boundary[0], "k--", lw=1.6, label=boundary_label)
    if sampled is not None:
        ax.plot(sampled[1], sampled[0], "m-", lw=1.6, label="sampled-data model's limit")
    ax.set_xlim(xs.min() - 0.5 * _step(xs), xs.max() + 0.5 * _step(xs))
    ax.set_ylim(ys.min() - 0.5 * _step(ys), ys.max() + 0.5 * _step(ys))
    ax.set_xlabel(x_key)
    ax.set_ylabel(y_key)
    ax.set_title(
        f"{scenario}: {metric}" + ("  (grey: no ring to fit)" if metric == "growth_rate" else "")
    )
    ax.legend(loc="upper right", fontsize=8, framealpha=0.9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _step(v: np.ndarray) -> float:
    return float(np.min(np.diff(np.sort(v)))) if len(v) > 1 else 1.0
