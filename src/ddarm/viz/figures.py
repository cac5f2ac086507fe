"""Thesis-style figures of the reproduced experiments: one panel per gain, reference dashed,
measured solid, impact and blend phases shaded."""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Protocol

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ddarm.control import Mode
from ddarm.viz.plots import save_figure

_SHADE = {Mode.IMPACT: ("tab:red", "impact"), Mode.BLEND: ("tab:orange", "blend")}


class HasArrays(Protocol):
    """A run's log, or a sweep point's traces: ``arrays`` with t_s, force_ref_N,
    force_meas_N and mode."""

    @property
    def arrays(self) -> dict[str, np.ndarray]: ...


def _panel(ax: plt.Axes, log: HasArrays, title: str) -> None:
    a = log.arrays
    t = a["t_s"]
    for mode, (color, label) in _SHADE.items():
        on = a["mode"] == mode
        if on.any():
            ax.fill_between(
                t,
                0,
                1,
                where=on,
                color=color,
                alpha=0.15,
                label=label,
                transform=ax.get_xaxis_transform(),
            )
    ax.plot(t, a["force_ref_N"], "k--", lw=1.0)
    ax.plot(t, a["force_meas_N"], "b-", lw=0.8)
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)


def panel_figure(logs: Sequence[tuple[str, HasArrays]], title: str, path: Path) -> Path:
    """Panels of measured (solid) against reference (dashed) force, as in the thesis."""
    n = len(logs)
    cols = 1 if n == 1 else 2
    rows = int(np.ceil(n / cols))
    size = (9.0, 3.4) if n == 1 else (5.5 * cols, 2.4 * rows + 0.4)
    fig, axes = plt.subplots(rows, cols, figsize=size, squeeze=False)
    for ax, (label, log) in zip(axes.flat, logs, strict=False):
        _panel(ax, log, label)
    for ax in axes.flat[n:]:
        ax.axis("off")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    for ax in axes[:, 0]:
        ax.set_ylabel("force [N]")
    fig.suptitle(textwrap.fill(title, 110), fontsize=10)
    return save_figure(fig, path, dpi=100)
