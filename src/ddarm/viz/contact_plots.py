"""The figures of motion along contact-rendered surfaces (``ddarm reproduce contact``): sliding
with and without friction fed forward, the normal estimate's error on an unknown incline, the
path round an unknown cylinder, the force through a step edge. Each takes a run's arrays."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import ddarm.viz.backend  # noqa: F401  (Agg, unless in a notebook), before pyplot

# isort: split
import matplotlib.pyplot as plt
import numpy as np

from ddarm.viz.plots import save_figure

Arrays = dict[str, np.ndarray]


def slide_figure(runs: Sequence[tuple[str, Arrays]], mu: float, path: Path) -> Path:
    """The normal force, the measured friction ratio and the lag behind the path, against
    the travel along the plane (the tool moving along −x), one line per (label, arrays)."""
    fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    for label, a in runs:
        x = a["x_tool_world_m"]
        travel = x[0, 0] - x[:, 0]
        f = a["force_meas_world_N"]
        axes[0].plot(travel, -f[:, 2], label=label)
        axes[1].plot(travel, np.abs(f[:, 0]) / np.maximum(-f[:, 2], 1e-9), label=label)
        axes[2].plot(travel, 1e3 * (x[:, 0] - a["x_ref_world_m"][:, 0]), label=label)
    axes[1].axhline(mu, color="k", lw=0.8, ls="--", label="μ")
    axes[0].set_ylabel("normal force [N]")
    axes[1].set_ylabel("F_t / F_n (measured)")
    axes[1].set_ylim(0, 0.5)
    axes[2].set_ylabel("lag behind the path [mm]")
    axes[2].set_xlabel("travel along the plane [m]")
    for ax in axes:
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle(f"contact.4-5: sliding at 20 N, μ = {mu:g}")
    return save_figure(fig, path)


def normal_error_figure(
    a: Arrays, true_normal: Sequence[float], tilt_deg: float, path: Path
) -> Path:
    """The angle between the law's normal estimate (its telemetry) and the true normal."""
    n = np.stack([a["law_normal_x"], a["law_normal_y"], a["law_normal_z"]], axis=1)
    err = np.degrees(np.arccos(np.clip(n @ np.asarray(true_normal), -1, 1)))
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(a["t_s"], err)
    ax.axhline(3.0, color="k", lw=0.8, ls="--", label="3°")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("normal estimate's error [deg]")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.suptitle(f"contact.6: an unknown {tilt_deg:g}° plane")
    return save_figure(fig, path)


def contour_figure(
    a: Arrays, axis_xz_m: tuple[float, float], radius_m: float, tip_radius_m: float, path: Path
) -> Path:
    """The tip sphere's centre round the cylinder (axis along y) in the x-z plane, and the
    force along the law's normal estimate against time."""
    centre = a["x_tool_world_m"] + np.array([0.0, 0.0, tip_radius_m])
    fig, axes = plt.subplots(1, 2, figsize=(9, 4))
    theta = np.linspace(0, np.pi, 200)
    ax_x, ax_z = axis_xz_m
    for r, style, label in ((radius_m, "k-", f"cylinder, R = {radius_m:g} m"),
                            (radius_m + tip_radius_m, "k:", "R + the tip's radius")):  # fmt: skip
        axes[0].plot(ax_x + r * np.cos(theta), ax_z + r * np.sin(theta), style, lw=1, label=label)
    axes[0].plot(centre[:, 0], centre[:, 2], label="the tip sphere's centre")
    axes[0].set_aspect("equal")
    axes[0].set_xlabel("x [m]")
    axes[0].set_ylabel("z [m]")
    axes[0].legend(fontsize=8)
    n = np.stack([a["law_normal_x"], a["law_normal_y"], a["law_normal_z"]], axis=1)
    axes[1].plot(a["t_s"], np.einsum("ij,ij->i", a["force_true_world_N"], n))
    axes[1].set_xlabel("t [s]")
    axes[1].set_ylabel("force along the estimated normal [N]")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle(f"contact.7: an unknown contour, R = {radius_m:g} m")
    return save_figure(fig, path)


def step_figure(a: Arrays, edge_x_m: float, path: Path) -> Path:
    """The true force's z and x parts against x through the step edge (the tool along −x)."""
    x, f = a["x_tool_world_m"][:, 0], a["force_true_world_N"]
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(x, -f[:, 2], label="F_z")
    ax.plot(x, -f[:, 0], label="F_x")
    ax.axvline(edge_x_m, color="k", lw=0.8, ls="--", label="the edge")
    ax.invert_xaxis()
    ax.set_xlabel("x [m] (the tool moves along -x)")
    ax.set_ylabel("force [N]")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.suptitle("contact.8: a 5 mm step edge at 0.05 m/s")
    return save_figure(fig, path)
