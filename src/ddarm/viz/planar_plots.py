"""Figures of chapter 7: isopotential contours and potential surfaces of a field, and planar
arm paths with intermediate poses (Figs. 7.3, 7.5-7.11, 7.13-7.21)."""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib.pyplot as plt
import numpy as np

from ddarm.potentials import Field
from ddarm.potentials.compiled import pseudo_distance_gradient
from ddarm.viz.plots import save_figure

if TYPE_CHECKING:
    from ddarm.planar import PlanarRun
    from ddarm.planar.scenario import PlanarScenario


def field_grid(
    field: Field, lower: tuple[float, float], upper: tuple[float, float], n: int = 160
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """X, Y and U on an n × n grid (one vectorized evaluation)."""
    xs = np.linspace(lower[0], upper[0], n)
    ys = np.linspace(lower[1], upper[1], n)
    X, Y = np.meshgrid(xs, ys)
    U = field.potential(np.column_stack([X.ravel(), Y.ravel()])).reshape(X.shape)
    return X, Y, U


def draw_obstacles(ax: plt.Axes, field: Field) -> None:
    """Each obstacle's outline: its K = 0 contour, from a fine grid around it."""
    for ob in field.obstacles:
        c = np.asarray(ob.shape.centre, float)
        span = 0.6 * max(pr.offset for pr in ob.shape.profiles()) * 4
        xs = np.linspace(c[0] - span, c[0] + span, 200)
        ys = np.linspace(c[1] - span, c[1] + span, 200)
        X, Y = np.meshgrid(xs, ys)
        inside = (
            pseudo_distance_gradient(ob.shape, np.column_stack([X.ravel(), Y.ravel()]), ob.alpha)[0]
            <= 0
        )
        ax.contourf(X, Y, inside.reshape(X.shape).astype(float), levels=[0.5, 1.5], colors="0.35")


def contour_axes(
    ax: plt.Axes,
    field: Field,
    lower: tuple[float, float],
    upper: tuple[float, float],
    levels: int = 25,
) -> None:
    """Isopotential contours (log-spaced, for the 1/K singularity) and the obstacles."""
    X, Y, U = field_grid(field, lower, upper)
    finite = U[np.isfinite(U)]
    lo, hi = np.percentile(finite, 1), np.percentile(finite, 97)
    lv = np.geomspace(lo, hi, levels) if lo > 0 else np.linspace(lo, hi, levels)
    ax.contour(X, Y, np.clip(U, None, hi), levels=np.unique(lv), linewidths=0.6, cmap="viridis")
    draw_obstacles(ax, field)
    ax.set_aspect("equal")
    ax.set_xlabel("x [unit]")
    ax.set_ylabel("y [unit]")


def plot_planar_run(sc: PlanarScenario, field: Field, run: PlanarRun, path: Path) -> Path:
    """The tip's path over the isopotential contours, with the arm drawn at the start, at
    intermediate times (dotted) and at the end."""
    pts = run.joints_xy.reshape(-1, 2)
    if sc.mode == "avoidance" and sc.well.kind != "none":
        pts = np.vstack([pts, np.asarray(sc.well.goal)[None, :]])
    lo = pts.min(axis=0) - 1.0
    hi = pts.max(axis=0) + 1.0
    for ob in field.obstacles:
        c = np.asarray(ob.shape.centre)
        lo, hi = np.minimum(lo, c - 1.5), np.maximum(hi, c + 1.5)
    fig, ax = plt.subplots(figsize=(6.5, 6.5))
    contour_axes(ax, field, (lo[0], lo[1]), (hi[0], hi[1]))
    n = len(run.t_s)
    for k, style in ((0, "-"), (n // 4, ":"), (n // 2, ":"), (n - 1, "-")):
        j = run.joints_xy[k]
        ax.plot(j[:, 0], j[:, 1], style, color="k", lw=2 if style == "-" else 1.2, marker="o")
    ax.plot(run.tip_xy[:, 0], run.tip_xy[:, 1], color="tab:red", lw=1.5, label="tip path")
    if sc.well.kind != "none" and sc.mode == "avoidance":
        ax.plot(*sc.well.goal, marker="*", ms=14, color="tab:orange", label="goal")
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_title(textwrap.fill(f"{sc.name}: {sc.description}", 80), fontsize=8)
    ax.legend(loc="lower right", fontsize=8)
    return save_figure(fig, path)


def write_planar_plots(sc: PlanarScenario, run: PlanarRun, plots_dir: Path) -> Path:
    """``plots_dir``/path.png of a planar run (:func:`plot_planar_run` over the scenario's
    field): what ``ddarm run`` writes beside run.npz and summary.json."""
    from ddarm.planar import scenario_field  # lazy: defers scipy

    return plot_planar_run(sc, scenario_field(sc), run, plots_dir / "path.png")


def contour_figure(
    field: Field, lower: tuple[float, float], upper: tuple[float, float], title: str, path: Path
) -> Path:
    """Isopotential contours of ``field`` (Figs. 7.3, 7.5-7.7)."""
    fig, ax = plt.subplots(figsize=(5.5, 5.0))
    contour_axes(ax, field, lower, upper)
    ax.set_title(textwrap.fill(title, 70), fontsize=8)
    return save_figure(fig, path)


def surface_figure(
    field: Field, lower: tuple[float, float], upper: tuple[float, float], title: str, path: Path
) -> Path:
    """The potential as a surface over the plane, large values truncated (Figs. 7.8-7.11)."""
    X, Y, U = field_grid(field, lower, upper, n=90)
    cap = float(np.percentile(U, 90))
    fig = plt.figure(figsize=(6.0, 4.8))
    ax = fig.add_subplot(projection="3d")
    ax.plot_surface(X, Y, np.minimum(U, cap), cmap="viridis", linewidth=0, antialiased=True)
    ax.set_xlabel("x [unit]")
    ax.set_ylabel("y [unit]")
    ax.set_zlabel("U")
    ax.set_title(textwrap.fill(title, 70), fontsize=8)
    return save_figure(fig, path)


def tool_path_figure(
    xy: np.ndarray, field: Field, goal: np.ndarray | None, title: str, path: Path
) -> Path:
    """The DD Arm II tool's path in its horizontal plane with time marks (Figs. 7.22-7.23);
    ``xy`` is (n, 2) at 300 Hz."""
    lo = xy.min(axis=0) - 0.08
    hi = xy.max(axis=0) + 0.08
    fig, ax = plt.subplots(figsize=(5.5, 5.5))
    contour_axes(ax, field, (lo[0], lo[1]), (hi[0], hi[1]))
    ax.plot(xy[:, 0], xy[:, 1], color="tab:red", lw=1.5, label="tool path")
    for k in range(0, len(xy), 300):  # a mark a second, as the thesis numbers its paths
        ax.annotate(f"{k // 300}", xy[k], fontsize=7)
    if goal is not None:
        ax.plot(*goal, marker="*", ms=14, color="tab:orange", label="goal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(textwrap.fill(title, 70), fontsize=8)
    ax.legend(loc="lower right", fontsize=8)
    return save_figure(fig, path)
