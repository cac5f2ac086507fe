"""Run figures in the thesis' style: reference dashed, measured solid, units on every axis."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from ddarm.runlog import RunLog

_AXES = "xyz"


def _force_axis(log: RunLog) -> int:
    ref = log.scenario["reference"].get("force")
    return _AXES.index(ref["direction"][1]) if ref else 2


def write_run_plots(log: RunLog, out_dir: Path) -> list[Path]:
    """Write force.png, position.png and velocity.png into ``out_dir``; return their paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    a = log.arrays
    t = a["t_s"]
    ax_i = _force_axis(log)
    paths = []

    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(t, a["force_ref_N"], "k--", lw=1.2, label="reference")
    ax.plot(t, a["force_meas_N"], "b-", lw=1.0, label="measured")
    ax.plot(t, a["force_true_N"], color="0.6", lw=0.6, label="true (noise-free)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force along the reference direction [N]")
    ax.set_title(f"{log.scenario_name}: force")
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    paths.append(save_figure(fig, out_dir / "force.png"))

    fig, axs = plt.subplots(3, 1, figsize=(8, 6), sharex=True)
    for i, axx in enumerate(axs):
        axx.plot(t, a["x_ref_world_m"][:, i] * 1e3, "k--", lw=1.0, label="reference")
        axx.plot(t, a["x_tool_world_m"][:, i] * 1e3, "b-", lw=1.0, label="true")
        axx.set_ylabel(f"{_AXES[i]} [mm]" + (" (force axis)" if i == ax_i else ""))
        axx.grid(alpha=0.3)
    axs[0].legend(loc="best", fontsize=8)
    axs[0].set_title(f"{log.scenario_name}: tool-tip position (world)")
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
    return paths


def save_figure(fig: plt.Figure, path: Path, dpi: int = 110) -> Path:
    """Lay out, write (creating the folder) and close ``fig``; return ``path``."""
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


__all__ = ["write_run_plots"]
