"""Run figures in the thesis' style: reference dashed, measured solid, units on every axis."""

from __future__ import annotations

from pathlib import Path

import ddarm.viz.backend  # noqa: F401  (Agg, unless in a notebook), before pyplot

# isort: split
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Patch

from ddarm.control import Mode
from ddarm.results.runlog import RunLog
from ddarm.viz.modes import MODE_STYLE

_AXES = "xyz"

#: The shading of each controller mode in every force figure (position control is unshaded):
#: matplotlib colours (0-1) and legend labels, from ddarm.viz.modes.
MODE_SHADES = {
    m: ((rgb[0] / 255, rgb[1] / 255, rgb[2] / 255), label)
    for m, (rgb, label) in MODE_STYLE.items()
    if m != Mode.POSITION
}


def mode_spans(t: np.ndarray, mode: np.ndarray, m: int) -> list[tuple[float, float]]:
    """The time spans [s] in mode ``m``: from the first tick of each run of it to the first
    tick after it (the run's own last tick at the end), so that spans of successive modes
    meet."""
    on = np.r_[False, np.asarray(mode) == m, False].astype(np.int8)
    starts = np.flatnonzero(np.diff(on) == 1)
    ends = np.flatnonzero(np.diff(on) == -1)  # one past each run
    last = len(t) - 1
    return [
        (float(t[int(a)]), float(t[min(int(b), last)])) for a, b in zip(starts, ends, strict=True)
    ]


def shade_modes(ax: plt.Axes, t: np.ndarray, mode: np.ndarray, alpha: float = 0.12) -> list[Patch]:
    """Shade the spans of ``t`` in each mode but position; return the legend entries of the
    modes that occur (with "unshaded: position control" where it occurs too)."""
    entries = []
    for m, (colour, label) in MODE_SHADES.items():
        spans = mode_spans(t, mode, m)
        for t0, t1 in spans:  # each span meets the next mode's: no gap at a switch
            ax.axvspan(t0, t1, color=colour, alpha=alpha, lw=0)
        if spans:
            entries.append(Patch(facecolor=colour, alpha=alpha, label=label))
    if (mode == Mode.POSITION).any() and entries:
        entries.append(
            Patch(facecolor="white", edgecolor="0.6", label="unshaded: position control")
        )
    return entries


def _force_axis(log: RunLog) -> int:
    ref = log.scenario["reference"].get("force")
    return _AXES.index(ref["direction"][1]) if ref else 2


def write_run_plots(log: RunLog, out_dir: Path) -> list[Path]:
    """Write force.png, position.png and velocity.png into ``out_dir``, and law.png when the
    law recorded signals of its own (its telemetry, one panel each); return their paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    a = log.arrays
    t = a["t_s"]
    ax_i = _force_axis(log)
    paths = []

    fig, ax = plt.subplots(figsize=(8, 4))
    shades = shade_modes(ax, t, a["mode"])
    # the reference applies once force control is engaged: not through a free-space approach
    ref = np.where(a["mode"] == Mode.POSITION, np.nan, a["force_ref_N"])
    ax.plot(t, ref, "k--", lw=1.2, label="reference (while not in position control)")
    ax.plot(t, a["force_meas_N"], "b-", lw=1.0, label="measured (force sensor)")
    ax.plot(t, a["force_true_N"], color="0.6", lw=0.6, label="true (noise-free)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force along the reference direction [N]")
    ax.set_title(f"{log.scenario_name}: force")
    ax.legend(handles=[*ax.get_legend_handles_labels()[0], *shades], loc="best", fontsize=7)
    ax.grid(alpha=0.3)
    paths.append(save_figure(fig, out_dir / "force.png"))

    fig, axs = plt.subplots(3, 1, figsize=(8, 6), sharex=True)
    held = a["mode"] == Mode.POSITION  # off it, the force law sets the force axis, not x_ref
    for i, axx in enumerate(axs):
        ref = a["x_ref_world_m"][:, i] * 1e3
        if i == ax_i:
            ref = np.where(held, ref, np.nan)
            axx.text(0.01, 0.92, "reference drawn in position control only", fontsize=7,
                     transform=axx.transAxes, va="top", color="0.3")  # fmt: skip
        axx.plot(t, ref, "k--", lw=1.0, label="reference")
        axx.plot(t, a["x_tool_world_m"][:, i] * 1e3, "b-", lw=1.0, label="true")
        axx.set_ylabel(f"{_AXES[i]} [mm]" + (" (force axis)" if i == ax_i else ""))
        axx.grid(alpha=0.3)
    axs[0].legend(loc="best", fontsize=8)
    # each axis on its own scale: they move by different amounts (a descent of centimetres,
    # a press of a millimetre), and a shared one would flatten the force axis
    axs[0].set_title(f"{log.scenario_name}: tool-tip position (world; each axis on its own scale)")
    axs[-1].set_xlabel("time [s]")
    paths.append(save_figure(fig, out_dir / "position.png"))

    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(t, a["xd_tool_world_m_s"][:, ax_i] * 1e3, color="0.6", lw=0.8, label="true")
    ax.plot(
        t, a["xd_tool_meas_world_m_s"][:, ax_i] * 1e3, "b-", lw=1.0, label="measured (eq. 6.11)"
    )
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"tool velocity along {_AXES[ax_i]} [mm/s]")
    ax.set_title(f"{log.scenario_name}: velocity")
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    paths.append(save_figure(fig, out_dir / "velocity.png"))
    signals = [k for k in a if k.startswith("law_")]
    if signals:
        fig, axs = plt.subplots(len(signals), 1, figsize=(8, 1.8 + 1.6 * len(signals)),
                                sharex=True, squeeze=False)  # fmt: skip
        for axx, key in zip(axs[:, 0], signals, strict=True):
            shade_modes(axx, t, a["mode"])
            axx.plot(t, a[key], "b-", lw=1.0)  # NaN where the law did not compute: a gap
            axx.set_ylabel(key.removeprefix("law_"), fontsize=7)
            axx.grid(alpha=0.3)
        axs[0, 0].set_title(f"{log.scenario_name}: the law's own signals (its telemetry)")
        axs[-1, 0].set_xlabel("time [s]")
        paths.append(save_figure(fig, out_dir / "law.png"))
    return paths


def save_figure(fig: plt.Figure, path: Path, dpi: int = 110, layout: bool = True) -> Path:
    """Lay out (unless the caller has: ``layout=False``), write (creating the folder) and close
    ``fig``; return ``path``."""
    if layout:
        fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


__all__ = ["MODE_SHADES", "mode_spans", "shade_modes", "write_run_plots"]
