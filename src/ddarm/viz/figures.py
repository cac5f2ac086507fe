"""Thesis-style figures of the reproduced experiments: one panel per gain, reference dashed,
measured solid, each controller mode shaded (a legend says which), all panels on one force
scale (an unstable panel that leaves it is clipped and says how far it went)."""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Protocol

import ddarm.viz.backend  # noqa: F401  (Agg, unless in a notebook), before pyplot

# isort: split
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from ddarm.viz.plots import save_figure, shade_modes


class HasArrays(Protocol):
    """A run's log, or a sweep point's traces: ``arrays`` with t_s, force_ref_N,
    force_meas_N and mode."""

    @property
    def arrays(self) -> dict[str, np.ndarray]: ...


def _panel(
    ax: plt.Axes, log: HasArrays, title: str, ylim: tuple[float, float] | None
) -> list[Patch]:
    a = log.arrays
    t = a["t_s"]
    shades = shade_modes(ax, t, a["mode"])
    ax.plot(t, a["force_ref_N"], "k--", lw=1.0)
    ax.plot(t, a["force_meas_N"], "b-", lw=0.8)
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    if ylim is not None:
        ax.set_ylim(*ylim)
        f = a["force_meas_N"]
        lo, hi = float(np.nanmin(f)), float(np.nanmax(f))
        if lo < ylim[0] or hi > ylim[1]:  # the shared scale clips this panel: say by how much
            ax.text(0.98, 0.04, f"off scale: {lo:.0f} … {hi:.0f} N", transform=ax.transAxes,
                    ha="right", va="bottom", fontsize=7, color="tab:red",
                    bbox={"facecolor": "white", "edgecolor": "tab:red", "alpha": 0.85})  # fmt: skip
    return shades


def shared_force_limits(logs: Sequence[HasArrays]) -> tuple[float, float]:
    """One force scale for every panel: the references' range with room for a stable run's
    overshoot (the larger of 60 % of the largest reference and 5 N each side), widened to the
    panels' measured forces where they stay within that room; an unstable panel that goes
    beyond is clipped and says so (it would otherwise set the scale for all)."""
    refs = np.concatenate([np.asarray(log.arrays["force_ref_N"]) for log in logs])
    meas = np.concatenate([np.asarray(log.arrays["force_meas_N"]) for log in logs])
    r_lo, r_hi = float(np.nanmin(refs)), float(np.nanmax(refs))
    room = max(0.6 * max(abs(r_lo), abs(r_hi)), 5.0)
    lo, hi = min(r_lo, 0.0) - room, r_hi + room
    m_lo, m_hi = float(np.nanmin(meas)), float(np.nanmax(meas))
    bottom = min(m_lo, r_lo, 0.0) - 0.05 * room  # the references always in view
    top = max(m_hi, r_hi) + 0.05 * room
    return max(lo, bottom), min(hi, top)


def panel_figure(logs: Sequence[tuple[str, HasArrays]], title: str, path: Path) -> Path:
    """Panels of measured (solid) against reference (dashed) force, as in the thesis."""
    n = len(logs)
    cols = 1 if n == 1 else 2
    rows = int(np.ceil(n / cols))
    size = (9.0, 3.4) if n == 1 else (5.5 * cols, 2.4 * rows + 0.4)
    fig, axes = plt.subplots(rows, cols, figsize=size, squeeze=False)
    ylim = shared_force_limits([log for _, log in logs]) if n > 1 else None
    shades: dict[str, Patch] = {}
    for ax, (label, log) in zip(axes.flat, logs, strict=False):
        shades.update({str(p.get_label()): p for p in _panel(ax, log, label, ylim)})
    handles = [
        Line2D([], [], color="k", ls="--", lw=1.0, label="reference force"),
        Line2D([], [], color="b", lw=0.8, label="measured force (the sensor's reading)"),
        *shades.values(),
    ]
    fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 3), fontsize=7,
               frameon=False, bbox_to_anchor=(0.5, 0.0))  # fmt: skip
    for ax in axes.flat[n:]:
        ax.axis("off")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    for ax in axes[:, 0]:
        ax.set_ylabel("force [N]")
    fig.suptitle(textwrap.fill(title, 110), fontsize=10)
    fig.tight_layout(rect=(0, 0.07 if n > 1 else 0.12, 1, 1))
    return save_figure(fig, path, dpi=100, layout=False)
